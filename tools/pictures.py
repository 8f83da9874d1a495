#!/usr/bin/env python3
"""The README's pictures of the shared data sets, and the text beside them.

  python3 tools/pictures.py [--bin build] [--data ../shared/data] [--readme README.md]

Renders each picture with build/dvr and the built-in transfer function into examples/, measures
the preview's and the full image's times from --stats, runs tools/tf_survey.py into
tools/bench/tf_survey.md, and rewrites the part of the README between the markers
"<!-- pictures -->" and "<!-- /pictures -->". `make pictures` runs it.
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("pictures: %s failed:\n%s" % (" ".join(cmd), r.stderr.strip()))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "build"))
    ap.add_argument("--data", default=os.environ.get("DVR_DATA", os.path.join(ROOT, "..", "shared", "data")))
    ap.add_argument("--readme", default=os.path.join(ROOT, "README.md"))
    o = ap.parse_args()
    if not os.path.isdir(o.data):
        sys.exit("pictures: no data directory %s (set --data or DVR_DATA)" % o.data)
    dvr = os.path.join(o.bin, "dvr")
    ex = os.path.join(ROOT, "examples")
    d = o.data
    fin = ["--xyz", d + "/bluntfin/bluntfinxyz.bin", "--q", d + "/bluntfin/bluntfinq.bin"]
    shuttle = os.path.join(o.bin, "pictures_shuttle")
    if not os.path.exists(shuttle + ".q"):
        run([os.path.join(o.bin, "make_overset"), "--preset", "shuttle", "--out", shuttle])
    # (file, alt text, caption, options)
    pics = [
        ("bluntfin-3d.png", "The blunt fin, density, rotated (-60, 30, 0)",
         "The blunt fin again, density, rotated (-60, 30, 0): the shock is the bright sheet, "
         "the grid's box translucent round it.",
         fin + ["--rotate", "-60,30,0", "--scale", "1.1", "--size", "500x400"]),
        ("shuttle.png", "The shuttle-sized overset set, density, close to the body",
         "The shuttle-sized set (`make_overset --preset shuttle`: 9 overlapping grids, 941,621 "
         "points, IBLANK holes; a synthetic subsonic flow), density, at scale 6 about the body: "
         "the compression (yellow) below the nose, the expansion (green) above, and the "
         "boundary-layer wake trailing behind, all drawn from the grids that overlap there.",
         ["--xyz", shuttle + ".xyz", "--q", shuttle + ".q", "--rotate", "-60,20,0", "--scale", "6",
          "--translate", "1,0,0", "--size", "500x400"]),
        ("oxygen-post.png", "The oxygen post, speed",
         "The oxygen post (an O-grid round a post, with IBLANK), the speed: yellow where the "
         "flow is fastest, the post and its slow wake dark.",
         ["--xyz", d + "/oxygen_post/postxyz.bin", "--q", d + "/oxygen_post/postq.bin",
          "--function", "velocity", "--rotate", "-50,20,0", "--scale", "1.2", "--size", "500x400"]),
        ("post-vtk.png", "post.vtk, tetrahedra",
         "post.vtk (a tetrahedral mesh, VTK legacy), its point scalar.",
         ["--vtk", d + "/post_tetra_vtk/post.vtk", "--rotate", "-60,20,0", "--scale", "1.2",
          "--size", "500x400"]),
    ]
    for f, _, _, args in pics:
        run([dvr] + args + ["--out", os.path.join(ex, f), "--quiet"])
    # the preview beside its full image, with the times of one run
    stats = os.path.join(o.bin, "pictures_fin.json")
    run([dvr] + fin + ["--size", "500x300", "--scale", "1.15", "--preview", "0.1", "--refine",
                       "--out", os.path.join(ex, "bluntfin.png"), "--stats", stats, "--quiet"])
    with open(stats) as fp:
        job = json.load(fp)["job"]
    with open(stats) as fp:
        threads = json.load(fp).get("render_threads", 0)
    survey = os.path.join(ROOT, "tools", "bench", "tf_survey.md")
    run([sys.executable, os.path.join(HERE, "tf_survey.py"), "--dvr", dvr, "--data", d, "--out", survey])
    with open(survey) as fp:
        table = [l for l in fp.read().splitlines() if l.startswith("|")]

    text = ["<!-- pictures -->",
            "![The NASA blunt fin, density, seen along z](examples/bluntfin.png)",
            "",
            "The NASA blunt fin (40 x 32 x 32 curvilinear grid), density, seen along z: the shock "
            "is the bright curve that sweeps back from the fin's leading edge, the grid's "
            "rounded box faint round it. The built-in transfer function, the default (exact) segment "
            "rule; the whole process took %.3f s on %d threads, of which the render %.3f s. "
            "The preview below came first, written %.3f s after the start (`--preview 0.1 "
            "--refine`: k-d tree nodes whose trilinear model is within 10%% of the scalar range "
            "drawn as model boxes, the shock and the boundary layer in full detail, in one pass "
            "of the same renderer); its render took %.3f s."
            % (job["total"], threads, job["render"], job["preview_written_at"], job["preview_render"]),
            "",
            "![The blunt fin as a mixed preview at acceptable error 0.1](examples/bluntfin-preview.png)",
            ""]
    for f, alt, cap, _ in pics:
        text += ["![%s](examples/%s)" % (alt, f), "", cap, ""]
    text += ["With no `--tf`, the built-in transfer function keeps the dominant value (the free "
             "stream) clear and shows the departures from it. On the shared data sets at 400 x "
             "400 (`tools/tf_survey.py`, from `tools/bench/tf_survey.md`):", ""] + table + [
             "", "Made by `make pictures` (needs `../shared/data`).", "<!-- /pictures -->"]
    with open(o.readme) as fp:
        readme = fp.read()
    a, b = readme.find("<!-- pictures -->"), readme.find("<!-- /pictures -->")
    if a < 0 or b < a:
        sys.exit("pictures: %s has no <!-- pictures --> ... <!-- /pictures --> part" % o.readme)
    readme = readme[:a] + "\n".join(text) + readme[b + len("<!-- /pictures -->"):]
    with open(o.readme, "w") as fp:
        fp.write(readme)
    print("pictures: wrote %s and the README's pictures" % ", ".join(["bluntfin.png", "bluntfin-preview.png"] + [p[0] for p in pics]))


if __name__ == "__main__":
    main()
