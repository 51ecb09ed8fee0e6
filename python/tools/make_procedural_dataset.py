#!/usr/bin/python3
"""Writes the procedural motion data set (docs/TRAINING.md): walk to a table, grasp with the
right hand, carry out a task; deterministic for (--seed, sequence index).

  build/toho body --npz body.npz
  /usr/bin/python3 python/tools/make_procedural_dataset.py --body body.npz --sequences 2400 --seed 1 --out train.npz
"""
import argparse
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--body", required=True, help="body npz from `toho body --npz` (the procedural body)")
    ap.add_argument("--toho", default="build/toho", help="the toho binary (for the objects' surface points)")
    ap.add_argument("--sequences", type=int, default=2400)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    if args.sequences < 1:
        ap.error("--sequences must be at least 1")
    for path, what in ((args.body, "--body"), (args.toho, "--toho")):
        if not os.path.exists(path):
            ap.error(f"{what} {path}: no such file")
    try:
        from toho_train.dataset_io import write_sequences
        from toho_train.procedural import dataset
    except ImportError as e:
        print(f"SKIPPED: {e}")
        return 77
    start = time.time()
    arrays = dataset.generate(args.body, args.toho, args.sequences, args.seed)
    write_sequences(args.out, arrays)
    print(f"wrote {args.out}: {args.sequences} sequences, {arrays['poses'].shape[0]} frames at "
          f"{float(arrays['fps']):g} fps in {time.time() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
