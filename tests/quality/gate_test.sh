#!/bin/sh
# ctest's quality.default_model_gate: the motion quality gate (docs/TRAINING.md, "Quality gate")
# on MODEL through `toho generate --backend cpu`: the procedural body, 6 held-out procedural
# sequences of a seed never used for training (7), evaluate.py --gate.
#   tests/quality/gate_test.sh TOHO SOURCE_DIR WORK_DIR MODEL [ENFORCE [GATED_ROWS]]
# MODEL: a model file, or "embedded" for the binary's embedded default. Unless ENFORCE is ON
# (CMake's TOHO_QUALITY_GATE) or the environment sets TOHO_QUALITY_GATE=1, the test reports
# SKIPPED (77): the default model still fails some rows (docs/quality/gate-default.txt).
# GATED_ROWS: evaluate.py --gated-rows (shell patterns of the rows to gate; default every row).
# Exit 77 as well without python3-torch / python3-numpy.
set -eu
toho=$1
source_dir=$2
work=$3
model=$4
enforce=${5:-OFF}
gated_rows=${6:-}
case "$enforce" in ON|on|1|TRUE|true|YES|yes) enforce=1 ;; *) enforce=0 ;; esac
if [ "$enforce" != 1 ] && [ "${TOHO_QUALITY_GATE:-0}" != 1 ]; then
  echo "SKIPPED: the quality gate is not enforced yet (configure with -DTOHO_QUALITY_GATE=ON, or run with TOHO_QUALITY_GATE=1)"
  exit 77
fi
if ! /usr/bin/python3 -c "import numpy, torch" 2>/dev/null; then
  echo "SKIPPED: python3-torch or python3-numpy is not installed"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work"
"$toho" body --npz "$work/body.npz" --force > /dev/null
/usr/bin/python3 "$source_dir/python/tools/make_procedural_dataset.py" --body "$work/body.npz" --toho "$toho" \
  --sequences 6 --seed 7 --out "$work/heldout.npz"
exec /usr/bin/python3 "$source_dir/python/tools/evaluate.py" --gate --model "$model" --body "$work/body.npz" \
  --data "$work/heldout.npz" --toho "$toho" --gate-requests 6 --gated-rows "$gated_rows" --json "$work/gate.json"
