#!/usr/bin/env bash
# tilam-robot's services end to end over loopback: the npm Foxglove client and ours call /tilam/scan_now and
# /tilam/merge_now; the replies have the documented shapes and the following /tilam/status (and /tilam/map)
# show the effect. Two runs of the paper scenario (seed 3, TILAM: scans 0, 2, 4 used, 1, 3, 5 skipped):
#   1. scan_now once scan 0 is in: the next scan k is used (status scans_requested == [k]); after the run
#      scan_now fails ("the run is over"); record_dir is the recording's absolute path.
#   2. merge_now after the run: the last scan (5, skipped) joins the map; a second call fails naming it, and a
#      request with fields is refused. Without --record the status has no record_dir (left out, never null).
# Every wait is bounded; the robot is killed on any exit.
#
# Usage: robot_services_test.sh TILAM_ROBOT NODE_DIR OUT_DIR PROBE
set -euo pipefail
robot=$1 node_dir=$2 out=$3 probe=$4
name=robot_services_test
source "$(dirname "${BASH_SOURCE[0]}")/robot_test_lib.sh"

# Field `$2` (a JavaScript expression over `s`) of the JSON file $1.
field() { node -e 'const s = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8")); console.log(JSON.stringify(eval(process.argv[2])))' "$1" "$2"; }
# Fails with $2 unless the JavaScript condition $3 holds for `s`, the JSON file $1.
check() {
  [ "$(field "$1" "Boolean($3)")" = "true" ] || fail "$2: $(cat "$1")"
}
status_now() { # $1: output file; the latched status once the state is $2
  "$probe" --url "$url" --until-state "$2" --timeout-s 120 --status-out "$1" >/dev/null ||
    fail "no /tilam/status in state $2 within 120 s; the last one: $(cat "$1" 2>/dev/null)"
}
stop_robot() {
  kill -TERM "${pids[0]}"
  local deadline=$((SECONDS + 20))
  while kill -0 "${pids[0]}" 2>/dev/null; do
    [ $SECONDS -lt $deadline ] || fail "the robot did not stop within 20 s of SIGTERM"
    sleep 0.2
  done
  wait "${pids[0]}" || fail "the robot exited with $? after SIGTERM"
  pids=()
}

# --- 1. scan_now during the run.
start_robot --sim --scenario paper --seed 3 --speed 10 --record "$out/session"
deadline=$((SECONDS + 120))
until [ -f "$out/status0.json" ] && [ "$(field "$out/status0.json" 's.scans_processed >= 1')" = "true" ]; do
  [ $SECONDS -lt $deadline ] || fail "scan 0 was not processed within 120 s"
  status_now "$out/status0.json" running
  sleep 0.2
done
node "$node_dir/conformance.mjs" --url "$url" --call-service /tilam/scan_now --service-payload '{}' --timeout-s 30 \
  --out "$out/scan_now.json" >"$out/scan_now.txt" 2>&1 || fail "scan_now (npm): $(cat "$out/scan_now.txt")"
check "$out/scan_now.json" "the scan_now reply" 'typeof s.service.response.message === "string" &&
  Number.isInteger(s.service.response.next_scan) && s.service.response.next_scan >= 1 &&
  typeof s.service.response.eta_s === "number" && s.service.response.eta_s >= 0'
k=$(field "$out/scan_now.json" 's.service.response.next_scan')
status_now "$out/status1.json" finished
check "$out/status1.json" "scan $k was requested, the final status" "JSON.stringify(s.scans_requested) === '[$k]' &&
  s.scan_requests === 1 && s.scan_requested === false && s.record_dir === '$(realpath -sm "$out/session")'"
set +e
"$probe" --url "$url" --call /tilam/scan_now --timeout-s 30 >"$out/scan_now_after.json" 2>"$out/scan_now_after.txt"
rc=$?
set -e
[ $rc -eq 3 ] || fail "scan_now after the run ended with $rc, expected a failure reply (3)"
check "$out/scan_now_after.json" "scan_now after the run" 's.ok === false && s.reply.includes("the run is over (finished)")'
stop_robot

# --- 2. merge_now after the run.
start_robot --sim --scenario paper --seed 3 --speed 50
wait_for_log "run finished" 300
status_now "$out/status2.json" finished
check "$out/status2.json" "the last scan before merge_now" 's.newest_scan.used === false && s.newest_scan.merged === false &&
  !("record_dir" in s) && s.merge_requests === 0'
last=$(field "$out/status2.json" 's.newest_scan.scan')
node "$node_dir/conformance.mjs" --url "$url" --call-service /tilam/merge_now --timeout-s 60 \
  --out "$out/merge_now.json" >"$out/merge_now.txt" 2>&1 || fail "merge_now (npm): $(cat "$out/merge_now.txt")"
check "$out/merge_now.json" "the merge_now reply" "s.service.response.scan === $last && s.service.response.accepted === true &&
  typeof s.service.response.message === 'string' && s.service.response.rmse_m > 0 &&
  Number.isInteger(s.service.response.inliers) && s.service.response.inliers > 0 && s.service.response.reason === ''"
# The effect: the status names the merged scan, the latched map grew to the status's size.
node "$node_dir/conformance.mjs" --url "$url" --topics /tilam/map,/tilam/status --timeout-s 60 --out "$out/after.json" \
  >"$out/after.txt" 2>&1 || fail "the state after merge_now: $(cat "$out/after.txt")"
node -e '
  const fs = require("fs");
  const before = JSON.parse(fs.readFileSync(process.argv[1], "utf8"));
  const r = JSON.parse(fs.readFileSync(process.argv[2], "utf8"));
  const status = r.topics["/tilam/status"].last.message;
  const map = r.topics["/tilam/map"].last.message;
  const points = Buffer.from(map.data, "base64").length / map.point_stride;
  const problems = [];
  if (JSON.stringify(status.scans_merged_on_request) !== `[${process.argv[3]}]`) problems.push(`scans_merged_on_request ${JSON.stringify(status.scans_merged_on_request)}`);
  if (status.merge_requests !== 1) problems.push(`merge_requests ${status.merge_requests}`);
  if (!status.newest_scan.merged) problems.push("newest_scan not merged");
  if (!(status.map_points > before.map_points)) problems.push(`map_points ${status.map_points}, before ${before.map_points}`);
  if (points !== status.map_points) problems.push(`/tilam/map has ${points} points, the status says ${status.map_points}`);
  if (problems.length) { console.error(problems.join("; ")); process.exit(1); }' \
  "$out/status2.json" "$out/after.json" "$last" || fail "the state after merge_now (see $out/after.json)"
set +e
"$probe" --url "$url" --call /tilam/merge_now --payload '' --timeout-s 30 >"$out/merge_again.json" 2>"$out/merge_again.txt"
rc=$?
set -e
[ $rc -eq 3 ] || fail "a second merge_now ended with $rc, expected a failure reply (3)"
check "$out/merge_again.json" "the second merge_now" "s.ok === false && s.reply.includes('scan $last is already in the map')"
set +e
"$probe" --url "$url" --call /tilam/merge_now --payload '{"scan": 2}' --timeout-s 30 >"$out/merge_bad.json" 2>&1
rc=$?
set -e
[ $rc -eq 3 ] || fail "merge_now with a field ended with $rc, expected a failure reply (3)"
check "$out/merge_bad.json" "merge_now with a field" "s.ok === false && s.reply.includes('the request must be {} (or empty)')"
stop_robot
echo "robot_services_test: passed (scan_now used scan $k; merge_now merged scan $last)"
