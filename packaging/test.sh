#!/usr/bin/env bash
# The README's test command: installs what is missing, builds (Release, warnings as errors), runs the whole
# CTest suite under a virtual X server (the rendering tests need one), and builds the .deb package.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

packaging/bootstrap.sh

jobs=$(nproc)
cmake --preset ci
cmake --build --preset ci -j "${jobs}"
cmake --build --preset ci --target format-check

# One Xvfb for the whole suite; -noreset keeps it up between the parallel tests' connections.
xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" \
  ctest --preset ci -j "${jobs}" --timeout 600
packaging/fuzz.sh  # every reader of outside bytes under libFuzzer, ASan and UBSan, 20 s each

(cd build/ci && cpack -G DEB)
deb=$(ls build/ci/tilam_*.deb)
echo "package: ${deb}"
dpkg-deb --contents "${deb}" | grep -E 'usr/bin/tilam(-inspector|-robot)?$'
