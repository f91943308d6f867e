#!/usr/bin/env bash
# tilam-robot --sim streaming to the inspector and to the npm Foxglove client at the same time: the inspector
# (tilam-inspector --connect, under the X display CTest runs in) watches the run to its end and writes its
# window; the npm client meanwhile receives the live poses and status; the map the inspector ends with has
# the size of the robot's final status. Bounded waits; every process is killed on any exit.
#
# Usage: robot_inspector_test.sh TILAM_ROBOT TILAM_INSPECTOR NODE_DIR OUT_DIR
set -euo pipefail
robot=$1 inspector=$2 node_dir=$3 out=$4
name=robot_inspector_test
source "$(dirname "${BASH_SOURCE[0]}")/robot_test_lib.sh"
[ -n "${DISPLAY:-}" ] || fail "the inspector needs an X display: run CTest under xvfb-run (packaging/test.sh does)"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"  # Qt wants a private one

start_robot --sim --scenario paper --seed 2 --speed 10
"$inspector" --connect "127.0.0.1:$port" --window-screenshot "$out/inspector.png" --size 1280x800 \
  --live-timeout-s 240 >"$out/inspector.txt" 2>&1 &
pids+=($!)
node "$node_dir/conformance.mjs" --url "$url" --topics /tilam/pose,/tilam/status --min-messages 15 \
  --timeout-s 120 --out "$out/npm.json" >"$out/npm.txt" 2>&1 || fail "the npm client: $(cat "$out/npm.txt")"
wait "${pids[1]}" || fail "the inspector: $(cat "$out/inspector.txt")"
grep -q "run finished" "$out/robot.log" || fail "the inspector stopped before the run finished: $(cat "$out/inspector.txt")"
[ -s "$out/inspector.png" ] || fail "no window screenshot"

# The robot's final word, latched, against what the inspector showed at the end.
node "$node_dir/conformance.mjs" --url "$url" --topics /tilam/status,/tilam/map --timeout-s 30 --out "$out/final.json" \
  >"$out/final.txt" 2>&1 || fail "the final status: $(cat "$out/final.txt")"
points=$(node -e 'const r = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
  const s = r.topics["/tilam/status"].last.message; console.log(s.state === "finished" ? s.map_points : -1)' "$out/final.json")
grep -q "run finished, map $points points" "$out/inspector.txt" ||
  fail "the inspector's final map is not the robot's ($points points): $(cat "$out/inspector.txt")"
echo "$name: passed (the inspector and the npm client watched the same run; map $points points)"
