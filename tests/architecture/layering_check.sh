#!/usr/bin/env bash
# The include layering (cmake/Layers.cmake) holds on the source tree, and a tree that breaks it
# is refused with a message naming the file, the include and the rule.
# Usage: layering_check.sh SOURCE_DIR
set -euo pipefail
src=$1
cmake -DSOURCE_DIR="$src" -P "$src/cmake/CheckLayering.cmake"

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/cmake" "$work/runtime/math" "$work/runtime/ops/inr" "$work/include/toho"
cp "$src/cmake/CheckLayering.cmake" "$src/cmake/Layers.cmake" "$work/cmake/"
printf '#pragma once\n' >"$work/runtime/ops/inr/inr_plan.hpp"
printf '#pragma once\n#include "toho/rotation.hpp"\n' >"$work/runtime/math/good.hpp"
# math is below ops: including an op's plan from math breaks the layering.
printf '#pragma once\n#include "runtime/ops/inr/inr_plan.hpp"\n' >"$work/runtime/math/bad.hpp"
if out=$(cmake -DSOURCE_DIR="$work" -P "$work/cmake/CheckLayering.cmake" 2>&1); then
  echo "FAIL: a math header including runtime/ops passed the layering check" >&2
  exit 1
fi
grep -q 'runtime/math/bad.hpp: #include "runtime/ops/inr/inr_plan.hpp": runtime/math may include only' <<<"$out" || {
  echo "FAIL: the message does not name the file, the include and the rule:" >&2
  echo "$out" >&2
  exit 1
}
if grep -q good.hpp <<<"$out"; then
  echo "FAIL: an allowed include was reported" >&2
  exit 1
fi
echo "layering: ok"
