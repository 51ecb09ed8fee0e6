#!/bin/sh
# ctest's cli.batch_* checks (docs/BATCH.md): a request gives the same bytes in every file
# whether it runs in one batch, alone from its echoed line, in a shard, with one thread or with
# another environment; --resume redoes only what the manifest does not vouch for.
#   tests/cli/batch_checks.sh TOHO WORK_DIR BACKEND
set -eu
toho=$1
work=$2
backend=$3
rm -rf "$work"
mkdir -p "$work"
cat > "$work/requests.jsonl" <<'JSONL'
{"seed": 1, "object_translation": [0.1, 0.9, 1.2]}
{"seed": 2, "task": "pour", "variations": 2}

{"seed": 3, "fps": 60, "frames": [7, 5]}
{"id": 40, "seed": 4, "object": "bottle", "approach_tau": "dense-start:9:1.1"}
JSONL
run() {  # OUT [flags...]
  out=$1
  shift
  "$toho" generate --backend "$backend" --requests "$work/requests.jsonl" --frames 9,7 --quiet --out "$work/$out" "$@"
}
run all
run shards --shard 0/2
run shards --shard 1/2
OMP_NUM_THREADS=1 run one_thread
TOHO_PADDING=$(head -c 3000 /dev/zero | tr '\0' x) run padded_env
# Other writer counts and chunk sizes; the requests from standard input.
run writers --writers 3 --chunk-frames 20
"$toho" generate --backend "$backend" --requests - --frames 9,7 --quiet --out "$work/stdin" < "$work/requests.jsonl"
# Each request alone, from the "request" its .json export echoes.
mkdir -p "$work/alone"
for json in "$work"/all/*.json; do
  name=$(basename "$json" .json)
  /usr/bin/python3 -c 'import json, sys; print(json.dumps(json.load(open(sys.argv[1]))["request"]))' "$json" > "$work/alone/$name.jsonl"
  "$toho" generate --backend "$backend" --requests "$work/alone/$name.jsonl" --quiet --out "$work/alone"
done
ls "$work/all" | grep -v manifest.jsonl > "$work/names"
# ids: the 0-based line numbers (the blank line counts) unless given; variations keep the id.
[ "$(tr '\n' ' ' < "$work/names")" = "request_0.glb request_0.json request_0.npz request_1_v0.glb request_1_v0.json request_1_v0.npz request_1_v1.glb request_1_v1.json request_1_v1.npz request_3.glb request_3.json request_3.npz request_40.glb request_40.json request_40.npz " ] || {
  echo "unexpected outputs: $(tr '\n' ' ' < "$work/names")"
  exit 1
}
for way in shards one_thread padded_env writers stdin alone; do
  while read -r file; do
    cmp "$work/all/$file" "$work/$way/$file" || { echo "$way/$file differs from the one-batch run"; exit 1; }
  done < "$work/names"
done
# The manifest: one line per request, each file's SHA-256.
/usr/bin/python3 - "$work/all" <<'PY'
import hashlib, json, os, sys
lines = [json.loads(l) for l in open(os.path.join(sys.argv[1], "manifest.jsonl"))]
assert sorted(l["name"] for l in lines) == ["request_0", "request_1_v0", "request_1_v1", "request_3", "request_40"], lines
for l in lines:
    for f, s in l["sha256"].items():
        assert hashlib.sha256(open(os.path.join(sys.argv[1], f), "rb").read()).hexdigest() == s, f
PY
# --resume after a kill: a file gone, another truncated, the manifest's last line torn.
cp -r "$work/all" "$work/resumed"
rm "$work/resumed/request_3.npz"
head -c 100 "$work/all/request_40.glb" > "$work/resumed/request_40.glb"
/usr/bin/python3 -c 'import sys; p = sys.argv[1]; t = open(p).read(); open(p, "w").write(t[:-40])' "$work/resumed/manifest.jsonl"
run resumed --resume > "$work/resume.log" 2>&1 || { cat "$work/resume.log"; exit 1; }
while read -r file; do
  cmp "$work/all/$file" "$work/resumed/$file" || { echo "resumed/$file differs"; exit 1; }
done < "$work/names"
# A request from flags and the same request from keys: the same bytes (one reader for both).
"$toho" generate --backend "$backend" --quiet --out "$work/flags" --betas 0.1,-0.3 --fps 29.97 \
  --tau "speed:2@9;uniform:5" --object-pose 0.1,0.9,1.3,0,0.3,0 --seed 7 --object-scale 1.1
printf '%s\n' '{"betas": [0.1, -0.3], "fps": 29.97, "approach_tau": "speed:2@9", "manipulation_tau": "uniform:5", "object_translation": [0.1, 0.9, 1.3], "object_rotation": [0, 0.3, 0], "seed": 7, "object_scale": 1.1}' > "$work/keys.jsonl"
"$toho" generate --backend "$backend" --quiet --out "$work/keys" --requests "$work/keys.jsonl"
for ext in glb npz json; do
  cmp "$work/flags/request_0.$ext" "$work/keys/request_0.$ext" || { echo "flags and keys differ in request_0.$ext"; exit 1; }
done
echo "batch checks passed ($backend)"
