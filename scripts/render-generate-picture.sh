#!/usr/bin/env bash
# Re-makes docs/images/generate_default.png: `toho generate` with no arguments (the embedded
# default model), its .glb opened by a real glTF viewer (Debian's Blender: its own importer)
# and three moments rendered from one camera: mid-walk, the grasp, the task done.
#   scripts/render-generate-picture.sh [BUILD_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
command -v blender > /dev/null || { echo "needs Debian's blender (apt-get install blender)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/toho" generate --backend cpu --out "$work" --format glb,json --quiet
# Blender samples the animation at 24 frames/s: frame = 1 + 24 t. The default segments last
# 3.15 s each: the walk is at its middle near 1.0 s, the hand on the object at 3.15 s.
frames=$(/usr/bin/python3 -c "print(','.join(str(round(1 + 24 * t)) for t in (1.0, 3.15, 6.3)))")
blender -b -P "$root/python/tools/render_glb_blender.py" -- "$work/request_0.glb" \
  "$root/docs/images/generate_default.png" --frames "$frames" --size 480x600 --view right > "$work/blender.log" 2>&1 ||
  { cat "$work/blender.log" >&2; exit 1; }
echo "wrote docs/images/generate_default.png (Blender frames $frames)"
