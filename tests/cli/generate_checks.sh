#!/bin/sh
# ctest's cli.generate_* checks that need more than one command: the outputs of `toho generate`
# read back by numpy and validated by the Khronos glTF-Validator.
#   tests/cli/generate_checks.sh TOHO SOURCE_DIR WORK_DIR BACKEND
set -eu
toho=$1
source_dir=$2
work=$3
backend=$4
rm -rf "$work"
"$toho" generate --backend "$backend" --frames 24,20 --seed 7 --out "$work" --quiet
# 24 approach frames + 20 manipulation frames, the shared touch frame once: 43 frames. The npz
# holds foot contacts when the embedded model has a contact head.
contacts=$("$toho" info --default --json | /usr/bin/python3 -c \
  'import json, sys; ib = json.load(sys.stdin)["manifest"]["inbetween"]; print(ib["contact_markers"] if ib["contact_head"] else 0)')
if [ "$contacts" -gt 0 ]; then contact_flag="--contacts $contacts"; else contact_flag=""; fi
# shellcheck disable=SC2086
/usr/bin/python3 "$source_dir/tests/export/check_amass_npz.py" "$work/request_0.npz" 43 30 --object mug --source $contact_flag
# toho upsample: 4 x the frame rate puts 3 frames between each pair (23 x 4 + 1 approach frames,
# 19 x 4 + 1 manipulation frames, the touch frame once: 169), in every format; every input
# frame comes back bit for bit.
"$toho" upsample "$work/request_0.npz" --fps 120 --backend "$backend" --quiet \
  --out "$work/up/request_0.npz" --out "$work/up/request_0.glb" --out "$work/up/request_0.json"
# shellcheck disable=SC2086
/usr/bin/python3 "$source_dir/tests/export/check_amass_npz.py" "$work/up/request_0.npz" 169 120 --object mug --source $contact_flag
/usr/bin/python3 - "$work/request_0.npz" "$work/up/request_0.npz" "$work/up/request_0.json" <<'PY'
import json, sys
import numpy as np
a, b = np.load(sys.argv[1]), np.load(sys.argv[2])
at = [int(np.flatnonzero((b["time"] == t) & (b["segment"] == s))[0]) for t, s in zip(a["time"], a["segment"])]
assert at == list(range(0, 169, 4)), at
for key in ("poses", "trans", "joints", "object_transl", "object_orient", "tau") + (("contacts",) if "contacts" in a.files else ()):
    assert np.array_equal(a[key], b[key][at]), key
d = json.load(open(sys.argv[3]))
assert d["frames"] == 169 and d["fps"] == 120 and d["request"]["upsampled"]["frames_before"] == 43, d["request"]
PY
# The defaults: the embedded model, the stand pose with the feet on the ground, the mug on a table ahead.
/usr/bin/python3 - "$work/request_0.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["frames"] == 43, d["frames"]
assert d["model"]["embedded"] is True and d["model"]["name"].endswith(".safetensors"), d["model"]
r = d["request"]
assert r["start_pose"] == "stand" and r["id"] == 0 and r["variation"] == 0, r
t = r["start_translation"]
assert t[0] == 0 and t[2] == 0 and 0.5 < t[1] < 1.5, t
assert [round(v, 5) for v in r["object_translation"]] == [-0.15, 0.92, 1.6], r["object_translation"]
PY
status=0
"$source_dir/scripts/install-gltf-validator.sh" || status=$?
if [ "$status" -eq 77 ]; then
  echo "SKIPPED: the glTF validator could not be installed"
  exit 77
fi
[ "$status" -eq 0 ]
node "$source_dir/tests/export/validate_gltf.js" "$work/request_0.glb"
node "$source_dir/tests/export/validate_gltf.js" "$work/up/request_0.glb"
echo "generate checks passed ($backend)"
