#!/usr/bin/env bash
# tilam-robot --sim end to end over loopback, with the real npm Foxglove client (and, when given, our own C++
# client at the same time): it watches the run live, then reads the final latched state, which must equal the
# batch run of `tilam process` on the session the robot recorded. A wrong or missing token is refused; SIGTERM
# shuts the robot down cleanly. Every wait is bounded; the robot is killed on any exit.
#
# Usage: robot_live_test.sh TILAM_ROBOT TILAM NODE_DIR OUT_DIR [PROBE]
#   NODE_DIR: where tests/live/conformance/install.sh installed the npm client; PROBE: our C++ client.
set -euo pipefail
robot=$1 tilam=$2 node_dir=$3 out=$4 probe=${5:-}
name=robot_live_test
token="live-test-$$-$RANDOM"
source "$(dirname "${BASH_SOURCE[0]}")/robot_test_lib.sh"

start_robot --sim --scenario paper --seed 3 --speed 25 --token "$token" --record "$out/session"
grep -q -- "$token" "$out/robot.log" && fail "the token appears in the robot's log"

# Refused without the right token (HTTP 401 at the handshake).
for bad in "" "wrong-$token"; do
  set +e
  node "$node_dir/conformance.mjs" --url "$url" ${bad:+--token "$bad"} --topics /tilam/pose --timeout-s 10 \
    --out "$out/refused.json" >"$out/refused.txt" 2>&1
  rc=$?
  set -e
  [ $rc -eq 1 ] || fail "a connection with token '${bad:-<none>}' ended with $rc, expected a refusal (1)"
  grep -q "401" "$out/refused.txt" || fail "the refusal does not say 401: $(cat "$out/refused.txt")"
done

# During the run: the live topics keep coming (and our own client watches at the same time).
if [ -n "$probe" ]; then
  "$probe" --url "$url" --token "$token" --until-state finished --timeout-s 240 --out "$out/probe.json" \
    >"$out/probe.txt" 2>&1 &
  pids+=($!)
fi
node "$node_dir/conformance.mjs" --url "$url" --token "$token" --topics /tilam/pose,/tf,/tilam/imu,/tilam/status \
  --min-messages 30 --timeout-s 120 --out "$out/live.json" || fail "the live phase failed (see $out/live.json)"

wait_for_log "run finished" 300
# After the run: the final state, latched, to a new client (/tf and /tilam/imu stream only while it runs).
node "$node_dir/conformance.mjs" --url "$url" --token "$token" \
  --topics /tilam/pose,/tilam/trajectory,/tilam/scan,/tilam/map,/tilam/terrain,/tilam/status \
  --min-messages 1 --timeout-s 60 --out "$out/final.json" || fail "the final phase failed (see $out/final.json)"
if [ -n "$probe" ]; then
  wait "${pids[1]}" || fail "our C++ client failed: $(cat "$out/probe.txt")"
fi

kill -TERM "${pids[0]}"
deadline=$((SECONDS + 20))
while kill -0 "${pids[0]}" 2>/dev/null; do
  [ $SECONDS -lt $deadline ] || fail "the robot did not stop within 20 s of SIGTERM"
  sleep 0.2
done
set +e
wait "${pids[0]}"
rc=$?
set -e
[ $rc -eq 0 ] || fail "the robot exited with $rc after SIGTERM"

# The oracle: the batch run on the recording.
"$tilam" process "$out/session" --no-convergence >"$out/process.txt" 2>&1 || fail "tilam process: $(cat "$out/process.txt")"
node "$node_dir/robot_checks.mjs" "$out/final.json" "$out/session" tilam || fail "the streamed state differs from the batch run"
if [ -n "$probe" ]; then
  node -e '
    const r = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
    const missing = ["/tilam/pose", "/tilam/map", "/tilam/scan", "/tilam/status"].filter((t) => !(r.topics?.[t]?.count > 0));
    if (missing.length) { console.error("our client got nothing on " + missing.join(", ")); process.exit(1); }' \
    "$out/probe.json" || fail "our C++ client's summary: $(cat "$out/probe.json")"
fi
echo "robot_live_test: passed (port $port)"
