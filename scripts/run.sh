#!/usr/bin/env bash
# The main job on embedded defaults: `toho generate` with no arguments (the embedded default
# model, the procedural body standing on the ground, a built-in mug on a table ahead, the
# model's first task) writes one human-object interaction as .glb, .npz and .json into
# toho-out/ and prints where they are.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target toho_cli
build/toho generate --force "$@"
