#!/usr/bin/env bash
# The README's test command: installs what is missing, builds (Release, warnings as errors), runs the whole
# CTest suite under a virtual X server (the rendering tests need one), fuzzes the readers, and builds the .deb
# package. Prints how long each phase took, and the total.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

start=${SECONDS}
phase_start=${SECONDS}
phases=()
phase_done() {
  phases+=("$(printf '%-10s %5d s' "$1" $((SECONDS - phase_start)))")
  phase_start=${SECONDS}
}

packaging/bootstrap.sh
phase_done packages

jobs=$(nproc)
cmake --preset ci
cmake --build --preset ci -j "${jobs}"
cmake --build --preset ci --target format-check
phase_done build

# One Xvfb for the whole suite; -noreset keeps it up between the parallel tests' connections. One test per core:
# at twice that, LiveWindow.ShowsEveryLiveViewOfTheFinalStateWithItsColours once lost the terrain of the final
# state (its snapshot is taken when the run ends, before every latched topic may have arrived).
xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" \
  ctest --preset ci -j "${jobs}" --timeout 600
phase_done ctest
packaging/fuzz.sh  # every reader of outside bytes under libFuzzer, ASan and UBSan, 20 s each
phase_done fuzz

(cd build/ci && cpack -G DEB)
deb=$(ls build/ci/tilam_*.deb)
echo "package: ${deb}"
dpkg-deb --contents "${deb}" | grep -E 'usr/bin/tilam(-inspector|-robot)?$'
phase_done package

echo "test.sh: time per phase"
printf '  %s\n' "${phases[@]}"
echo "  total      $((SECONDS - start)) s"
