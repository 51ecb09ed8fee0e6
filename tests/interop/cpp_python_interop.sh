#!/usr/bin/env bash
# The toho-weights format across the two implementations: a model written by C++ (in each
# dtype) is read and run by python/, rewritten by python/ with every tensor byte kept, and
# the python copy loads in C++ again.
#   cpp_python_interop.sh TOHO_EXECUTABLE SOURCE_DIR
set -euo pipefail
toho=$1
src=$2
python=/usr/bin/python3
if ! "$python" -c "import numpy, torch" 2>/dev/null; then
  echo "SKIPPED: python3-torch/python3-numpy not installed (scripts/install-deps.sh installs them)"
  exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for dtype in f32 f16 bf16; do
  cpp="$work/cpp_$dtype.safetensors"
  py="$work/python_$dtype.safetensors"
  "$toho" init-weights --preset demo --seed 7 --dtype "$dtype" --out "$cpp"
  "$python" "$src/python/tools/check_model.py" "$cpp"
  "$python" "$src/python/tools/roundtrip.py" "$cpp" "$py"
  "$python" "$src/python/tools/compare_tensor_bytes.py" "$cpp" "$py"
  "$toho" info "$py" > /dev/null
  echo "interop $dtype: C++ -> python -> C++ kept every tensor byte"
done
