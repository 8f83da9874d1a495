#!/bin/sh
# same_images.sh OLD NEW: renders a fixed set of scenes with two builds of the
# command-line renderer and compares the raw images byte for byte. For
# changes that must not change any image (a restructuring, a faster k-d tree
# build): every shared data set, both projections, a restrict box, zooms,
# translations, each segment rule, each transform, previews of every kind,
# several threads, and the built-in demo. Prints one line per case (its
# sha256 and "same" or "DIFFERS") and exits 1 if any image differs or a
# render fails. Data from ../shared/data or $DVR_DATA.
OLD=$1
NEW=$2
DATA=${DVR_DATA:-../shared/data}
if [ ! -x "$OLD" ] || [ ! -x "$NEW" ]; then
    echo "usage: sh tools/same_images.sh OLD_DVR NEW_DVR (two builds of build/dvr)"
    exit 2
fi
T=$(mktemp -d "${TMPDIR:-/tmp}/same_images.XXXXXX") || exit 2
trap 'rm -rf "$T"' EXIT
n=0
bad=0

case_() {
    name=$1
    shift
    n=$((n + 1))
    if ! "$OLD" "$@" --size 160x120 --quiet --rgba "$T/a" 2>"$T/ea"; then
        echo "FAIL  $name: the old build failed: $(head -c 200 "$T/ea")"; bad=$((bad + 1)); return
    fi
    if ! "$NEW" "$@" --size 160x120 --quiet --rgba "$T/b" 2>"$T/eb"; then
        echo "FAIL  $name: the new build failed: $(head -c 200 "$T/eb")"; bad=$((bad + 1)); return
    fi
    h=$(sha256sum <"$T/a" | cut -c1-16)
    if cmp -s "$T/a" "$T/b"; then
        echo "same     $h  $name"
    else
        echo "DIFFERS  $h  $name"; bad=$((bad + 1))
    fi
}

FIN="--xyz $DATA/bluntfin/bluntfinxyz.bin --q $DATA/bluntfin/bluntfinq.bin"
COMB="--xyz $DATA/combustor/combxyz.bin --q $DATA/combustor/combq.bin"
POST="--xyz $DATA/oxygen_post/postxyz.bin --q $DATA/oxygen_post/postq.bin --function velocity"
MULTI="--xyz $DATA/plot3d_multiblock_bluntfin/multi-bin.xyz --q $DATA/plot3d_multiblock_bluntfin/multi-bin.q"
TETS="--vtk $DATA/post_tetra_vtk/post.vtk"
BULLET="--ugrid $DATA/bullet_ugrid/bullet-inviscid.ugrid"
IRON="--vtk $DATA/ironprot/ironProt.vtk"
RECT="--vtk $DATA/rectgrid2/RectGrid2.vtk"
# shellcheck disable=SC2086
{
case_ "demo" --demo
case_ "demo, 3 threads" --demo --threads 3 --rotate 20,30,0
case_ "blunt fin" $FIN --rotate -90,-10,0
case_ "blunt fin, ortho" $FIN --rotate 30,50,0 --ortho --scale 1.6
case_ "blunt fin, restrict box" $FIN --rotate 30,50,0 --restrict -3,0.5,-1,6,5,4
case_ "blunt fin, zoom 6 + translate" $FIN --rotate -60,20,0 --scale 6 --translate 0.5,-0.3,1
case_ "blunt fin, eye distance 40" $FIN --rotate -90,-10,0 --eye-distance 40
case_ "blunt fin, average rule" $FIN --rotate -90,-10,0 --integrate average
case_ "blunt fin, table rule" $FIN --rotate -90,-10,0 --integrate table
case_ "blunt fin, stable-float" $FIN --rotate -90,-10,0 --transform stable-float
case_ "blunt fin, standard" $FIN --rotate -90,-10,0 --transform standard
case_ "blunt fin, mach, 2 threads" $FIN --function mach --rotate -60,30,0 --threads 2
case_ "blunt fin, preview 0.1" $FIN --rotate -90,-10,0 --preview 0.1
case_ "blunt fin, preview models" $FIN --rotate -90,-10,0 --preview 0.05 --preview-mode models --preview-box 16
case_ "blunt fin, preview optical" $FIN --rotate -90,-10,0 --preview 0.3 --preview-measure optical
case_ "blunt fin, preview, restrict box" $FIN --rotate 30,50,0 --preview 0.05 --restrict -3,0.5,-1,6,5,4
case_ "combustor, mach" $COMB --function mach --rotate 20,-30,0
case_ "combustor, ortho, table" $COMB --rotate 60,10,0 --ortho --integrate table
case_ "oxygen post" $POST --rotate -60,20,0
case_ "oxygen post, ortho along the axis" $POST --ortho --scale 2.5
case_ "oxygen post, preview 0.2" $POST --rotate -60,20,0 --preview 0.2
case_ "two blocks" $MULTI --rotate -90,-10,0
case_ "two blocks, ortho" $MULTI --rotate 35,60,0 --ortho
case_ "post.vtk" $TETS --rotate -60,20,0
case_ "post.vtk, ortho, average" $TETS --ortho --integrate average
case_ "post.vtk, preview" $TETS --rotate -60,20,0 --preview 0.1
case_ "bullet, ortho, restrict box" $BULLET --ortho --rotate 90,0,0 --restrict -1,-2,-2,6,2,2
case_ "bullet, whole" $BULLET --rotate 30,40,0
case_ "iron protein" $IRON --rotate 30,40,0
case_ "iron protein, standard" $IRON --rotate 30,40,0 --transform standard
case_ "RectGrid2" $RECT --rotate 20,30,0
case_ "RectGrid2, ortho, restrict" $RECT --ortho --rotate 70,0,0 --restrict -1,-1,0,1,1,0.6
}
echo "$n cases, $bad differing or failing"
[ "$bad" -eq 0 ]
