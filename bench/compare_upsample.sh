#!/usr/bin/env bash
# Frame-parallel upsampling on the engine's backends beside the PyTorch reference, on the same
# motions (the keyframes upsample_bench writes) and machine, one after the other in one run;
# prints one JSON (docs/UPSAMPLING.md has the figures and the command).
#
#   bench/compare_upsample.sh [--motions 1,64,1024] [--schedules 30,60,120,240,random] [--repeats N]
#
# The engine runs the embedded default model, PyTorch the file it was built from.
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
build/bench/upsample_bench "$@" --keyframes-out "$work/keyframes.npz" > "$work/engine.json"
/usr/bin/python3 python/bench_upsample.py --model models/toho-demo-procedural.safetensors \
  --keyframes "$work/keyframes.npz" "$@" > "$work/torch.json"
/usr/bin/python3 bench/merge_upsample.py "$work/engine.json" "$work/torch.json"
