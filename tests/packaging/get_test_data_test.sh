#!/usr/bin/env bash
# packaging/get-test-data.sh against the real test data: its checksum list matches the data directory the tests
# read (argument 1); fetched from a file:// copy of the origins' layout made from that data, it reproduces the
# data byte for byte; a corrupted download is refused and replaces nothing; a damaged or missing file fails
# --check, naming it. Exits 77 (CTest: skipped) when the data directory is absent, 1 when CI is set.
set -euo pipefail
script="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)/packaging/get-test-data.sh"
data=${TILAM_TEST_DATA_DIR:-$1}
if [ ! -d "${data}" ]; then
  echo "real data not found in ${data} (set TILAM_TEST_DATA_DIR, or fetch it with packaging/get-test-data.sh)"
  case ${CI:-} in "" | 0 | false) exit 77 ;; *) echo "CI is set: that is a failure" >&2 && exit 1 ;; esac
fi
work=$(mktemp -d)
trap 'rm -rf "${work}"' EXIT
failures=0
fail() {
  echo "FAILED: $*" >&2
  failures=$((failures + 1))
}
expect_fail() {  # expect_fail WHAT PATTERN COMMAND...: the command exits 1 and its stderr matches PATTERN
  local what=$1 pattern=$2 status=0
  shift 2
  "$@" >"${work}/out" 2>"${work}/err" || status=$?
  [ "${status}" -eq 1 ] || fail "${what}: exit ${status}, expected 1"
  grep -q -- "${pattern}" "${work}/err" || fail "${what}: stderr lacks '${pattern}': $(cat "${work}/err")"
}
unset TILAM_TEST_DATA_DIR

# 1. The list matches the data the tests read.
"${script}" --check --dest "${data}" || fail "--check on ${data}"

# 2. A mirror of the origins' layout, made from that data: each source path holds the dataset's file (the
#    KITTI poses file with further lines after the six the script keeps, as in the full upstream file).
mirror="${work}/mirror"
while read -r target _ url; do
  rel=${url#https://raw.githubusercontent.com/}
  mkdir -p "$(dirname "${mirror}/${rel}")"
  cp "${data}/${target}" "${mirror}/${rel}"
  case ${target} in */poses_00_first6_with_time.txt) echo "7.000000e-01 1 0 0 0 0 1 0 0 0 0 1 0" >>"${mirror}/${rel}" ;; esac
done < <("${script}" --list)
export TILAM_TEST_DATA_ORIGIN="file://${mirror}"
dest="${work}/dest"
"${script}" --dest "${dest}" >"${work}/fetch.log" || fail "fetch from the mirror: $(cat "${work}/fetch.log")"
while read -r sum f; do
  case ${sum} in "" | \#*) continue ;; esac
  cmp -s "${data}/${f}" "${dest}/${f}" || fail "fetched ${f} differs from ${data}/${f}"
done <"$(dirname "${script}")/test-data.sha256"
"${script}" --dest "${dest}" >"${work}/again.log" || fail "a second fetch: $(cat "${work}/again.log")"
grep -q " 0 file(s) fetched" "${work}/again.log" || fail "a second fetch downloaded files again: $(cat "${work}/again.log")"

# 3. A corrupted download is refused, names the file, leaves no partial file and replaces nothing.
pcd=koide3-gicp-pair/251370668.pcd
rel=$(grep -F "${pcd} " <(env -u TILAM_TEST_DATA_ORIGIN "${script}" --list) | sed 's|.*raw.githubusercontent.com/||')
printf 'X' | dd of="${mirror}/${rel}" bs=1 seek=1000 conv=notrunc status=none
rm "${dest}/${pcd}"
expect_fail "corrupted download" "251370668.pcd" "${script}" --dest "${dest}" koide3-gicp-pair
[ ! -e "${dest}/${pcd}" ] || fail "the corrupted download was installed"
ls "${dest}/koide3-gicp-pair" | grep -q part && fail "a partial file was left behind"
cp "${data}/${pcd}" "${dest}/${pcd}"
"${script}" --dest "${dest}" koide3-gicp-pair >/dev/null || fail "a good file in place was fetched again"
cmp -s "${data}/${pcd}" "${dest}/${pcd}" || fail "a good file in place was replaced"

# 4. --check names a damaged file and a missing one; a fetch repairs them from a good origin.
printf 'X' | dd of="${dest}/${pcd}" bs=1 seek=1000 conv=notrunc status=none
expect_fail "damaged file" "differs from the listed SHA-256: ${dest}/${pcd}" "${script}" --check --dest "${dest}"
rm "${dest}/3dtk-dat-uos/scan001.pose"
expect_fail "missing file" "missing: ${dest}/3dtk-dat-uos/scan001.pose" "${script}" --check --dest "${dest}"
cp "${data}/${pcd}" "${mirror}/${rel}"
"${script}" --dest "${dest}" >/dev/null || fail "repairing fetch"
"${script}" --check --dest "${dest}" >/dev/null || fail "--check after the repair"

# 5. Bad arguments name themselves.
expect_fail "unknown dataset" "unknown dataset 'moon'" "${script}" --dest "${dest}" moon
expect_fail "unknown option" "unknown option --fast" "${script}" --fast

if [ "${failures}" -gt 0 ]; then
  echo "${failures} check(s) failed" >&2
  exit 1
fi
echo "get-test-data: checksums, fetch, refusal and repair all as expected"
