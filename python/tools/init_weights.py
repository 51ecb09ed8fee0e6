#!/usr/bin/python3
"""init_weights.py --preset paper|demo|tiny [--seed N] [--dtype F32|F16|BF16] OUT: write an
untrained toho-weights file from the PyTorch reference (init_model)."""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main(argv) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--preset", required=True, choices=["paper", "demo", "tiny"])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--dtype", default="F32", choices=["F32", "F16", "BF16"])
    parser.add_argument("out")
    args = parser.parse_args(argv)
    from toho_ref import manifest as mf
    from toho_ref.modules import init_model
    m = mf.preset(args.preset, provenance=f"untrained: python/tools/init_weights.py --preset {args.preset} --seed {args.seed}")
    init_model(m, args.seed).save(args.out, dtype=args.dtype)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
