#!/usr/bin/env bash
# Installs pinned npm packages into tools/NAME/ for a test: idempotent (nothing happens when the
# first package is there at its version), Debian's nodejs and npm installed first when missing.
#   scripts/install-npm-tool.sh NAME PACKAGE@VERSION [PACKAGE@VERSION ...]
# Exit status 77 (ctest's skip code) means node or a package could not be fetched; any other
# failure is 1.
set -euo pipefail

name=$1
shift
first=$1
package=${first%@*}
version=${first##*@}
root=$(cd "$(dirname "$0")/.." && pwd)
target="$root/tools/$name"
manifest="$target/node_modules/$package/package.json"

installed() { [ -f "$manifest" ] && grep -q "\"version\": *\"$version\"" "$manifest"; }
if installed; then
  exit 0
fi

if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "install-npm-tool: installing nodejs and npm" >&2
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  if ! { $sudo apt-get update -qq && $sudo apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null; }; then
    echo "install-npm-tool: cannot install nodejs/npm" >&2
    exit 77
  fi
fi

# npm installs into a staging folder whose node_modules is then renamed into place, so that a
# reader never sees a half-installed tool (ctest may run the tests that use it in parallel).
# The staging folder is inside the ignored target folder.
mkdir -p "$target"
staging=$(mktemp -d "$target/.staging.XXXXXX")
trap 'rm -rf "$staging"' EXIT
echo "install-npm-tool: npm install $*" >&2
if ! npm install --prefix "$staging" --no-audit --no-fund --loglevel=error "$@" >&2; then
  # The registry is a network service: without it the test is skipped, not failed.
  echo "install-npm-tool: npm could not fetch $* (no registry?)" >&2
  exit 77
fi
rm -rf "$target/node_modules"
# -T: fail instead of moving into a node_modules another install put there meanwhile.
mv -T "$staging/node_modules" "$target/node_modules" 2>/dev/null || installed
