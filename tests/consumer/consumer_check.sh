#!/usr/bin/env bash
# A project outside the tree uses toho both ways examples/hello_generate supports:
#  1. installed: `cmake --install` of this build into a temporary prefix, then
#     find_package(toho CONFIG REQUIRED) + toho::toho: configured, built, run;
#  2. add_subdirectory of the source tree with no extra settings: configured, and the
#     program's translation unit compiled against the target's usage requirements (C++20,
#     include path). Linking it would build the whole library a second time (minutes on two
#     cores); TOHO_CONSUMER_FULL=1 builds and runs that one too.
#  3. with PYTHON_DIR (the build has the Python module): the module is installed there, under
#     the prefix, and imports from it.
# Usage: consumer_check.sh BUILD_DIR SOURCE_DIR [PYTHON_DIR]
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
example="$src/examples/hello_generate"

cmake --install "$build" --prefix "$work/prefix" >"$work/install.log"
test -f "$work/prefix/lib/cmake/toho/tohoConfig.cmake" || { echo "FAIL: no tohoConfig.cmake installed" >&2; exit 1; }
test -f "$work/prefix/include/toho/toho.hpp" || { echo "FAIL: headers not installed" >&2; exit 1; }
if [ -n "${3:-}" ]; then
  (cd "$work" && PYTHONPATH="$work/prefix/$3" /usr/bin/python3 -c \
    "import sys, toho; assert toho.__file__.startswith(sys.argv[1]), toho.__file__; print('installed:', toho.__file__)" \
    "$work/prefix/$3/") || { echo "FAIL: the Python module does not import from PREFIX/$3" >&2; exit 1; }
fi
# The installed headers stand alone: none includes anything outside include/toho.
if grep -rhoE '^#include "[^"]+"' "$work/prefix/include/toho" | grep -v '"toho/' ; then
  echo "FAIL: an installed public header includes an internal one" >&2
  exit 1
fi

cmake -S "$example" -B "$work/installed" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" >"$work/installed.log"
cmake --build "$work/installed" >>"$work/installed.log"
out=$("$work/installed/hello_generate")
echo "$out"
grep -q "frames over" <<<"$out" || { echo "FAIL: hello_generate printed no motion" >&2; exit 1; }

cmake -S "$example" -B "$work/subdirectory" -DCMAKE_BUILD_TYPE=Release \
  -DTOHO_SOURCE_DIR="$src" >"$work/subdirectory.log"
if [ "${TOHO_CONSUMER_FULL:-0}" = 1 ]; then
  cmake --build "$work/subdirectory" >>"$work/subdirectory.log"
  "$work/subdirectory/hello_generate"
  echo "consumer: ok (installed package built and ran; add_subdirectory built and ran)"
else
  cmake --build "$work/subdirectory" --target main.cpp.o >>"$work/subdirectory.log"
  echo "consumer: ok (installed package built and ran; add_subdirectory configured and compiled)"
fi
