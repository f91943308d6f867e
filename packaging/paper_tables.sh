#!/usr/bin/env bash
# Reproduces the paper's Tables 1-3 on the simulated paper scenario, five seeds (the paper's five trials):
# simulates each session, then runs `tilam compare` on all of them (TILAM, its ablations, the ICP-based SLAM
# baseline and odometry on the same sessions) and writes the comparison as Markdown and JSON.
#
#   packaging/paper_tables.sh [OUT_DIR] [SEEDS...]     (defaults: paper-tables/, seeds 1 2 3 4 5)
#
# Needs a built tree (packaging/demo.sh or packaging/test.sh builds one): the newer of build/release and
# build/ci, or the binary named by $TILAM.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-paper-tables}"
shift || true
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(1 2 3 4 5)

tilam="${TILAM:-}"
if [ -z "$tilam" ]; then
  for dir in build/release build/ci; do
    candidate="$root/$dir/app/tilam"
    if [ -x "$candidate" ] && { [ -z "$tilam" ] || [ "$candidate" -nt "$tilam" ]; }; then
      tilam="$candidate"
    fi
  done
fi
[ -n "$tilam" ] || { echo "paper_tables.sh: no built tilam; run packaging/demo.sh or packaging/test.sh first" >&2; exit 1; }

mkdir -p "$out"
sessions=()
for seed in "${seeds[@]}"; do
  session="$out/paper-seed$seed"
  "$tilam" simulate --scenario paper --seed "$seed" --out "$session" --force
  sessions+=("$session")
done
# A failed run is a row of the tables (and exit 1): the tables are still written.
status=0
"$tilam" compare "${sessions[@]}" --markdown "$out/compare.md" --json "$out/compare.json" || status=$?
echo "paper_tables.sh: wrote $out/compare.md and $out/compare.json"
[ "$status" -eq 0 ] || echo "paper_tables.sh: some runs failed; see the rows marked failed" >&2
exit "$status"
