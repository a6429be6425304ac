#!/usr/bin/env bash
# Installs the Debian 12 packages polard needs to build, test and run — only those
# missing, non-interactively. Safe to run any number of times.
set -euo pipefail

packages=(
  # toolchain (clang and its libFuzzer runtime: the fuzz build, docs/fuzzing.md)
  g++ cmake make pkg-config git clang libclang-rt-14-dev
  # camera stack (aravis-0.8.pc requires libusb-1.0)
  libaravis-dev libusb-1.0-0-dev libglib2.0-dev
  # image processing, linear algebra, model files
  libopencv-dev libeigen3-dev libhdf5-dev
  # messaging and wire schema
  libzmq3-dev cppzmq-dev libprotobuf-dev protobuf-compiler
  # service integration (libsystemd for sd_notify; systemd for systemd-analyze verify)
  libsystemd-dev systemd
  # the web view, /metrics, /healthz (libsoup 3; TLS via glib-networking) and the snapshot zip
  libsoup-3.0-dev glib-networking libarchive-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # Python side: subscriber client, tests (Debian's python3, /usr/bin/python3)
  python3 python3-numpy python3-zmq python3-protobuf python3-opencv
  # the polard package (client/python): recordings (h5py), its install test (venv, pip)
  python3-h5py python3-venv python3-pip
  # the web tests: headless Chromium driven over the DevTools protocol (python3-websocket),
  # the Prometheus text-format parser for /metrics
  chromium python3-websocket python3-prometheus-client
  # training pipeline and its tests (docs/training.md): PyTorch on CPU, progress bars,
  # tcmalloc (glibc malloc trains several times slower here), free-licensed photos
  python3-torch python3-tqdm libtcmalloc-minimal4 mate-backgrounds lomiri-wallpapers
  # the LCD acquisition's window test (docs/lcd-calibration.md): a virtual X display
  xvfb
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "bootstrap: all ${#packages[@]} packages present"
  exit 0
fi

echo "bootstrap: installing ${missing[*]}"
sudo=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "bootstrap: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
