#!/usr/bin/env python3
"""Hostile inputs to the `toho` executable, made at run time (some are large), each run in a
fresh out folder under limits. A case passes when the process

  - exits with a status in 1..127 (an error, not a signal),
  - prints exactly one line on stderr, and it contains the case's expected text (what is wrong
    and where),
  - leaves nothing in its out folder,
  - finishes within 10 s of wall time with a peak RSS under 1 GiB (os.wait4's rusage).

Two kinds of case are not refusals. "succeeds": a large but valid input (a start pose from a
motion of millions of frames) runs to exit 0 within the same limits. "bounded": a valid run too
long to finish here (30,000 requests) is stopped after 10 s, and must not have failed or
grown past 1 GiB by then.

    hostile_cli.py TOHO_EXECUTABLE [--only NAME] [--json FIGURES.json]

Standard library only. docs/RELIABILITY.md lists the classes and the figures.
"""
import argparse
import io
import json
import os
import struct
import subprocess
import sys
import tempfile
import time
import zlib

WALL_LIMIT_S = 10.0
RSS_LIMIT_BYTES = 1 << 30


# ---------------------------------------------------------------- file makers

def safetensors_with_tensors(path, count):
    """A header naming `count` one-float tensors (valid apart from having no manifest)."""
    header = {f"t{i}": {"dtype": "F32", "shape": [1], "data_offsets": [4 * i, 4 * i + 4]} for i in range(count)}
    text = json.dumps(header).encode()
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)) + text + b"\0" * (4 * count))


def npy_header(shape, dtype="<f4"):
    text = "{'descr': '%s', 'fortran_order': False, 'shape': %s, }" % (dtype, repr(tuple(shape)))
    text += " " * ((64 - (10 + len(text) + 1) % 64) % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text.encode()


def deflated_zeros_member(header, zero_bytes):
    """(crc32, deflate stream) of `header` followed by `zero_bytes` zeros, made in well under a
    second for gigabytes: after a full flush, deflate encodes each 16 MiB run of zeros as the
    same bytes, so the stream is one block repeated (the CRC is still computed for real)."""
    block = 1 << 24
    zeros = bytes(block)
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    parts = [c.compress(header) + c.flush(zlib.Z_FULL_FLUSH)]
    repeated = c.compress(zeros) + c.flush(zlib.Z_FULL_FLUSH)
    crc = zlib.crc32(header)
    whole, tail = divmod(zero_bytes, block)
    parts.append(repeated * whole)
    for _ in range(whole):
        crc = zlib.crc32(zeros, crc)
    parts.append(c.compress(bytes(tail)) + c.flush(zlib.Z_FINISH))
    return crc & 0xFFFFFFFF, b"".join(parts)


def npz_file(path, members):
    """A zip of NAME.npy members, written by hand so that bombs need no gigabytes of work:
    members[name] = (shape, dtype) is all zeros, deflated. Sizes stay under 4 GiB (no ZIP64)."""
    local, central = [], []
    offset = 0
    for name, (shape, dtype) in members.items():
        header = npy_header(shape, dtype)
        count = 1
        for d in shape:
            count *= d
        size = len(header) + count * int(dtype[-1])
        crc, data = deflated_zeros_member(header, size - len(header))
        filename = (name + ".npy").encode()
        fields = struct.pack("<HHHHHIIIHH", 20, 0, 8, 0, 0x21, crc, len(data), size, len(filename), 0)
        local.append(struct.pack("<I", 0x04034B50) + fields + filename + data)
        central.append(struct.pack("<IH", 0x02014B50, 20) + fields + struct.pack("<HHHII", 0, 0, 0, 0, offset) + filename)
        offset += len(local[-1])
    directory = b"".join(central)
    end = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(members), len(members), len(directory), offset, 0)
    with open(path, "wb") as f:
        f.write(b"".join(local) + directory + end)


def obj_with_polygon(path, vertices):
    with open(path, "w") as f:
        for i in range(vertices):
            a = 6.283185307 * i / vertices
            f.write(f"v {0.1 * __import__('math').cos(a):.6f} {0.1 * __import__('math').sin(a):.6f} 0\n")
        f.write("f " + " ".join(str(i + 1) for i in range(vertices)) + "\n")


def jsonl(path, lines):
    with open(path, "w") as f:
        for line in lines:
            f.write(line + "\n")


def many_lines(path, count):
    with open(path, "w") as f:
        f.write('{"seed": 1}\n' * count)


# ---------------------------------------------------------------- the cases

def cases(work):
    """(name, argv after `toho`, expected stderr text, maker or None). Makers write into work."""
    c = []
    gen = ["generate", "--backend", "cpu", "--quiet"]

    def add(name, argv, expect, make=None, kind="refused"):
        c.append((name, argv, expect, make, kind))

    st = os.path.join(work, "many_tensors.safetensors")
    add("safetensors_300k_tensors", ["info", st], "many_tensors.safetensors",
        lambda: safetensors_with_tensors(st, 300_000))
    poly = os.path.join(work, "huge_polygon.obj")
    add("obj_polygon_100k_vertices", gen + ["--object", poly], "huge_polygon.obj", lambda: obj_with_polygon(poly, 100_000))
    lines = os.path.join(work, "million.jsonl")
    add("jsonl_1m_lines", gen + ["--requests", lines], "million.jsonl", lambda: many_lines(lines, 1_000_000))
    var = os.path.join(work, "variations.jsonl")
    add("jsonl_variations_30k", gen + ["--requests", var, "--format", "npz"], None,
        lambda: jsonl(var, ['{"variations": 10000}'] * 3), kind="bounded")
    over = os.path.join(work, "variations_over.jsonl")
    add("jsonl_variations_over_limit", gen + ["--requests", over], "requests once variations are counted",
        lambda: jsonl(over, ['{"variations": 10000}'] * 11))
    pose_bomb = os.path.join(work, "pose_bomb.npz")
    add("start_pose_npz_bomb", gen + ["--start-pose", pose_bomb, "--format", "npz"], None, kind="succeeds", make=
        lambda: npz_file(pose_bomb, {"poses": ((3_000_000, 165), "<f4"), "trans": ((3_000_000, 3), "<f4")}))
    trans_bomb = os.path.join(work, "trans_bomb.npz")
    add("start_pose_trans_bomb", gen + ["--start-pose", trans_bomb, "--format", "npz"], None, kind="succeeds", make=
        lambda: npz_file(trans_bomb, {"poses": ((1, 165), "<f4"), "trans": ((300_000_000, 3), "<f4")}))
    body_bomb = os.path.join(work, "body_bomb.npz")
    # A body whose every key is valid but its faces, 1.2 GB of them.
    add("smplx_faces_bomb", gen + ["--body", body_bomb], "body_bomb.npz",
        lambda: npz_file(body_bomb, {"v_template": ((10, 3), "<f8"), "f": ((100_000_000, 3), "<i4"),
                                     "shapedirs": ((10, 3, 10), "<f8"), "posedirs": ((10, 3, 486), "<f8"),
                                     "J_regressor": ((55, 10), "<f8"), "weights": ((10, 55), "<f8"),
                                     "kintree_table": ((2, 55), "<i8")}))

    # Values that would give non-finite or absurd motion: refused up front, naming the field.
    add("flag_temperature_1e30", gen + ["--temperature", "1e30"], "temperature")
    add("flag_betas_1e30", gen + ["--betas", "1e30"], "betas")
    add("flag_object_far", gen + ["--object-pose", "1e12,0.9,1.6"], "object")
    add("flag_fps_1e30", gen + ["--fps", "1e30"], "fps")
    add("flag_frames_huge", gen + ["--frames", "4000000000"], "frames")
    add("flag_duration_huge", gen + ["--duration", "1e30"], "duration")
    add("flag_object_scale_1e30", gen + ["--object-scale", "1e30"], "object")
    req = os.path.join(work, "fields.jsonl")
    for key, value, expect in [
        ("betas", "[1e30]", "betas"),
        ("object_translation", "[1e30, 0, 0]", "object_translation"),
        ("start_translation", "[0, 1e30, 0]", "start_translation"),
        ("object_rotation", "[1e30, 0, 0]", "object_rotation"),
        ("object_scale", "1e30", "object_scale"),
        ("fps", "1e30", "fps"),
        ("frames", "[4000000000, 64]", "frames"),
        ("duration", "[1e30, 2]", "duration"),
        ("approach_tau", '"list:0,1e30"', "approach_tau"),
        ("manipulation_tau", '"list:0,0.5,0.25,1"', "manipulation_tau"),
        ("seed", "1e30", "seed"),
        ("variations", "1e9", "variations"),
    ]:
        path = os.path.join(work, f"field_{key}.jsonl")
        add(f"request_{key}_absurd", gen + ["--requests", path], expect,
            (lambda p=path, k=key, v=value: jsonl(p, ['{"%s": %s}' % (k, v)])))
    return c


# ---------------------------------------------------------------- the driver

def run_case(toho, name, argv, expect, make, work, kind):
    out = os.path.join(work, "out_" + name)
    os.makedirs(out)
    if make is not None:
        # In a child: a forked process starts with its parent's peak RSS as its own, so the
        # driver stays small (the 300,000-tensor header is hundreds of MB as a Python dict).
        maker = os.fork()
        if maker == 0:
            try:
                make()
                os._exit(0)
            except BaseException:
                os._exit(1)
        if os.waitstatus_to_exitcode(os.waitpid(maker, 0)[1]) != 0:
            raise RuntimeError(f"{name}: making its input failed")
    command = [toho] + argv + (["--out", out] if argv[0] == "generate" else [])
    start = time.monotonic()
    with tempfile.TemporaryFile() as err:
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=err)
        # os.wait4 reaps the child and gives its own rusage (peak RSS), which Popen.wait does not.
        timed_out = False
        while True:
            pid, status, usage = os.wait4(process.pid, os.WNOHANG)
            if pid != 0:
                break
            if kind == "bounded" and time.monotonic() - start > WALL_LIMIT_S:
                process.kill()
                pid, status, usage = os.wait4(process.pid, 0)
                break
            if time.monotonic() - start > WALL_LIMIT_S * 3:
                timed_out = True
                process.kill()
                pid, status, usage = os.wait4(process.pid, 0)
                break
            time.sleep(0.02)
        process.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        stderr = err.read()
    wall = time.monotonic() - start
    code = process.returncode
    rss = usage.ru_maxrss * 1024
    text = stderr.decode(errors="replace").strip()
    lines = [line for line in text.splitlines() if line.strip()]
    left = sorted(os.listdir(out))
    problems = []
    if timed_out:
        problems.append(f"no answer in {WALL_LIMIT_S * 3:.0f} s")
    elif kind == "refused":
        if not 1 <= code <= 127:
            problems.append(f"exit status {code}")
        if len(lines) != 1:
            problems.append(f"{len(lines)} lines on stderr")
        elif expect not in lines[0]:
            problems.append(f"stderr does not name {expect!r}")
        if left:
            problems.append(f"left {left[:3]}")
    elif kind == "succeeds" and code != 0:
        problems.append(f"exit status {code}: {text[:200]}")
    elif kind == "bounded" and code not in (0, -9):
        problems.append(f"exit status {code}: {text[:200]}")
    if wall > WALL_LIMIT_S + (0.5 if kind == "bounded" else 0):
        problems.append(f"{wall:.1f} s")
    if rss is not None and rss > RSS_LIMIT_BYTES:
        problems.append(f"peak RSS {rss / 2**20:.0f} MiB")
    return {"case": name, "kind": kind, "exit": code, "seconds": round(wall, 2),
            "peak_rss_mib": None if rss is None else round(rss / 2**20, 1),
            "stderr": lines[0][:300] if len(lines) == 1 else text[:300], "problems": problems}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("toho")
    parser.add_argument("--only")
    parser.add_argument("--json")
    args = parser.parse_args()
    results = []
    with tempfile.TemporaryDirectory(prefix="toho-hostile-") as work:
        for name, argv, expect, make, kind in cases(work):
            if args.only and args.only not in name:
                continue
            r = run_case(args.toho, name, argv, expect, make, work, kind)
            results.append(r)
            status = "ok  " if not r["problems"] else "FAIL"
            print(f"{status} {name}: exit {r['exit']}, {r['seconds']} s, {r['peak_rss_mib']} MiB: "
                  f"{'; '.join(r['problems']) or r['stderr']}", flush=True)
            for path in os.listdir(work):  # big inputs go as soon as their case is done
                full = os.path.join(work, path)
                if os.path.isfile(full):
                    os.remove(full)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    failed = [r for r in results if r["problems"]]
    print(f"hostile cli: {len(results) - len(failed)} of {len(results)} cases held")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
