#!/usr/bin/env bash
# The engine's motion inbetweener beside the PyTorch reference, on the same model file and
# machine, one after the other in one run; prints one JSON with both and their ratios.
#
#   bench/compare_inbetween.sh [MODEL] [--batches 1,64,1024] [--frames 64,512] [--repeats N]
#
# MODEL defaults to build/paper.safetensors, made with `toho init-weights --preset paper`.
set -euo pipefail
cd "$(dirname "$0")/.."
model=build/paper.safetensors
if [ $# -gt 0 ] && [ "${1#--}" = "$1" ]; then model=$1; shift; fi
[ -f "$model" ] || build/toho init-weights --preset paper --seed 1 --out "$model" >&2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
build/bench/inbetween_bench --model "$model" "$@" > "$work/engine.json"
/usr/bin/python3 python/bench_inbetween.py --model "$model" "$@" > "$work/torch.json"
/usr/bin/python3 bench/merge_inbetween.py "$work/engine.json" "$work/torch.json"
