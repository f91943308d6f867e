#!/usr/bin/env bash
# The README's demo: installs what is missing, builds (Release), simulates the paper scenario into
# demo-session/, prints what is in it, localizes and maps it with TILAM and the ICP-SLAM baseline (results in
# demo-session/results/), and opens it in the inspector -- in a window when there is a display, otherwise as
# screenshots in demo-output/, with one more of the inspector watching a simulated robot live (tilam-robot).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

packaging/bootstrap.sh

cmake --preset release
# Only what the demo runs: the command line, the inspector and the robot daemon (the tests are test.sh's job).
cmake --build --preset release -j "$(nproc)" --target tilam tilam-inspector tilam-robot
bin=build/release/app

"${bin}/tilam" simulate --scenario paper --seed 1 --out demo-session --force
"${bin}/tilam" info demo-session
"${bin}/tilam" compare demo-session --no-ablations --markdown demo-session/results/compare.md

if [ -n "${DISPLAY:-}" ]; then
  echo "To watch a simulated robot live: ${bin}/tilam-robot --sim --speed 5 &  then Robot > Connect to robot… (127.0.0.1:8765)"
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
# The terrain model by the predicted sigma of one terrain constraint (README: How much the terrain tells).
shot demo-session --view terrain --terrain-color sigma --screenshot demo-output/terrain-sigma.png --size 1280x800
# The merge of the baseline's second scan: its EKF pose before ICP is visibly off.
shot demo-session --view merge --method icp-slam --screenshot demo-output/merge.png --size 1280x800

# Live: a simulated robot at 20x real time, recording, and the inspector watching it over the Foxglove
# WebSocket protocol until its run ends.
robot_log=demo-output/robot.log
"${bin}/tilam-robot" --sim --speed 20 --listen 127.0.0.1:0 --record demo-output/robot-session --force \
  2>"${robot_log}" &
robot_pid=$!
trap 'kill -TERM "${robot_pid}" 2>/dev/null || true' EXIT
port=
for _ in $(seq 600); do
  port=$(sed -n 's|.*serving ws://127\.0\.0\.1:\([0-9]*\) .*|\1|p' "${robot_log}")
  [ -n "${port}" ] && break
  kill -0 "${robot_pid}" 2>/dev/null || { cat "${robot_log}"; exit 1; }
  sleep 0.1
done
[ -n "${port}" ] || { echo "tilam-robot did not start listening:"; cat "${robot_log}"; exit 1; }
shot --connect "127.0.0.1:${port}" --window-screenshot demo-output/live.png --size 1600x1000
kill -TERM "${robot_pid}"
wait "${robot_pid}"
trap - EXIT
echo "no display: the inspector's window, its six views and its live view of the robot are in demo-output/"
