#!/usr/bin/python3
"""roundtrip.py IN OUT: read IN with read_safetensors and write OUT with write_safetensors,
keeping every tensor's dtype and raw bytes and the metadata. Exit 0, or 1 with a message."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main(argv) -> int:
    if len(argv) != 2:
        print("usage: roundtrip.py IN OUT", file=sys.stderr)
        return 2
    from toho_ref.safetensors_io import read_safetensors, write_safetensors
    try:
        _, metadata, raw = read_safetensors(argv[0])
        write_safetensors(argv[1], raw, metadata)
    except (ValueError, OSError) as e:
        print(f"FAIL: {e}")
        return 1
    print(f"OK {argv[0]} -> {argv[1]}: {len(raw)} tensors")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
