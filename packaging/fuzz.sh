#!/usr/bin/env bash
# Fuzzes every reader of outside bytes (tests/fuzz): configures build/fuzz with clang 14 and TILAM_FUZZ=ON
# (core, io and the fuzz targets only, under AddressSanitizer and UndefinedBehaviorSanitizer), builds, and runs
# each target for a bounded time on a temporary copy of its seed corpus (the committed corpus is not modified).
# Fails when any target crashes, leaks, hangs (a single input over FUZZ_TIMEOUT_S), runs out of memory or hits
# undefined behaviour; the reproducer is kept in build/fuzz/findings/<target>/. Prints executions per target.
#
#   packaging/fuzz.sh [target...]      default: all targets
#   FUZZ_SECONDS=20                    time per target (-max_total_time)
#   FUZZ_TIMEOUT_S=10 FUZZ_RSS_MB=2048 per-input time limit and memory limit
#   FUZZ_JOBS=$(nproc)                 targets fuzzed at the same time
#   TILAM_TEST_DATA_DIR=../shared/data the real test data (README "Test data"): where it is, the first 64 KiB of
#                                      its files join the seeds of the readers of their formats
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

seconds=${FUZZ_SECONDS:-20}
timeout_s=${FUZZ_TIMEOUT_S:-10}
rss_mb=${FUZZ_RSS_MB:-2048}
build=build/fuzz

mkdir -p "${build}"
if ! cmake -S . -B "${build}" -G Ninja -DTILAM_FUZZ=ON -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  >"${build}/configure.log" 2>&1; then
  cat "${build}/configure.log" >&2
  exit 1
fi
cmake --build "${build}" -j "$(nproc)" --target fuzz_targets

if [ $# -gt 0 ]; then
  targets=("$@")
else
  mapfile -t targets < <(cd tests/fuzz && ls fuzz_*.cpp | sed 's/^fuzz_//; s/\.cpp$//')
fi

data=${TILAM_TEST_DATA_DIR:-../shared/data}

# The real files that seed a target, where the test data is present (none otherwise).
real_seeds() {
  local pattern
  case $1 in
    pcd) pattern="koide3-gicp-pair/*.pcd" ;;
    text_cloud) pattern="libpointmatcher-car-pair/car_cloud*.csv" ;;
    uos_3d) pattern="3dtk-dat-uos/scan000.3d" ;;
    uos_pose) pattern="3dtk-dat-uos/*.pose" ;;
    kitti_bin) pattern="kitti00-semantickitti-6frames/000000.bin" ;;
    transform) pattern="koide3-gicp-pair/*gicp_*.txt" ;;
    *) return 0 ;;
  esac
  compgen -G "${data}/${pattern}" || true
}

work=$(mktemp -d)
trap 'rm -rf "${work}"' EXIT

# One target: fuzz it, then write its table row to ${work}/<target>.row and "failed" to ${work}/<target>.failed.
fuzz_one() {
  local t=$1 corpus="${work}/${1}" log="${build}/findings/${1}/fuzz.log" start=${SECONDS} status=0 dict=()
  mkdir -p "${corpus}" "${build}/findings/${t}"
  cp tests/fuzz/corpus/"${t}"/* "${corpus}/"
  local f
  while IFS= read -r f; do head -c 65536 "${f}" >"${corpus}/real_$(basename "${f}")"; done < <(real_seeds "${t}")
  [ -f "tests/fuzz/dict/${t}.dict" ] && dict=(-dict="tests/fuzz/dict/${t}.dict")
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ASAN_OPTIONS=detect_leaks=1 \
    "${build}/tests/fuzz/fuzz_${t}" "${corpus}" "${dict[@]}" -max_total_time="${seconds}" \
    -timeout="${timeout_s}" -rss_limit_mb="${rss_mb}" -malloc_limit_mb="${rss_mb}" -max_len=65536 \
    -artifact_prefix="${build}/findings/${t}/" -print_final_stats=1 >"${log}" 2>&1 || status=$?
  local execs result=ok
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "${log}" | tail -n 1)
  if [ "${status}" -ne 0 ]; then
    result="FAILED (exit ${status}; see ${log})"
    touch "${work}/${t}.failed"
  fi
  printf '%-14s %12s %8s  %s\n' "${t}" "${execs:-?}" "$((SECONDS - start))" "${result}" >"${work}/${t}.row"
}

# The targets run side by side, one per core (each fuzzer is single-threaded).
jobs=${FUZZ_JOBS:-$(nproc)}
start_all=${SECONDS}
for t in "${targets[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "${jobs}" ]; do wait -n || true; done
  fuzz_one "${t}" &
done
wait
failed=()
printf '%-14s %12s %8s  %s\n' target executions seconds result
for t in "${targets[@]}"; do
  cat "${work}/${t}.row"
  [ -e "${work}/${t}.failed" ] && failed+=("${t}")
done
echo "fuzz: ${#targets[@]} target(s) in $((SECONDS - start_all)) s, ${jobs} at a time"
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in: ${failed[*]}" >&2
  for t in "${failed[@]}"; do grep -E 'ERROR|SUMMARY|contract broken|runtime error' "${build}/findings/${t}/fuzz.log" | head -n 5 >&2; done
  exit 1
fi
