#!/usr/bin/env bash
# Fetches the real third-party data that TILAM's tests and benchmarks read (README "Test data") from each
# dataset's public origin, at the commit its provenance names, and checks every file against the SHA-256 list
# packaging/test-data.sha256. The data is not part of the repository and is never copied into it.
#
#   packaging/get-test-data.sh [--dest DIR] [--check] [--list] [DATASET...]
#
#   --dest DIR  where the datasets go, one folder each (default: $TILAM_TEST_DATA_DIR, else ../shared/data
#               beside the source root, where the tests look by default)
#   --check     download nothing: check the files already in DIR against the list (exit 1 naming every file
#               that is missing or differs)
#   --list      print the datasets, their files and origins, and exit
#   DATASET     only these (default: all): 3dtk-dat-uos kitti00-semantickitti-6frames koide3-gicp-pair
#               libpointmatcher-car-pair
#
# Each file is downloaded to a temporary name beside its place, checked, and only then renamed into place: a
# failed or interrupted download never replaces a good file. Files already present with the right checksum are
# not downloaded again. TILAM_TEST_DATA_ORIGIN replaces the origin's base address (default
# https://raw.githubusercontent.com; a file:// tree of the same layout works too: the tests use one).
#
# The KITTI frames are KITTI's (CC BY-NC-SA 3.0) with SemanticKITTI's labels (CC BY-NC-SA 4.0): non-commercial
# use only. KITTI's own site hands its data out after a registration; these six frames are the copies that the
# SqueezeSegV3 and Patchwork++ repositories publish, fetched from there.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
sums="${root}/packaging/test-data.sha256"
origin=${TILAM_TEST_DATA_ORIGIN:-https://raw.githubusercontent.com}

# dataset | file in the dataset's folder | repository/commit/path at the origin | how to take it ("" or head6)
# Licence files are fetched beside the data; they are not in the checksum list.
sources=(
  "3dtk-dat-uos|scan000.3d|3DTK/3DTK/672da12f091aad3d865229bb8a3ba792a4c37c74/dat/scan000.3d|"
  "3dtk-dat-uos|scan000.pose|3DTK/3DTK/672da12f091aad3d865229bb8a3ba792a4c37c74/dat/scan000.pose|"
  "3dtk-dat-uos|scan001.3d|3DTK/3DTK/672da12f091aad3d865229bb8a3ba792a4c37c74/dat/scan001.3d|"
  "3dtk-dat-uos|scan001.pose|3DTK/3DTK/672da12f091aad3d865229bb8a3ba792a4c37c74/dat/scan001.pose|"
  "3dtk-dat-uos|scan002.3d|3DTK/3DTK/672da12f091aad3d865229bb8a3ba792a4c37c74/dat/scan002.3d|"
  "3dtk-dat-uos|scan002.pose|3DTK/3DTK/672da12f091aad3d865229bb8a3ba792a4c37c74/dat/scan002.pose|"
  "3dtk-dat-uos|LICENSING.3DTK.txt|3DTK/3DTK/672da12f091aad3d865229bb8a3ba792a4c37c74/LICENSING|"
  "kitti00-semantickitti-6frames|000000.bin|chenfengxu714/SqueezeSegV3/d12c16312e4f634bcf844200b6de87bf841575ca/sample_data/sequences/00/velodyne/000000.bin|"
  "kitti00-semantickitti-6frames|000001.bin|chenfengxu714/SqueezeSegV3/d12c16312e4f634bcf844200b6de87bf841575ca/sample_data/sequences/00/velodyne/000001.bin|"
  "kitti00-semantickitti-6frames|000002.bin|chenfengxu714/SqueezeSegV3/d12c16312e4f634bcf844200b6de87bf841575ca/sample_data/sequences/00/velodyne/000002.bin|"
  "kitti00-semantickitti-6frames|000000.label|chenfengxu714/SqueezeSegV3/d12c16312e4f634bcf844200b6de87bf841575ca/sample_data/sequences/00/velodyne/000000.label|"
  "kitti00-semantickitti-6frames|000001.label|chenfengxu714/SqueezeSegV3/d12c16312e4f634bcf844200b6de87bf841575ca/sample_data/sequences/00/velodyne/000001.label|"
  "kitti00-semantickitti-6frames|000002.label|chenfengxu714/SqueezeSegV3/d12c16312e4f634bcf844200b6de87bf841575ca/sample_data/sequences/00/velodyne/000002.label|"
  "kitti00-semantickitti-6frames|LICENSE.SqueezeSegV3.txt|chenfengxu714/SqueezeSegV3/d12c16312e4f634bcf844200b6de87bf841575ca/LICENSE|"
  "kitti00-semantickitti-6frames|000003.bin|url-kaist/patchwork-plusplus/b608129a4549523067eae461da656195026cd7ca/data/000003.bin|"
  "kitti00-semantickitti-6frames|000004.bin|url-kaist/patchwork-plusplus/b608129a4549523067eae461da656195026cd7ca/data/000004.bin|"
  "kitti00-semantickitti-6frames|000005.bin|url-kaist/patchwork-plusplus/b608129a4549523067eae461da656195026cd7ca/data/000005.bin|"
  "kitti00-semantickitti-6frames|LICENSE.patchwork-plusplus.txt|url-kaist/patchwork-plusplus/b608129a4549523067eae461da656195026cd7ca/LICENSE|"
  "kitti00-semantickitti-6frames|poses_00_first6_with_time.txt|ouoz/egusa/c88aef59c217983d85a2acef48eb8165611b1341/poses/00.txt|head6"
  "koide3-gicp-pair|251370668.pcd|koide3/fast_gicp/df839a89a3cc04b8e94cbfecf46330a7c01fbea4/data/251370668.pcd|"
  "koide3-gicp-pair|251371071.pcd|koide3/fast_gicp/df839a89a3cc04b8e94cbfecf46330a7c01fbea4/data/251371071.pcd|"
  "koide3-gicp-pair|fast_gicp_relative.txt|koide3/fast_gicp/df839a89a3cc04b8e94cbfecf46330a7c01fbea4/data/relative.txt|"
  "koide3-gicp-pair|LICENSE.fast_gicp.txt|koide3/fast_gicp/df839a89a3cc04b8e94cbfecf46330a7c01fbea4/LICENSE|"
  "koide3-gicp-pair|small_gicp_T_target_source.txt|koide3/small_gicp/aea131352e0d362d3e579a334c477cfafa5ee5eb/data/T_target_source.txt|"
  "koide3-gicp-pair|LICENSE.small_gicp.txt|koide3/small_gicp/aea131352e0d362d3e579a334c477cfafa5ee5eb/LICENSE|"
  "libpointmatcher-car-pair|car_cloud400.csv|norlab-ulaval/libpointmatcher/c44ce315f293f0a03f36cf083a42e398f895d1a7/examples/data/car_cloud400.csv|"
  "libpointmatcher-car-pair|car_cloud401.csv|norlab-ulaval/libpointmatcher/c44ce315f293f0a03f36cf083a42e398f895d1a7/examples/data/car_cloud401.csv|"
  "libpointmatcher-car-pair|carCloudList.csv|norlab-ulaval/libpointmatcher/c44ce315f293f0a03f36cf083a42e398f895d1a7/examples/data/carCloudList.csv|"
  "libpointmatcher-car-pair|LICENSE.libpointmatcher.txt|norlab-ulaval/libpointmatcher/c44ce315f293f0a03f36cf083a42e398f895d1a7/LICENSE|"
)

usage() { sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; }
die() {
  echo "get-test-data: $*" >&2
  exit 1
}

dest=${TILAM_TEST_DATA_DIR:-${root}/../shared/data}
check_only=0
wanted=()
while [ $# -gt 0 ]; do
  case $1 in
    --dest)
      [ $# -ge 2 ] || die "--dest needs a directory"
      dest=$2
      shift 2
      ;;
    --check) check_only=1 && shift ;;
    --list)
      for s in "${sources[@]}"; do IFS='|' read -r d f p _ <<<"${s}" && echo "${d}/${f}  <-  ${origin}/${p}"; done
      exit 0
      ;;
    -h | --help) usage && exit 0 ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) wanted+=("$1") && shift ;;
  esac
done

all_datasets=$(for s in "${sources[@]}"; do echo "${s%%|*}"; done | sort -u)
if [ ${#wanted[@]} -eq 0 ]; then
  mapfile -t wanted <<<"${all_datasets}"
fi
for d in "${wanted[@]}"; do
  grep -qx -- "${d}" <<<"${all_datasets}" || die "unknown dataset '${d}'; the datasets: $(echo ${all_datasets})"
done
is_wanted() {
  local d
  for d in "${wanted[@]}"; do [ "$d" = "$1" ] && return 0; done
  return 1
}

# The listed SHA-256 of dataset/file, empty when the file is not in the list.
listed_sum() { awk -v f="$1" '$2 == f { print $1 }' "${sums}"; }
file_sum() { sha256sum "$1" | cut -d' ' -f1; }

fetch() {  # fetch URL OUT
  if command -v curl >/dev/null 2>&1; then
    curl --fail --silent --show-error --location --retry 2 --output "$2" "$1"
  elif command -v wget >/dev/null 2>&1; then
    wget --quiet --output-document="$2" "$1"
  else
    die "neither curl nor wget is installed (apt-get install curl)"
  fi
}

if [ "${check_only}" -eq 0 ]; then
  if is_wanted kitti00-semantickitti-6frames; then
    echo "get-test-data: kitti00-semantickitti-6frames is KITTI's data (CC BY-NC-SA 3.0) with SemanticKITTI's labels"
    echo "  (CC BY-NC-SA 4.0): non-commercial use only. KITTI's own site hands it out after a registration; these"
    echo "  six frames are the copies that the SqueezeSegV3 and Patchwork++ repositories publish."
  fi
  fetched=0 kept=0
  for s in "${sources[@]}"; do
    IFS='|' read -r d f p how <<<"${s}"
    is_wanted "${d}" || continue
    out="${dest}/${d}/${f}"
    want=$(listed_sum "${d}/${f}")
    if [ -f "${out}" ] && { [ -z "${want}" ] || [ "$(file_sum "${out}")" = "${want}" ]; }; then
      kept=$((kept + 1))
      continue
    fi
    mkdir -p "${dest}/${d}"
    tmp="${out}.part.$$"
    trap 'rm -f "${tmp}"' EXIT
    echo "get-test-data: ${d}/${f} <- ${origin}/${p}"
    fetch "${origin}/${p}" "${tmp}" || die "could not fetch ${origin}/${p} (for ${d}/${f})"
    if [ "${how}" = head6 ]; then
      head -n 6 "${tmp}" >"${tmp}.head" && mv "${tmp}.head" "${tmp}"
    fi
    got=$(file_sum "${tmp}")
    if [ -n "${want}" ] && [ "${got}" != "${want}" ]; then
      rm -f "${tmp}"
      die "${origin}/${p}: SHA-256 ${got} is not the listed ${want} of ${d}/${f}; nothing was replaced"
    fi
    mv -f "${tmp}" "${out}"
    trap - EXIT
    fetched=$((fetched + 1))
  done
  echo "get-test-data: ${fetched} file(s) fetched, ${kept} already in place, in ${dest}"
fi

# Check every listed file of the wanted datasets.
bad=0 good=0
while read -r want f; do
  case ${want} in "" | \#*) continue ;; esac
  is_wanted "${f%%/*}" || continue
  path="${dest}/${f}"
  if [ ! -f "${path}" ]; then
    echo "get-test-data: missing: ${path}" >&2
    bad=$((bad + 1))
  elif [ "$(file_sum "${path}")" != "${want}" ]; then
    echo "get-test-data: differs from the listed SHA-256: ${path}" >&2
    bad=$((bad + 1))
  else
    good=$((good + 1))
  fi
done <"${sums}"
if [ "${bad}" -gt 0 ]; then
  die "${bad} file(s) missing or different in ${dest} (${good} good); run packaging/get-test-data.sh to fetch them"
fi
echo "get-test-data: ${good} file(s) match packaging/test-data.sha256 in ${dest}"
