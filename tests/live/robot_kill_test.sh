#!/usr/bin/env bash
# tilam-robot killed (SIGKILL) mid-run, at several moments: the recording it leaves is a valid session holding
# every scan up to the last complete one, which `tilam info` reads and `tilam process` runs on. Bounded waits;
# the robot is killed on any exit.
#
# Usage: robot_kill_test.sh TILAM_ROBOT TILAM OUT_DIR
set -euo pipefail
robot=$1 tilam=$2 out=$3
rm -rf "$out"
mkdir -p "$out"
pid=""
trap '[ -n "$pid" ] && kill -9 "$pid" 2>/dev/null || true' EXIT
fail() { echo "robot_kill_test: $*" >&2; exit 1; }

# Scans listed in a session.json (0 when there is none yet).
listed_scans() { [ -f "$1/session.json" ] && grep -c '"file": "scans/' "$1/session.json" || echo 0; }

for kill_after in 1 3 5; do
  dir="$out/killed-after-$kill_after"
  "$robot" --sim --scenario paper --seed 5 --speed 40 --listen 127.0.0.1:0 --record "$dir" \
    2>"$out/robot-$kill_after.log" &
  pid=$!
  deadline=$((SECONDS + 240))
  until [ "$(listed_scans "$dir")" -ge "$kill_after" ]; do
    kill -0 "$pid" 2>/dev/null || fail "the robot exited before scan $kill_after: $(cat "$out/robot-$kill_after.log")"
    [ $SECONDS -lt $deadline ] || fail "no $kill_after scans recorded within 240 s"
    sleep 0.05
  done
  kill -9 "$pid"
  wait "$pid" 2>/dev/null || true
  pid=""
  n=$(listed_scans "$dir")
  [ "$n" -ge "$kill_after" ] || fail "$dir lists $n scans after the kill, expected at least $kill_after"
  "$tilam" info "$dir" >"$out/info-$kill_after.txt" 2>&1 || fail "tilam info $dir: $(cat "$out/info-$kill_after.txt")"
  "$tilam" process "$dir" --no-convergence >"$out/process-$kill_after.txt" 2>&1 ||
    fail "tilam process $dir: $(cat "$out/process-$kill_after.txt")"
  echo "robot_kill_test: killed after scan $kill_after: a valid session with $n scans"
done
echo "robot_kill_test: passed"
