#!/usr/bin/env bash
# Installs every Debian 12 package TILAM needs to build, test, package and run.
# Idempotent: packages already installed are skipped, and `apt-get update` runs at most once per call,
# only when something is missing. Works as root or through sudo.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config clang-format dpkg-dev file git
  clang-14 libclang-rt-14-dev  # libFuzzer and the sanitizers of packaging/fuzz.sh
  # libraries
  libeigen3-dev libnanoflann-dev nlohmann-json3-dev libcli11-dev libtbb-dev liblzf-dev libpng-dev libtiff-dev
  libfreetype-dev fonts-dejavu-core  # the text of tilam study's heat maps (FreeType, DejaVu Sans)
  libvtk9-dev libvtk9-qt-dev
  libpcl-dev     # the benchmark peers (tilam-bench-peers) and the oracle tests only
  libopencv-dev  # the tests' independent decoder of the terrain PNGs and TIFF
  qtbase5-dev libqt5serialport5-dev libqt5websockets5-dev libqt5charts5-dev
  libprotobuf-dev protobuf-compiler
  libwebsocketpp-dev libasio-dev  # the live server and client (Qt 5's WebSocket server cannot negotiate a subprotocol)
  libgtest-dev libgmock-dev
  # peers measured by `tilam bench registration` (Open3D through its Python package)
  python3 python3-open3d
  # offscreen rendering for tests and screenshots
  xvfb xauth libgl1-mesa-dri mesa-utils
  # the Foxglove WebSocket conformance client (tests/live/conformance): node, and npm below
  nodejs
)

# npm: Debian's package only when there is no npm at all. A nodejs from another archive bundles its own npm,
# and Debian's npm package would conflict with that nodejs package.
if ! command -v npm >/dev/null 2>&1; then
  packages+=(npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "bootstrap: all ${#packages[@]} packages already installed"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  sudo=()
elif command -v sudo >/dev/null 2>&1; then
  sudo=(sudo)
else
  echo "bootstrap: need root or sudo to install: ${missing[*]}" >&2
  exit 1
fi

echo "bootstrap: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
