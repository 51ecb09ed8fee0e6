#!/usr/bin/python3
"""ctest's docs.commands: every command a reader is told to run with toho, run as written.

    /usr/bin/python3 tests/docs/run_doc_commands.py TOHO SOURCE_DIR SMPLX_MODEL.npz WORK_DIR [DOC.md ...]

For each of README.md and docs/*.md (or the docs named), in a folder of its own under WORK_DIR
that stands for the repository's root (build/toho is the binary under test; the files the
commands name are made there first: an OBJ kettle, a SMPL-X-schema body for the SMPL-X file
names, an AMASS-style z-up walk.npz, model files, requests files), the lines of its ```sh
blocks are taken in order, continuation lines joined, and:

  - a line whose program (after VAR=value settings) is build/toho runs with bash in that
    folder and must exit 0;
  - `mkdir` lines run too (the docs' own set-up), and `scripts/run.sh ARGS` runs as what the
    script does once built: `build/toho generate --force ARGS`;
  - a bare `toho` is an error: it is not on PATH after a build (docs/USAGE.md says how to put
    it there; the docs write build/toho);
  - other lines (python, ctest, scripts that build) are not run, and are counted.

A block with no language whose lines start with a toho command is an error too: label it sh
(to be run) or text (output). A failure names the doc file and line, the command, its exit
status and the end of its output. Prints "doc commands passed" when every command passed.
"""
import glob
import os
import re
import shutil
import subprocess
import sys

import numpy as np

COMMANDS = {"generate", "upsample", "devices", "selftest", "init-weights", "info", "body", "object", "help"}
ENV = r"(?:[A-Za-z_][A-Za-z0-9_]*=\S*\s+)*"
TIMEOUT_S = 300


def command_blocks(path):
    """(language, [(line number, joined command line)]) for each fenced block of `path`."""
    blocks, block, language, pending, start = [], None, None, "", 0
    for number, line in enumerate(open(path, encoding="utf-8").read().split("\n"), 1):
        fence = re.match(r"^```\s*(\S*)", line)
        if fence:
            if block is None:
                block, language = [], fence.group(1)
            else:
                blocks.append((language, block))
                block = None
            continue
        if block is None:
            continue
        if not pending:
            start = number
        if line.rstrip().endswith("\\"):
            pending += line.rstrip()[:-1] + " "
            continue
        block.append((start, pending + line))
        pending = ""
    return blocks


def program(line):
    """The program a shell line runs, after VAR=value settings ("" for a blank or comment)."""
    m = re.match(r"^\s*" + ENV + r"(\S+)", line)
    return "" if m is None or m.group(1).startswith("#") else m.group(1)


def write_inputs(root, source_dir, smplx_model, toho):
    """The files the docs' commands name, made the way a reader would have them."""
    os.makedirs(f"{root}/build", exist_ok=True)
    os.symlink(os.path.abspath(toho), f"{root}/build/toho")
    os.makedirs(f"{root}/models", exist_ok=True)
    for name in ("SMPLX_NEUTRAL.npz", "models/SMPLX_FEMALE.npz", "models/SMPLX_NEUTRAL.npz"):
        os.symlink(os.path.abspath(smplx_model), f"{root}/{name}")
    default_model = f"{source_dir}/models/toho-demo-procedural.safetensors"
    for name in ("my_model.safetensors", "grab.safetensors"):  # stand-ins for models trained elsewhere
        shutil.copyfile(default_model, f"{root}/{name}")
    # A kettle: a closed cylinder 0.2 m high, radius 0.08 m, its origin at the middle; and the
    # same modelled in millimetres.
    segments = 16
    angles = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack([0.08 * np.cos(angles), np.zeros(segments), 0.08 * np.sin(angles)], axis=1)
    vertices = np.concatenate([ring + [0, -0.1, 0], ring + [0, 0.1, 0], [[0, -0.1, 0], [0, 0.1, 0]]])
    faces = []
    for k in range(segments):
        a, b = k, (k + 1) % segments
        faces += [(a, segments + b, b), (a, segments + a, segments + b),  # side
                  (2 * segments, a, b), (2 * segments + 1, segments + b, segments + a)]  # caps
    for name, scale in (("kettle.obj", 1.0), ("kettle_mm.obj", 1000.0)):
        with open(f"{root}/{name}", "w") as f:
            f.writelines(f"v {x * scale:.6f} {y * scale:.6f} {z * scale:.6f}\n" for x, y, z in vertices)
            f.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces)
    # An AMASS SMPL-X file (z up, float64): standing upright (the root turned +90° about x), a
    # little off the origin.
    n = 5
    poses = np.zeros((n, 165))
    poses[:, 0] = np.pi / 2
    trans = np.tile([0.1, -0.2, 0.95], (n, 1))
    np.savez(f"{root}/walk.npz", gender=np.array("female"), surface_model_type=np.array("smplx"),
             mocap_frame_rate=np.array(30.0), mocap_time_length=np.array(n / 30.0), trans=trans, poses=poses,
             betas=np.zeros(16), num_betas=np.array(16), root_orient=poses[:, :3], pose_body=poses[:, 3:66],
             pose_hand=poses[:, 75:], pose_jaw=poses[:, 66:69], pose_eye=poses[:, 69:75])
    with open(f"{root}/requests.jsonl", "w") as f:  # docs/USAGE.md's example lines
        f.write('{"task": "lift", "object": "bottle", "object_translation": [0.1, 0.85, 0.4], "seed": 3}\n')
        f.write('{"task": "pour", "object": "box", "betas": [1.0, -0.5], "variations": 2}\n')
    with open(f"{root}/r1000.jsonl", "w") as f:  # docs/BATCH.md's measurement, 4 requests standing in
        f.writelines(f'{{"seed": {k}, "frames": 8}}\n' for k in range(4))
    with open(f"{root}/big.jsonl", "w") as f:  # 20 requests: shard 3/16 takes ids 3 and 19
        f.writelines(f'{{"seed": {k}, "frames": 8}}\n' for k in range(20))


def main():
    toho, source_dir, smplx_model, work = sys.argv[1:5]
    docs = sys.argv[5:] or ["README.md"] + sorted(os.path.relpath(p, source_dir)
                                                  for p in glob.glob(f"{source_dir}/docs/*.md"))
    shutil.rmtree(work, ignore_errors=True)
    failures, ran, not_run = [], 0, 0
    for doc in docs:
        root = os.path.join(work, doc.replace("/", "_").removesuffix(".md"))
        os.makedirs(root)
        write_inputs(root, source_dir, smplx_model, toho)
        for language, lines in command_blocks(os.path.join(source_dir, doc)):
            for number, line in lines:
                where = f"{doc}:{number}"
                prog = program(line)
                if language == "":
                    if re.match(r"^\s*" + ENV + r"(build/)?toho\s+(" + "|".join(COMMANDS) + r")(\s|$)", line):
                        failures.append(f"{where}: a toho command in a block with no language: label it sh "
                                        f"(run by this test) or text (output)\n    {line.strip()}")
                    continue
                if language not in ("sh", "bash", "shell"):
                    continue
                if prog == "toho":
                    failures.append(f"{where}: bare `toho` is not on PATH after a build; write build/toho "
                                    f"(docs/USAGE.md)\n    {line.strip()}")
                    continue
                command = line
                if prog == "scripts/run.sh":  # what it runs once it has built
                    command = re.sub(r"scripts/run\.sh", "build/toho generate --force", line, count=1)
                elif prog not in ("build/toho", "mkdir"):
                    not_run += 1
                    continue
                ran += 1
                try:
                    r = subprocess.run(["bash", "-c", command], cwd=root, capture_output=True, text=True,
                                       timeout=TIMEOUT_S)
                    status, output = r.returncode, r.stdout + r.stderr
                except subprocess.TimeoutExpired:
                    status, output = f"timeout after {TIMEOUT_S} s", ""
                if status != 0:
                    tail = "\n".join("      " + t for t in output.strip().split("\n")[-8:])
                    failures.append(f"{where}: exit {status}: {line.strip()}\n{tail}")
                else:
                    print(f"ok  {where}: {line.strip()[:110]}")
    for f in failures:
        print(f"FAIL {f}")
    print(f"{ran} commands run from {len(docs)} files, {not_run} other lines not run, {len(failures)} failures")
    if not failures:
        print("doc commands passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
