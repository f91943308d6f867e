#!/usr/bin/env bash
# Clients connecting and disconnecting in a loop while tilam-robot runs and records: each new connection gets
# the latched state at once (the map, the newest scan, the trajectory and the status, each decoding against its
# advertised schema), the robot goes on regardless, and its recording holds every scan of the run, which
# `tilam process` reads. Bounded waits; the robot is killed on any exit.
#
# Usage: robot_reconnect_test.sh TILAM_ROBOT TILAM NODE_DIR OUT_DIR
set -euo pipefail
robot=$1 tilam=$2 node_dir=$3 out=$4
name=robot_reconnect_test
source "$(dirname "${BASH_SOURCE[0]}")/robot_test_lib.sh"

start_robot --sim --scenario paper --seed 4 --speed 10 --record "$out/session"
# The first map comes with the first scan.
deadline=$((SECONDS + 120))
until node "$node_dir/conformance.mjs" --url "$url" --topics /tilam/map --timeout-s 5 --out "$out/first.json" \
  >/dev/null 2>&1; do
  [ $SECONDS -lt $deadline ] || fail "no map within 120 s"
done

# Connect, take the latched state, leave; again and again while the robot runs.
connections=0
while ! grep -q "run finished" "$out/robot.log"; do
  node "$node_dir/conformance.mjs" --url "$url" \
    --topics /tilam/map,/tilam/scan,/tilam/trajectory,/tilam/pose,/tilam/status --min-messages 1 --timeout-s 10 \
    --out "$out/connection-$connections.json" >"$out/connection-$connections.txt" 2>&1 ||
    fail "connection $connections did not get the latched state: $(cat "$out/connection-$connections.txt")"
  connections=$((connections + 1))
  [ $connections -lt 200 ] || fail "the run did not finish within 200 connections"
done
[ $connections -ge 10 ] || fail "only $connections connections during the run (the loop should manage at least 10)"

scans=$(sed -n 's|.*run finished after \([0-9]*\) scans.*|\1|p' "$out/robot.log")
kill -TERM "${pids[0]}"
wait "${pids[0]}" || fail "the robot exited with $? after SIGTERM"
listed=$(grep -c '"file": "scans/' "$out/session/session.json")
[ "$listed" -eq "$scans" ] || fail "the recording lists $listed scans, the robot processed $scans"
"$tilam" process "$out/session" --no-convergence >"$out/process.txt" 2>&1 || fail "tilam process: $(cat "$out/process.txt")"
echo "$name: passed ($connections connections, each with the latched state; $listed scans recorded)"
