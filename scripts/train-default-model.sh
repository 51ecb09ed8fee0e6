#!/usr/bin/env bash
# Re-makes the embedded default model from nothing (docs/TRAINING.md): the procedural body and
# the wide procedural data set at 60 fps, the three networks trained on the CPU with the
# continuous-tau recipe, in two processes (one per core: the object sampler and the goal net in
# one, the inbetweener in the other) combined into one file, the evaluation and the quality gate
# on held-out sequences, and the fp16 export to models/toho-demo-procedural.safetensors (with its
# training logs, evaluation and gate figures beside it).
# The inbetweener then goes on for MORE_MINUTES from where it stopped (--init-inbetween, a lower
# learning rate after a warm-up), in one process after the first two.
#   scripts/train-default-model.sh [WORK_DIR] [MINUTES] [MORE_MINUTES]
set -euo pipefail
cd "$(dirname "$0")/.."
work="${1:-train-work}"
minutes="${2:-58}"
more_minutes="${3:-95}"
mkdir -p "$work/a" "$work/b" "$work/c"
scripts/build.sh --target toho_cli
build/toho body --npz "$work/body.npz" --force
/usr/bin/python3 python/tools/make_procedural_dataset.py --body "$work/body.npz" --toho build/toho \
  --sequences 4000 --seed 1 --jobs 2 --out "$work/train.npz"
/usr/bin/python3 python/tools/make_procedural_dataset.py --body "$work/body.npz" --toho build/toho \
  --sequences 240 --seed 2 --jobs 2 --out "$work/test.npz"
common=(--data "$work/train.npz" --body "$work/body.npz" --preset demo --contact-head --seed 0 --dtype F16)
# The first run builds the samples cache; the second starts once it is there.
/usr/bin/python3 python/toho_train/train.py "${common[@]}" --minutes "$minutes" --split 0.15,0.85,0 \
  --out "$work/a/model.safetensors" > "$work/a/train.log" 2>&1 &
first=$!
until grep -q "samples: " "$work/a/train.log" 2> /dev/null || ! kill -0 "$first" 2> /dev/null; do sleep 10; done
/usr/bin/python3 python/toho_train/train.py "${common[@]}" --minutes "$minutes" --split 0,0,1 \
  --time-frequencies 6 --weights inbetween.accel=0.01 --log-every 120 \
  --out "$work/b/model.safetensors" > "$work/b/train.log" 2>&1
wait "$first"
/usr/bin/python3 python/toho_train/train.py "${common[@]}" --minutes "$more_minutes" --split 0,0,1 \
  --time-frequencies 6 --weights inbetween.accel=0.01 --log-every 300 \
  --init-inbetween "$work/b/model.safetensors" --lr inbetween=2.5e-4 \
  --provenance "inbetweener warm-started from the $minutes-minute run (--init-inbetween) and trained $more_minutes more minutes" \
  --out "$work/c/model.safetensors" > "$work/c/train.log" 2>&1
/usr/bin/python3 python/tools/combine_models.py --out "$work/model.safetensors" \
  object_sampler,goal_net="$work/a/model.safetensors" inbetween="$work/c/model.safetensors"
/usr/bin/python3 -c "import json, sys; json.dump({'object_sampler,goal_net': json.load(open(sys.argv[1])), 'inbetween': json.load(open(sys.argv[2])), 'inbetween (continued)': json.load(open(sys.argv[3]))}, open(sys.argv[4], 'w'), indent=1)" \
  "$work/a/model.safetensors.train.json" "$work/b/model.safetensors.train.json" "$work/c/model.safetensors.train.json" \
  "$work/model.safetensors.train.json"
/usr/bin/python3 python/tools/evaluate.py --model "$work/model.safetensors" --body "$work/body.npz" \
  --data "$work/test.npz" --toho build/toho --json "$work/evaluation.json"
/usr/bin/python3 python/tools/evaluate.py --gate --model "$work/model.safetensors" --body "$work/body.npz" \
  --data "$work/test.npz" --toho build/toho --gate-requests 24 --json "$work/gate.json" | tee "$work/gate.txt" || true
/usr/bin/python3 python/tools/evaluate.py --gate --refine off --model "$work/model.safetensors" --body "$work/body.npz" \
  --data "$work/test.npz" --toho build/toho --gate-requests 24 --json "$work/gate-raw.json" | tee "$work/gate-raw.txt" || true
cp "$work/model.safetensors" models/toho-demo-procedural.safetensors
cp "$work/model.safetensors.train.json" models/toho-demo-procedural.train.json
cp "$work/evaluation.json" models/toho-demo-procedural.evaluation.json
cp "$work/gate.json" docs/quality/gate-default.json
cp "$work/gate.txt" docs/quality/gate-default.txt
cp "$work/gate-raw.json" docs/quality/gate-default-raw.json
cp "$work/gate-raw.txt" docs/quality/gate-default-raw.txt
echo "wrote models/toho-demo-procedural.{safetensors,train.json,evaluation.json} and docs/quality/gate-default.*;" \
  "rebuild to embed it (scripts/build.sh)"
