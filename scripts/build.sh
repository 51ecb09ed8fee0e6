#!/usr/bin/env bash
# Installs what is missing, then configures and builds toho-vk (Release) in ./build.
# Extra arguments are passed to `cmake --build` (for example `--target toho_cli`).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" "$@"
