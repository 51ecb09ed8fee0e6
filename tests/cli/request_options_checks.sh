#!/bin/sh
# ctest's cli.generate_request_options: request options of `toho generate` read back from the
# files it writes (docs/USAGE.md): --object-scale and "object_scale"; the warning for a request
# outside the model's envelope (ENVELOPE_MODEL: a model file whose manifest has one); --support
# and "support", the box under the object in the exported scene (docs/EXPORTS.md).
#   tests/cli/request_options_checks.sh TOHO WORK_DIR ENVELOPE_MODEL
set -eu
toho=$1
work=$2
envelope_model=$3
rm -rf "$work"
mkdir -p "$work"
run() { "$toho" generate --backend cpu --frames 5 --quiet --force "$@"; }

# The object's mesh in a .glb: the POSITION bounds of the node named NAME, as "min max" lists.
cat > "$work/glb_bounds.py" <<'PY'
import json, struct, sys
data = open(sys.argv[1], "rb").read()
length = struct.unpack_from("<I", data, 12)[0]
d = json.loads(data[20:20 + length])
node = next(n for n in d["nodes"] if n.get("name") == sys.argv[2])
position = d["accessors"][d["meshes"][node["mesh"]]["primitives"][0]["attributes"]["POSITION"]]
print(json.dumps({"min": position["min"], "max": position["max"], "node": node}))
PY

# --object-scale: the mug twice as large in the glTF, echoed in the request.
run --format glb,json --out "$work/unit"
run --format glb,json --out "$work/scaled" --object-scale 2
/usr/bin/python3 - "$work" <<'PY'
import json, subprocess, sys
work = sys.argv[1]
def bounds(run):
    out = subprocess.check_output(["/usr/bin/python3", f"{work}/glb_bounds.py", f"{work}/{run}/request_0.glb", "mug"])
    return json.loads(out)
unit, scaled = bounds("unit"), bounds("scaled")
for a, b in zip(unit["min"] + unit["max"], scaled["min"] + scaled["max"]):
    assert abs(b - 2 * a) < 1e-6, (unit, scaled)
assert json.load(open(f"{work}/unit/request_0.json"))["request"]["object_scale"] == 1, "default scale"
assert json.load(open(f"{work}/scaled/request_0.json"))["request"]["object_scale"] == 2, "--object-scale 2"
PY

# "object_scale" in a requests file overrides the flag, per line.
printf '{"object": "box", "object_scale": 0.5}\n{"object": "box"}\n' > "$work/scales.jsonl"
run --format json --out "$work/jsonl" --object-scale 3 --requests "$work/scales.jsonl"
/usr/bin/python3 - "$work" <<'PY'
import json, sys
work = sys.argv[1]
scales = [json.load(open(f"{work}/jsonl/request_{i}.json"))["request"]["object_scale"] for i in (0, 1)]
assert scales == [0.5, 3], scales
PY

# Bad scales: usage errors naming the flag, or the line and the key.
for bad in 0 -1 abc inf; do
  if message=$("$toho" generate --object-scale "$bad" 2>&1); then echo "accepted --object-scale $bad"; exit 1; fi
  case $message in *"--object-scale"*) ;; *) echo "unexpected message: $message"; exit 1 ;; esac
done
printf '{"task": "lift"}\n{"object_scale": -2}\n' > "$work/bad.jsonl"
if message=$("$toho" generate --backend cpu --requests "$work/bad.jsonl" --out "$work/bad" 2>&1); then exit 1; fi
case $message in *"bad.jsonl:2: 'object_scale' must be a positive finite number"*) ;; *) echo "unexpected message: $message"; exit 1 ;; esac

# --support auto (the default): the mug on its 0.87 m table gets a box from the floor to the
# mug's lowest point, at least 0.4 x 0.4 m, in the .glb and the .json; --support none and an
# object on the floor get none.
run --format glb,json --out "$work/on_floor" --object-pose -0.15,0.05,1.6
run --format glb,json --out "$work/no_support" --support none
printf '{"support": "none"}\n{"support": "auto"}\n' > "$work/supports.jsonl"
run --format json --out "$work/support_jsonl" --requests "$work/supports.jsonl"
/usr/bin/python3 - "$work" <<'PY'
import json, subprocess, sys
work = sys.argv[1]
def glb_bounds(run, name):
    out = subprocess.run(["/usr/bin/python3", f"{work}/glb_bounds.py", f"{work}/{run}/request_0.glb", name],
                         capture_output=True, text=True)
    return json.loads(out.stdout) if out.returncode == 0 else None
mug, support = glb_bounds("unit", "mug"), glb_bounds("unit", "support")
assert support is not None, "no support node in the default request's glb"
assert mug["node"]["rotation"] == [0, 0, 0, 1], mug
lowest = mug["node"]["translation"][1] + mug["min"][1]
top = support["node"]["translation"][1] + support["max"][1]
bottom = support["node"]["translation"][1] + support["min"][1]
assert abs(top - lowest) < 1e-6 and abs(top - 0.87) < 1e-4 and bottom == 0, (top, lowest, bottom)
for axis in (0, 2):
    side = support["max"][axis] - support["min"][axis]
    assert side >= 0.4 - 1e-6 and side >= mug["max"][axis] - mug["min"][axis] + 0.3 - 1e-5, (axis, side)
    centre = support["node"]["translation"][axis] + 0.5 * (support["min"][axis] + support["max"][axis])
    mug_centre = mug["node"]["translation"][axis] + 0.5 * (mug["min"][axis] + mug["max"][axis])
    assert abs(centre - mug_centre) < 1e-5, (axis, centre, mug_centre)
d = json.load(open(f"{work}/unit/request_0.json"))
assert d["request"]["support"] == "auto", d["request"]
assert abs(d["support"]["max"][1] - top) < 1e-6 and d["support"]["min"][1] == 0, d["support"]
for run in ("on_floor", "no_support"):
    assert glb_bounds(run, "support") is None, run
    assert "support" not in json.load(open(f"{work}/{run}/request_0.json")), run
assert json.load(open(f"{work}/no_support/request_0.json"))["request"]["support"] == "none"
jsonl = [json.load(open(f"{work}/support_jsonl/request_{i}.json")) for i in (0, 1)]
assert "support" not in jsonl[0] and jsonl[0]["request"]["support"] == "none"
assert "support" in jsonl[1] and jsonl[1]["request"]["support"] == "auto"
PY
if message=$("$toho" generate --support table 2>&1); then echo "accepted --support table"; exit 1; fi
case $message in *'--support must be "auto" or "none", not "table"'*) ;; *) echo "unexpected message: $message"; exit 1 ;; esac
printf '{"support": "table"}\n' > "$work/bad_support.jsonl"
if message=$("$toho" generate --backend cpu --requests "$work/bad_support.jsonl" --out "$work/bad" 2>&1); then exit 1; fi
case $message in *"bad_support.jsonl:1: 'support' must be \"auto\" or \"none\""*) ;; *) echo "unexpected message: $message"; exit 1 ;; esac

# Outside the model's envelope (object_distance [0.4, 4.0] m): a warning on stderr, in the --json
# summary and in the .json export; the request still runs and its files are written.
warning="request 0: object_distance 10.00 m is outside the model's envelope [0.40, 4.00] m"
"$toho" generate --backend cpu --frames 5 --force --model "$envelope_model" --object-pose 0,0.9,10 \
  --out "$work/far" > "$work/far.out" 2> "$work/far.err"
grep -qF "toho generate: warning: $warning" "$work/far.err" || { cat "$work/far.err"; exit 1; }
"$toho" generate --backend cpu --frames 5 --force --model "$envelope_model" --object-pose 0,0.9,10 \
  --out "$work/far" --json > "$work/far.json"
"$toho" generate --backend cpu --frames 5 --force --quiet --model "$envelope_model" --out "$work/near" 2> "$work/near.err"
/usr/bin/python3 - "$work" "$warning" <<'PY'
import json, os, sys
work, warning = sys.argv[1], sys.argv[2]
for ext in ("glb", "npz", "json"):
    assert os.path.getsize(f"{work}/far/request_0.{ext}") > 0, ext
summary = json.load(open(f"{work}/far.json"))["outputs"][0]
assert summary["warnings"] == [warning] and "error" not in summary, summary
assert json.load(open(f"{work}/far/request_0.json"))["warnings"] == [warning]
# The default request (the mug on the table 1.6 m ahead) is inside: no warning.
assert "warning" not in open(f"{work}/near.err").read()
assert json.load(open(f"{work}/near/request_0.json"))["warnings"] == []
PY

echo "request options checks passed"
