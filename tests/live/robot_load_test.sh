#!/usr/bin/env bash
# Load on tilam-robot --sim: four clients at once -- three of our own (LiveClient, every topic: 10 Hz pose x the
# playback speed, every scan, every map) and one that subscribes to everything and then stops reading. The
# healthy clients must keep their rate (every scan and map, nearly every pose), the stalled one must lose frames
# instead of growing the server's buffer past its bound, and the robot's memory must stay bounded. Every wait is
# bounded; everything is killed on any exit.
#
# Usage: robot_load_test.sh TILAM_ROBOT NODE_DIR OUT_DIR PROBE
set -euo pipefail
robot=$1 node_dir=$2 out=$3 probe=$4
name=robot_load_test
source "$(dirname "${BASH_SOURCE[0]}")/robot_test_lib.sh"

# A 1 MiB client buffer, so that the stalled client reaches it within the run (loopback's socket buffers hold
# several MiB more before the server's buffer even grows).
start_robot --sim --scenario paper --seed 7 --speed 10 --client-buffer-mib 1
robot_pid=${pids[0]}

node "$node_dir/stalled_client.mjs" --url "$url" --seconds 400 >"$out/stalled.txt" 2>&1 &
pids+=($!)
for k in 1 2 3; do
  "$probe" --url "$url" --until-state finished --timeout-s 400 --out "$out/probe-$k.json" >"$out/probe-$k.txt" 2>&1 &
  pids+=($!)
done

# The robot's resident memory, sampled during the run; its peak at the end.
peak_kb=0
while ! grep -q "run finished" "$out/robot.log"; do
  kill -0 "$robot_pid" 2>/dev/null || fail "the robot exited during the run"
  rss=$(awk '/^VmRSS/ {print $2}' "/proc/$robot_pid/status")
  [ "$rss" -gt "$peak_kb" ] && peak_kb=$rss
  [ $SECONDS -lt 400 ] || fail "the run did not finish within 400 s"
  sleep 0.5
done
for k in 1 2 3; do wait "${pids[$((k + 1))]}" || fail "probe $k: $(cat "$out/probe-$k.txt")"; done

# The final status (latched), read while the stalled client is still connected.
"$probe" --url "$url" --until-state finished --timeout-s 60 --status-out "$out/status.json" --out "$out/last.json" \
  >"$out/last.txt" 2>&1 || fail "reading the final status: $(cat "$out/last.txt")"
kill -TERM "${pids[1]}" 2>/dev/null || true

node - "$out" "$peak_kb" <<'JS' || fail "the checks failed"
const fs = require("fs");
const [out, peakKb] = [process.argv[2], Number(process.argv[3])];
const status = JSON.parse(fs.readFileSync(`${out}/status.json`, "utf8"));
const problems = [];
const scansUsed = status.scans_used, merged = status.scans_merged;
for (const k of [1, 2, 3]) {
  const p = JSON.parse(fs.readFileSync(`${out}/probe-${k}.json`, "utf8"));
  const t = p.topics;
  // Every scan and map message (latched, depth 1, but far apart), nearly every pose.
  if ((t["/tilam/scan"]?.count ?? 0) < scansUsed) problems.push(`probe ${k}: ${t["/tilam/scan"]?.count} scans of ${scansUsed}`);
  if ((t["/tilam/map"]?.count ?? 0) < merged) problems.push(`probe ${k}: ${t["/tilam/map"]?.count} maps of ${merged}`);
  const poses = t["/tilam/pose"]?.count ?? 0;
  const ticks = Math.round(status.t_s * 10) + 1;
  if (poses < 0.9 * ticks) problems.push(`probe ${k}: ${poses} poses of ${ticks} IMU ticks (under 90 %)`);
  console.log(`probe ${k}: ${poses}/${ticks} poses, ${t["/tilam/scan"]?.count} scans, ${t["/tilam/map"]?.count} maps`);
}
// The stalled client: the one with the most dropped messages; its buffer stays at the bound (1 MiB) plus at
// most a few messages in flight (a map is about 1 MB).
const clients = status.clients ?? [];
if (clients.length < 2) problems.push(`status lists ${clients.length} clients, expected the stalled one and the reader`);
const stalled = clients.reduce((a, b) => (b.messages_dropped > (a?.messages_dropped ?? -1) ? b : a), null);
if (stalled) {
  console.log(`stalled client: ${stalled.messages_sent} sent, ${stalled.messages_dropped} dropped, at most ${stalled.max_buffered_bytes} bytes waiting`);
  if (!(stalled.messages_dropped > 0)) problems.push("the stalled client lost no message: it was not stalled");
  const bound = 1024 * 1024 + 4 * 1024 * 1024;
  if (!(stalled.max_buffered_bytes <= bound)) problems.push(`the stalled client's buffer reached ${stalled.max_buffered_bytes} bytes (bound ${bound})`);
}
console.log(`robot peak RSS ${(peakKb / 1024).toFixed(0)} MiB`);
if (!(peakKb < 256 * 1024)) problems.push(`the robot's resident memory peaked at ${peakKb} kB (bound 256 MiB)`);
if (problems.length) { console.error(problems.join("\n")); process.exit(1); }
JS
echo "robot_load_test: passed"
