#!/bin/sh
# ctest's cli.generate_start_pose: `toho generate --start-pose stand|rest|FILE` and the default
# start translation, which stands the body on the ground: its y is minus the lowest vertex of
# the same body, shape and pose as `toho body --obj` skins it (at transl 0).
#   tests/cli/start_pose_checks.sh TOHO WORK_DIR
set -eu
toho=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
betas=1.5,-0.5,0.3
for pose in stand rest; do
  "$toho" generate --backend cpu --start-pose "$pose" --betas "$betas" --frames 4 --format json --quiet --out "$work/$pose"
  "$toho" body --pose "$pose" --betas "$betas" --obj "$work/$pose.obj" > /dev/null
  /usr/bin/python3 - "$work/$pose/request_0.json" "$work/$pose.obj" "$pose" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
r = d["request"]
lowest = min(float(line.split()[2]) for line in open(sys.argv[2]) if line.startswith("v "))
assert r["start_pose"] == sys.argv[3], r["start_pose"]
t = r["start_translation"]
assert t[0] == 0 and t[2] == 0 and abs(t[1] + lowest) < 1e-5, (t, lowest)
assert d["model"]["embedded"] is True and d["model"]["name"].endswith(".safetensors"), d["model"]
print(sys.argv[3], "stands on the ground: transl y", t[1])
PY
done
# A pose file without a translation stands on the ground too; with one, it is used as it is.
/usr/bin/python3 -c "import json; json.dump({'pose_axis_angle': [0.0] * 165}, open('$work/no_t.json', 'w'))"
/usr/bin/python3 -c "import json; json.dump({'pose_axis_angle': [0.0] * 165, 'translation': [0.5, 1.25, -1]}, open('$work/t.json', 'w'))"
"$toho" generate --backend cpu --start-pose "$work/no_t.json" --frames 4 --format json --quiet --out "$work/no_t"
"$toho" generate --backend cpu --start-pose "$work/t.json" --frames 4 --format json --quiet --out "$work/t"
/usr/bin/python3 - "$work/no_t/request_0.json" "$work/t/request_0.json" <<'PY'
import json, sys
no_t, t = (json.load(open(p))["request"] for p in sys.argv[1:])
t0 = no_t["start_translation"]
assert no_t["start_pose"].endswith("no_t.json") and t0[0] == 0 and t0[2] == 0 and t0[1] > 0.5, no_t
assert t["start_translation"] == [0.5, 1.25, -1.0], t
PY
echo "start pose checks passed"
