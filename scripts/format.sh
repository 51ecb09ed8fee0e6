#!/usr/bin/env bash
# Formats every C++ source of the repository with .clang-format (clang-format from
# scripts/install-deps.sh). --list prints the files instead. GLSL is formatted by hand.
set -euo pipefail
cd "$(dirname "$0")/.."
list() {
  if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    git ls-files -co --exclude-standard -- '*.cpp' '*.hpp' '*.h'
  else
    find . -path ./build -prune -o \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' \) -print | sed 's#^\./##'
  fi
}
if [ "${1:-}" = "--list" ]; then
  list
  exit 0
fi
list | xargs clang-format -i
