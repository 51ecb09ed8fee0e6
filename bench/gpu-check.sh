#!/usr/bin/env bash
# The GPU check (docs/PERFORMANCE.md, "The GPU check"): the figures a few lent minutes on a GPU
# should give, in one JSON file, each step under its own time limit so that the whole check stays
# under 8 minutes. It needs no network: an existing build folder is used as it is, and a missing
# one is configured and built with what the machine has (no apt-get). A step that fails or runs
# out of time is recorded as such, and the others still run.
#   bench/gpu-check.sh [OUT.json]        BUILD=<build folder> (default build); TOHO_DEVICE selects
#   QUICK=1 bench/gpu-check.sh           tiny sizes, to try the script itself (on lavapipe: a minute)
set -uo pipefail
cd "$(dirname "$0")/.."
out=${1:-gpu-check.json}
build=${BUILD:-build}
model=models/toho-demo-procedural.safetensors
benches=(linear_bench inbetween_bench generator_bench pipeline_compile_bench)
sequences=1,64,1024,16384 requests=1,64,1024 repeats=3
[ "${QUICK:-0}" = 1 ] && sequences=1,4 requests=1,4 repeats=1

need_build=0
[ -x "$build/toho" ] || need_build=1
for b in "${benches[@]}"; do [ -x "$build/bench/$b" ] || need_build=1; done
if [ $need_build = 1 ]; then
  echo "gpu-check: building $build (toho and the benches)" >&2
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DTOHO_BUILD_PYTHON=OFF -DTOHO_INSTALL=OFF >/dev/null &&
    cmake --build "$build" -j"$(nproc)" --target toho_cli "${benches[@]}" >/dev/null ||
    { echo "gpu-check: the build failed" >&2; exit 1; }
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# step NAME SECONDS COMMAND...: its JSON on stdout becomes the key NAME; a failure becomes
# {"error": ..., "seconds": ...}.
step() {
  local name=$1 limit=$2
  shift 2
  local start=$SECONDS
  echo "gpu-check: $name (at most $limit s)" >&2
  if timeout "$limit" "$@" >"$work/$name.json" 2>"$work/$name.err" && [ -s "$work/$name.json" ]; then
    echo "gpu-check: $name done in $((SECONDS - start)) s" >&2
  else
    local status=$?
    tail -3 "$work/$name.err" >&2
    printf '{"error": "exit %d (124: over its %d s limit)", "seconds": %d}\n' "$status" "$limit" $((SECONDS - start)) \
      >"$work/$name.json"
  fi
}

step devices 30 "$build/toho" devices --json
# The FMA probe's peak, then every linear variant's GFLOP/s against it.
step linear 90 "$build/bench/linear_bench" --repeats "$repeats"
# INR frames/s (synthesis and evaluation) at B sequences of 64 frames.
step inbetween 120 "$build/bench/inbetween_bench" --model "$model" --batches "$sequences" --frames 64 \
  --repeats "$repeats" --backends vulkan
# The four stages and refinement: requests/s at N = 1, 64, 1024; N = 1 is a single request's
# latency end to end (64 + 64 frames).
step generator 150 "$build/bench/generator_bench" --model "$model" --requests "$requests" --frames 64 \
  --repeats "$repeats" --backends vulkan
# Every pipeline compiled on an empty cache (the driver's compiler, not lavapipe's).
step compile 60 "$build/bench/pipeline_compile_bench"

{
  printf '{\n  "what": "bench/gpu-check.sh (docs/PERFORMANCE.md, \\"The GPU check\\")",\n'
  printf '  "date": "%s",\n' "$(date -u +%Y-%m-%dT%H:%M:%SZ)"
  printf '  "commit": "%s",\n' "$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  first=1
  for name in devices linear inbetween generator compile; do
    [ $first = 1 ] || printf ',\n'
    first=0
    printf '  "%s": ' "$name"
    cat "$work/$name.json"
  done
  printf '\n}\n'
} >"$out"
echo "gpu-check: wrote $out" >&2
