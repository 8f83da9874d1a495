#!/usr/bin/env python3
"""How much a transfer function shows: the share of nearly opaque pixels and the luminance spread.

  python3 tools/tf_survey.py [--dvr build/dvr] [--old OTHER_DVR] [--data ../shared/data]
                             [--size 400] [--out FILE.md] [-- EXTRA CLI OPTIONS]

Renders each of the shared data sets with the CLI's default transfer function (no --tf) and
measures, over the covered pixels (alpha >= 1/255, visible in an 8-bit image):
  opaque  the share with alpha > 0.9 (a wall of colour hides what lies behind it);
  spread  the 95th minus the 5th percentile of the luminance (Rec. 709: 0.2126 R + 0.7152 G +
          0.0722 B) of the image composited over black (its premultiplied colour), a measure of
          how much the picture varies rather than being one flat tone.
With --old, a second binary (for example one built from an earlier commit) is measured beside
the first, case by case. Extra options after "--" go to every render (for example --colormap).
The shuttle-sized set is generated with build/make_overset when it is not already in /tmp.
Plain Python: no third-party module.
"""
import argparse
import array
import os
import subprocess
import sys
import tempfile
import time


def cases(data, shuttle):
    b = os.path.join(data, "bluntfin")
    fin = ["--xyz", os.path.join(b, "bluntfinxyz.bin"), "--q", os.path.join(b, "bluntfinq.bin"),
           "--rotate", "-60,30,0"]
    post = os.path.join(data, "oxygen_post")
    comb = os.path.join(data, "combustor")
    return [
        ("blunt fin, density", fin + ["--function", "density"]),
        ("blunt fin, Mach", fin + ["--function", "mach"]),
        ("blunt fin, pressure", fin + ["--function", "pressure"]),
        ("oxygen post, velocity", ["--xyz", os.path.join(post, "postxyz.bin"), "--q",
                                   os.path.join(post, "postq.bin"), "--function", "velocity"]),
        ("combustor, Mach", ["--xyz", os.path.join(comb, "combxyz.bin"), "--q",
                             os.path.join(comb, "combq.bin"), "--function", "mach"]),
        ("shuttle-sized set", ["--xyz", shuttle + ".xyz", "--q", shuttle + ".q",
                               "--rotate", "-90,-10,0"]),
        ("bullet (UGRID)", ["--ugrid", os.path.join(data, "bullet_ugrid", "bullet-inviscid.ugrid")]),
        ("post.vtk", ["--vtk", os.path.join(data, "post_tetra_vtk", "post.vtk")]),
    ]


def percentile(sorted_values, q):
    if not sorted_values:
        return 0.0
    k = (len(sorted_values) - 1) * q
    i = int(k)
    j = min(i + 1, len(sorted_values) - 1)
    return sorted_values[i] + (sorted_values[j] - sorted_values[i]) * (k - i)


def measure(dvr, args, size, extra):
    with tempfile.TemporaryDirectory() as tmp:
        rgba = os.path.join(tmp, "image.rgba")
        cmd = [dvr] + args + ["--size", "%dx%d" % (size, size), "--rgba", rgba,
                              "--out", os.path.join(tmp, "image.png"), "--quiet"] + extra
        t = time.time()
        run = subprocess.run(cmd, capture_output=True, text=True)
        seconds = time.time() - t
        if run.returncode != 0:
            raise RuntimeError("%s failed: %s" % (" ".join(cmd), run.stderr.strip()))
        px = array.array("f")
        with open(rgba, "rb") as fp:
            px.frombytes(fp.read())
    if sys.byteorder != "little":
        px.byteswap()
    lum, opaque = [], 0
    for i in range(0, len(px), 4):
        a = px[i + 3]
        if a < 1.0 / 255:
            continue
        if a > 0.9:
            opaque += 1
        lum.append(0.2126 * px[i] + 0.7152 * px[i + 1] + 0.0722 * px[i + 2])
    lum.sort()
    n = len(lum)
    return {"covered": n / (size * size), "opaque": opaque / n if n else 0.0,
            "spread": percentile(lum, 0.95) - percentile(lum, 0.05), "seconds": seconds}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dvr", default="build/dvr")
    ap.add_argument("--old", help="a second dvr binary, measured beside the first")
    ap.add_argument("--data", default=os.environ.get("DVR_DATA", "../shared/data"))
    ap.add_argument("--size", type=int, default=400)
    ap.add_argument("--out", help="also write the table to this file (Markdown)")
    ap.add_argument("extra", nargs="*", help="options passed to every render (after --)")
    o = ap.parse_args()
    if not os.path.isdir(o.data):
        sys.exit("tf_survey: no data directory %s (set --data or DVR_DATA)" % o.data)
    shuttle = "/tmp/dvr_survey_shuttle"
    if not os.path.exists(shuttle + ".q"):
        mk = os.path.join(os.path.dirname(o.dvr), "make_overset")
        subprocess.run([mk, "--preset", "shuttle", "--out", shuttle], check=True, capture_output=True)
    bins = [("new", o.dvr)] + ([("old", o.old)] if o.old else [])
    head = "| data set | " + " | ".join(
        "%s: opaque | %s: spread" % (t, t) for t, _ in bins) + " | covered |"
    lines = ["Default transfer function, %dx%d, covered pixels alpha >= 1/255; opaque: alpha > 0.9 "
             "(target <= 25%%); spread: luminance p95 - p5 (target >= 0.25)." % (o.size, o.size), "",
             head, "|---|" + "---:|---:|" * len(bins) + "---:|"]
    worst_opaque, worst_spread = 0.0, 1.0
    for name, args in cases(o.data, shuttle):
        row, cov = [], 0.0
        for tag, b in bins:
            m = measure(b, args, o.size, o.extra)
            row += ["%.1f%%" % (100 * m["opaque"]), "%.3f" % m["spread"]]
            if tag == "new":
                cov = m["covered"]
                worst_opaque = max(worst_opaque, m["opaque"])
                worst_spread = min(worst_spread, m["spread"])
        lines.append("| %s | %s | %.0f%% |" % (name, " | ".join(row), 100 * cov))
    lines += ["", "new: at most %.1f%% opaque, spread at least %.3f." % (100 * worst_opaque, worst_spread)]
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if o.out:
        with open(o.out, "w") as fp:
            fp.write(text)


if __name__ == "__main__":
    main()
