#!/usr/bin/python3
"""Writes the procedural motion data set (docs/TRAINING.md): walk to an object anywhere around,
grasp it (one hand or both), carry out a task; deterministic for (--seed, sequence index).

  build/toho body --npz body.npz
  /usr/bin/python3 python/tools/make_procedural_dataset.py --body body.npz --sequences 4000 --seed 1 --out train.npz \
      [--fps 60] [--jobs 2]

--jobs N builds the sequences in N processes (the same bits as one: each sequence depends only on
the seed and its index).
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--body", required=True, help="body npz from `toho body --npz` (the procedural body)")
    ap.add_argument("--toho", default="build/toho", help="the toho binary (for the objects' surface points)")
    ap.add_argument("--sequences", type=int, default=2400)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--fps", type=float, default=60.0,
                    help="frame rate (default 60: dense enough to interpolate between frames); 3.15 * fps must be whole")
    ap.add_argument("--jobs", type=int, default=1, help="processes (default 1)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    if args.sequences < 1:
        ap.error("--sequences must be at least 1")
    if args.jobs < 1:
        ap.error("--jobs must be at least 1")
    for path, what in ((args.body, "--body"), (args.toho, "--toho")):
        if not os.path.exists(path):
            ap.error(f"{what} {path}: no such file")
    try:
        from toho_train.dataset_io import concatenate_sequences, write_sequences
        from toho_train.procedural import dataset
    except ImportError as e:
        print(f"SKIPPED: {e}")
        return 77
    try:
        dataset.segment_frames(args.fps)
    except ValueError as e:
        ap.error(f"--fps: {e}")
    start = time.time()
    jobs = min(args.jobs, args.sequences)
    bounds = [args.sequences * k // jobs for k in range(jobs + 1)]
    parts = [(args.body, args.toho, bounds[k + 1] - bounds[k], args.seed, args.fps, bounds[k]) for k in range(jobs)]
    if jobs == 1:
        arrays = dataset.generate(*parts[0])
    else:
        import multiprocessing
        with multiprocessing.get_context("fork").Pool(jobs) as pool:
            arrays = concatenate_sequences(pool.starmap(dataset.generate, parts))
        arrays["source"] = np.array(f"toho_train.procedural seed {args.seed}, sequences 0..{args.sequences - 1}, "
                                    f"{args.fps:g} fps, body {os.path.basename(args.body)}")
    write_sequences(args.out, arrays)
    print(f"wrote {args.out}: {args.sequences} sequences, {arrays['poses'].shape[0]} frames at "
          f"{float(arrays['fps']):g} fps in {time.time() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
