#!/usr/bin/env bash
# Installs the conformance client into a directory outside the source tree (normally the build tree):
# copies package.json, package-lock.json and the .mjs scripts there and runs `npm ci` in it, so
# node_modules never lands in the source tree. Node resolves the packages from the scripts' own directory,
# so run the copies: node <dir>/conformance.mjs ...
# Usage: install.sh <directory>    (npm ci is skipped when that directory is already installed from the
# same package-lock.json). Needs node and npm (packaging/bootstrap.sh installs them) and the npm registry.
set -euo pipefail

if [ $# -ne 1 ] || [ -z "$1" ]; then
  echo "usage: $0 <directory>" >&2
  exit 64
fi
src="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
dest="$1"

for tool in node npm; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "install.sh: '$tool' not found; run packaging/bootstrap.sh (Debian packages nodejs and npm)" >&2
    exit 1
  fi
done
mkdir -p "$dest"
if [ "$(cd "$dest" && pwd -P)" = "$(cd "$src" && pwd -P)" ]; then
  echo "install.sh: $dest is the source directory; give a directory in the build tree" >&2
  exit 64
fi
cp "$src/conformance.mjs" "$src/check.mjs" "$src/check.test.mjs" "$src/robot_checks.mjs" "$src/stalled_client.mjs" "$dest/"
if [ -d "$dest/node_modules" ] && cmp -s "$src/package-lock.json" "$dest/package-lock.json"; then
  echo "install.sh: $dest already installed from this package-lock.json"
  exit 0
fi
cp "$src/package.json" "$src/package-lock.json" "$dest/"
# Exactly the locked versions, no install scripts (none of the packages needs one).
(cd "$dest" && npm ci --ignore-scripts --no-audit --no-fund)
echo "install.sh: installed into $dest"
