#!/usr/bin/env bash
# The main job on the embedded default. Until the daemon lands this runs the OFFLINE
# pipeline: render a synthetic polarization scene with known ground truth, demosaic it
# with every method, print each method's accuracy and write planes + preview pictures.
#   scripts/demo.sh [--duration SECONDS] [--output-dir DIR]
set -euo pipefail
cd "$(dirname "$0")/.."

out=demo-output
duration=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --duration) duration=${2:?--duration needs SECONDS}; shift 2 ;;
    --output-dir) out=${2:?--output-dir needs DIR}; shift 2 ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "demo.sh: unknown option '$1' (accepted: --duration SECONDS, --output-dir DIR)" >&2; exit 2 ;;
  esac
done
[[ "$duration" =~ ^[0-9]+$ ]] || { echo "demo.sh: --duration '$duration' is not a whole number of seconds" >&2; exit 2; }

scripts/bootstrap.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j"$(nproc)" --target polar-synth polarctl

echo
echo "== offline demo: the live path (fake camera -> polard -> subscribers) arrives with the daemon"
mkdir -p "$out"
build/scene/polar-synth --scene spheres --seed 7 --frame 0 --width 1224 --height 1024 --noise \
  --output-dir "$out/scene"
for method in superpixel bilinear bicubic; do
  build/client/polarctl demosaic --input "$out/scene/mosaic.png" --method "$method" \
    --output-dir "$out/$method" --truth-dir "$out/scene"
done
echo
echo "planes (32-bit float TIFF) and previews (PNG) are in $out/<method>/:"
echo "  intensity.png, aolp.png (hue = angle), dolp.png (viridis), composite.png (hue = AoLP, saturation = DoLP)"
(( duration > 0 )) && echo "(--duration $duration: the offline demo finishes on its own)"
exit 0
