#!/usr/bin/python3
"""compare_tensor_bytes.py A B: exit 0 iff both safetensors files hold the same tensor names
with identical (dtype, shape, raw bytes) each; otherwise print the first difference, exit 1.
(The header text and metadata are not compared.)"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def first_difference(a: dict, b: dict):
    names_a, names_b = set(a), set(b)
    for name in sorted(names_a | names_b):
        if name not in names_b:
            return f"tensor '{name}' is only in the first file"
        if name not in names_a:
            return f"tensor '{name}' is only in the second file"
        (da, sa, ba), (db, sb, bb) = a[name], b[name]
        if da != db:
            return f"tensor '{name}': dtype {da} vs {db}"
        if tuple(sa) != tuple(sb):
            return f"tensor '{name}': shape {list(sa)} vs {list(sb)}"
        if ba != bb:
            index = next(i for i in range(len(ba)) if ba[i] != bb[i])
            return f"tensor '{name}': bytes differ first at byte {index} of {len(ba)}"
    return None


def main(argv) -> int:
    if len(argv) != 2:
        print("usage: compare_tensor_bytes.py A B", file=sys.stderr)
        return 2
    from toho_ref.safetensors_io import read_safetensors
    try:
        _, _, raw_a = read_safetensors(argv[0])
        _, _, raw_b = read_safetensors(argv[1])
    except (ValueError, OSError) as e:
        print(f"FAIL: {e}")
        return 1
    difference = first_difference(raw_a, raw_b)
    if difference:
        print(f"DIFFER {argv[0]} {argv[1]}: {difference}")
        return 1
    print(f"SAME {argv[0]} {argv[1]}: {len(raw_a)} tensors")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
