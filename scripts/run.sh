#!/usr/bin/env bash
# The main job on embedded defaults. Until the pipeline exists this is: list the Vulkan devices
# and the one toho picks, then self-test the batched linear kernel on that device against the
# cpu backend. Exits non-zero if the self-test fails.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target toho_cli
build/toho devices
build/toho selftest
