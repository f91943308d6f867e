#!/usr/bin/env bash
# Reproduces the paper's Tables 1-3 on the simulated paper scenario, five seeds (the paper's five trials):
# simulates each session, then runs `tilam compare` on all of them (TILAM, its ablations, the ICP-based SLAM
# baseline and odometry on the same sessions) and writes the comparison as Markdown and JSON; then Table 3 with
# large initial errors, without and with the initial-position search, on three reliefs.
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

# Table 3 with large initial errors and the initial-position search (docs/method.md §Initial-position search):
# the paper's errors plus 1 m per axis, TILAM without and with --init-search 2 (2 m: the 1.41 m horizontal error
# of (1, 1, 1) plus a margin), on the paper's relief, on hills three times as steep, and on a flat world (relief 0).
for relief in 1 3 0; do
  relief_sessions=()
  for seed in "${seeds[@]}"; do
    if [ "$relief" = 1 ]; then
      session="$out/paper-seed$seed"
    else
      session="$out/paper-relief$relief-seed$seed"
      "$tilam" simulate --scenario paper --seed "$seed" --relief "$relief" --out "$session" --force
    fi
    relief_sessions+=("$session")
  done
  for search in 0 2; do
    "$tilam" compare "${relief_sessions[@]}" --methods tilam --no-ablations --convergence-errors 0.1,0.2,0.3,0.4,1.0 \
      --init-search "$search" --markdown "$out/table3-relief$relief-search$search.md" \
      --json "$out/table3-relief$relief-search$search.json" || status=$?
  done
done
echo "paper_tables.sh: wrote $out/table3-relief{1,3,0}-search{0,2}.md (Table 3 with large errors and the search)"
[ "$status" -eq 0 ] || echo "paper_tables.sh: some runs failed; see the rows marked failed" >&2
exit "$status"
