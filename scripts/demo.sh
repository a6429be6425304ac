#!/usr/bin/env bash
# The main job on the embedded default: a fake IMX250MZR camera on loopback, polard
# streaming it (Aravis -> demosaic -> ZeroMQ), live status, a snapshot with preview
# pictures, then a clean stop. Ctrl-C stops it at any time.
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
cmake --build build -j"$(nproc)" --target polard polarctl polar-fake-camera polar-synth

mkdir -p "$out"
config=config/demo.conf
serial=$(sed -n 's/^serial *= *//p' "$config" | head -n1)
control=$(awk '/^\[control\]/{c=1} c && /^endpoint/{print $3; exit}' "$config")
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
}
trap cleanup EXIT
trap 'echo; echo "demo: stopping"; exit 0' INT TERM

echo "== fake camera $serial on 127.0.0.1 (scene: spheres, 1224x1024 Mono12p, 5 fps)"
build/tests/polar-fake-camera --serial "$serial" --fps 5 --width 1224 --height 1024 --pixel-format Mono12p >"$out/fake-camera.log" 2>&1 &
pids+=($!)
for _ in $(seq 50); do grep -q "serving" "$out/fake-camera.log" && break; sleep 0.2; done
grep -q "serving" "$out/fake-camera.log" || { cat "$out/fake-camera.log"; exit 1; }

echo "== polard --config $config (log: $out/polard.log)"
build/daemon/polard --config "$config" >"$out/polard.log" 2>&1 &
pids=("$!" "${pids[@]}")
for _ in $(seq 150); do
  build/client/polarctl status --endpoint "$control" --timeout 500 2>/dev/null | grep -q "STREAMING" && break
  sleep 0.3
done

echo "== live status"
build/client/polarctl status --endpoint "$control"
web=$(grep -o 'web on [^ ,]*' "$out/polard.log" | head -1 | cut -d' ' -f3)
if [[ -n "$web" ]]; then
  echo
  echo "== live page: $web/ in a browser (metrics: $web/metrics, health: $web/healthz)"
fi
echo
echo "== snapshot -> $out/snapshot"
build/client/polarctl snapshot --endpoint "$control" --timeout 15000 -o "$out/snapshot"
ls "$out/snapshot"
echo "   previews: intensity.png, aolp.png (hue = angle), dolp.png (viridis), composite.png (hue = AoLP, saturation = DoLP)"

end=$((SECONDS + duration))
if (( duration == 0 )); then
  echo; echo "== streaming; status every 5 s, Ctrl-C to stop"
fi
while (( duration == 0 || SECONDS < end )); do
  sleep $(( duration == 0 ? 5 : (end - SECONDS < 5 ? (end - SECONDS > 0 ? end - SECONDS : 1) : 5) ))
  (( duration > 0 && SECONDS >= end )) && break
  build/client/polarctl status --endpoint "$control" | sed -n '2,5p'
done
echo "== stopping"
exit 0
