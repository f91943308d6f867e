#!/usr/bin/env bash
# The README's demo: installs what is missing, builds (Release), simulates the paper scenario into
# demo-session/, prints what is in it, localizes and maps it with TILAM and the ICP-SLAM baseline (results in
# demo-session/results/), and opens it in the inspector -- in a window when there is a display, otherwise as
# screenshots in demo-output/.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

packaging/bootstrap.sh

cmake --preset release
# Only what the demo runs: the command line and the inspector (the tests are packaging/test.sh's job).
cmake --build --preset release -j "$(nproc)" --target tilam tilam-inspector
bin=build/release/app

"${bin}/tilam" simulate --scenario paper --seed 1 --out demo-session --force
"${bin}/tilam" info demo-session
"${bin}/tilam" compare demo-session --no-ablations --markdown demo-session/results/compare.md

if [ -n "${DISPLAY:-}" ]; then
  exec "${bin}/tilam-inspector" demo-session
fi
mkdir -p demo-output
# Qt wants a private runtime directory; a headless root shell often has none.
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
shot() { xvfb-run -a -s "-screen 0 1920x1200x24" "${bin}/tilam-inspector" "$@"; }
shot demo-session --window-screenshot demo-output/window.png --size 1600x1000
for view in scan ground terrain trajectory map; do
  shot demo-session --view "${view}" --screenshot "demo-output/${view}.png" --size 1280x800
done
# The merge of the baseline's second scan: its EKF pose before ICP is visibly off.
shot demo-session --view merge --method icp-slam --screenshot demo-output/merge.png --size 1280x800
echo "no display: the inspector's window and its six views are in demo-output/"
