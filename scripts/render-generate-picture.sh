#!/usr/bin/env bash
# Re-makes docs/images/generate_default.png: `toho generate` with no arguments (the embedded
# default model), its .glb opened by a real glTF viewer (Debian's Blender: its own importer)
# and five moments rendered from one camera: walking, reaching, the grasp, carrying, the task done.
# Apart from the touch keyframe (3.15 s), none is a frame of the old model's training grid (τ = i/63
# of 3.15 s, 20 fps): Blender samples 24 fps, between the 30 fps frames of the export.
#   scripts/render-generate-picture.sh [BUILD_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
command -v blender > /dev/null || { echo "needs Debian's blender (apt-get install blender)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/toho" generate --backend cpu --out "$work" --format glb,json --quiet
# Blender samples the animation at 24 frames/s: frame = 1 + 24 t. The default segments last
# 3.15 s each: mid-walk near 1.2 s, reaching near 2.5 s, the hand on the object at 3.15 s.
frames=$(/usr/bin/python3 -c "print(','.join(str(round(1 + 24 * t)) for t in (1.2, 2.5, 3.15, 4.4, 6.3)))")
blender -b -P "$root/python/tools/render_glb_blender.py" -- "$work/request_0.glb" \
  "$root/docs/images/generate_default.png" --frames "$frames" --size 480x600 --view right > "$work/blender.log" 2>&1 ||
  { cat "$work/blender.log" >&2; exit 1; }
echo "wrote docs/images/generate_default.png (Blender frames $frames)"
