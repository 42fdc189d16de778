#!/usr/bin/env bash
# Regenerates every figure of docs/how-it-works.md into docs/figures/ with
# the spheretrace command itself (diagram, slice, render --aov steps).
# Run from anywhere: bash docs/make-figures.sh
# Figures are PNGs of modest size so that the repository stays small; each
# command here is also a usage example.
set -euo pipefail
cd "$(dirname "$0")/.."
out=docs/figures
mkdir -p "$out"
st() { cargo run --quiet --release -p spheretrace-cli -- "$@"; }

# Sphere tracing in 2D: the paper's Figure 1 (a circle and a line, one ray
# that hits) and Figure 2 (a ray skimming a surface), the latter twice to
# show the effect of the hit threshold ε.
st diagram examples/figure1.rhai -o "$out/sphere-tracing.png" --size 640x400 --plane z=0 \
    --ray=-3,1.5,0:1,-0.1,0
st diagram examples/figure2.rhai -o "$out/grazing.png" --size 640x400 --plane z=0 \
    --ray=-3,2.03,0:1,0,0
st diagram examples/figure2.rhai -o "$out/grazing-epsilon.png" --size 640x400 --plane z=0 \
    --ray=-3,2.03,0:1,0,0 --epsilon 0.05
# A miss and a ray that leaves the scene's bounding box, with iso-distance contours.
st diagram examples/figure1.rhai -o "$out/contours.png" --size 640x400 --plane z=0 --contours 6 \
    --ray=-3,0.4,0:1,0.3,0 --ray=-3,1.9,0:1,0.02,0 --colorbar

# Field slices: CSG (a drilled sphere-box intersection, through its centre),
# smooth blends, and domain repetition seen from above.
st slice examples/csg.rhai -o "$out/csg-slice.png" --size 480x400 --plane z=0 --view=-1.6,-0.2:1.6,2.2
st slice examples/smooth_blends.rhai -o "$out/blends-slice.png" --size 640x360 --plane y=0.5
st slice examples/repetition.rhai -o "$out/repetition-slice.png" --size 640x360 --plane y=0.5

# The steps AOV: where the marcher works hardest (grazing rays near silhouettes).
st render examples/figure2.rhai -o /tmp/spheretrace-figure2-beauty.png --width 480 --height 270 --quiet \
    --aov steps="$out/steps.png"
rm -f /tmp/spheretrace-figure2-beauty.png
ls -l "$out"
