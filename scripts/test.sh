#!/usr/bin/env bash
# Builds everything and runs every test (GoogleTest under ctest) with the Vulkan validation
# layer on. Tests run one at a time: on a 2-core machine, two lavapipe processes running beside
# each other slowed the suite from about 20 s to 3 minutes (their worker threads contend).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
cd build
ctest --output-on-failure --timeout 600
