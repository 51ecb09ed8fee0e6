#!/bin/sh
# ctest's cli.refine_*: stage 5 on the default request (docs/REFINEMENT.md). Its figures after
# refinement meet issue 14's limits, the .json export carries the same figures, the object ends
# at stage 1's target (read from the export itself, so the test fails if stage 5 is skipped),
# and --refine off gives the networks' motion with no figures.
#   tests/cli/refine_checks.sh TOHO WORK_DIR BACKEND
set -eu
toho=$1
work=$2
backend=$3
rm -rf "$work"
mkdir -p "$work"
"$toho" generate --backend "$backend" --out "$work/on" --format json --json > "$work/on.json"
"$toho" generate --backend "$backend" --refine off --out "$work/off" --format json --json > "$work/off.json"
/usr/bin/python3 - "$work" <<'PY'
import json, sys
import numpy as np
work = sys.argv[1]
on, off = json.load(open(f"{work}/on.json")), json.load(open(f"{work}/off.json"))
f = on["outputs"][0]["refinement"]
assert "refinement" not in off["outputs"][0], off["outputs"][0]
exported_on = json.load(open(f"{work}/on/request_0.json"))
exported_off = json.load(open(f"{work}/off/request_0.json"))
assert exported_on["refinement"] == f, (exported_on["refinement"], f)
assert "refinement" not in exported_off
after = {k: v[1] for k, v in f.items() if isinstance(v, list) and len(v) == 2 and k != "planted_intervals"}
limits = [("foot_slide_cm", "<=", 0.5), ("lowest_foot_cm", ">=", -0.5), ("palm_gap_cm", "<=", 0.5),
          ("object_error_cm", "<=", 1.0), ("object_error_degrees", "<=", 2.0)]
for key, op, limit in limits:
    ok = after[key] <= limit if op == "<=" else after[key] >= limit
    assert ok, f"{key} after refinement is {after[key]}, limit {op} {limit}"
assert sum(f["planted_intervals"]) > 0, f
# From the exports: the object's last pose against the sampled target.
def final_error(d):
    target = np.array(d["final_object_pose"]["translation"])
    last = np.array(d["frames_data"]["object_translation"][-1])
    return 100 * float(np.linalg.norm(last - target))
e_on, e_off = final_error(exported_on), final_error(exported_off)
assert e_on <= 1.0, f"refined: the object ends {e_on:.2f} cm from its target"
assert e_off > 1.0, f"raw: the object ends {e_off:.2f} cm from its target (this request should show a residual)"
print(f"refinement figures: {json.dumps(f)}; object end {e_off:.2f} -> {e_on:.4f} cm")
PY
# A raw motion upsampled stays raw (source_refined = 0): its frames come back bit for bit.
"$toho" generate --backend "$backend" --refine off --frames 24,20 --format npz --out "$work/raw" --quiet
"$toho" upsample "$work/raw/request_0.npz" --fps 120 --backend "$backend" --quiet --out "$work/raw/up.npz"
/usr/bin/python3 - "$work/raw/request_0.npz" "$work/raw/up.npz" <<'PY'
import sys
import numpy as np
a, b = np.load(sys.argv[1]), np.load(sys.argv[2])
assert int(a["source_refined"]) == 0 and int(b["source_refined"]) == 0
at = [int(np.flatnonzero((b["time"] == t) & (b["segment"] == s))[0]) for t, s in zip(a["time"], a["segment"])]
for key in ("poses", "trans", "joints", "object_transl", "object_orient"):
    assert np.array_equal(a[key], b[key][at]), key
PY
if "$toho" generate --refine maybe --out "$work/bad" 2> "$work/bad.err"; then
  echo "--refine maybe was accepted"; exit 1
fi
grep -q "refine must be on or off, not 'maybe'" "$work/bad.err"
[ ! -e "$work/bad" ]
echo "refine checks passed ($backend)"
