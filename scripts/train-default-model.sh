#!/usr/bin/env bash
# Re-makes the embedded default model from nothing (docs/TRAINING.md): the procedural body and
# data set, the three networks trained on the CPU within a wall-clock budget, the evaluation on
# held-out sequences, and the fp16 export to models/toho-demo-procedural.safetensors (with its
# training log and evaluation as .train.json and .evaluation.json beside it).
#   scripts/train-default-model.sh [WORK_DIR] [MINUTES]
set -euo pipefail
cd "$(dirname "$0")/.."
work="${1:-train-work}"
minutes="${2:-60}"
mkdir -p "$work"
scripts/build.sh --target toho_cli
build/toho body --npz "$work/body.npz" --force
/usr/bin/python3 python/tools/make_procedural_dataset.py --body "$work/body.npz" --toho build/toho \
  --sequences 2400 --seed 1 --out "$work/train.npz"
/usr/bin/python3 python/tools/make_procedural_dataset.py --body "$work/body.npz" --toho build/toho \
  --sequences 120 --seed 2 --out "$work/test.npz"
/usr/bin/python3 python/toho_train/train.py --data "$work/train.npz" --body "$work/body.npz" --preset demo --contact-head \
  --minutes "$minutes" --seed 0 --dtype F16 --out "$work/model.safetensors"
/usr/bin/python3 python/tools/evaluate.py --model "$work/model.safetensors" --body "$work/body.npz" \
  --data "$work/test.npz" --toho build/toho --json "$work/evaluation.json"
cp "$work/model.safetensors" models/toho-demo-procedural.safetensors
cp "$work/model.safetensors.train.json" models/toho-demo-procedural.train.json
cp "$work/evaluation.json" models/toho-demo-procedural.evaluation.json
echo "wrote models/toho-demo-procedural.{safetensors,train.json,evaluation.json}; rebuild to embed it (scripts/build.sh)"
