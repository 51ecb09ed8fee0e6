#!/usr/bin/python3
"""convert_grab.py GRAB_ROOT --body body.npz --out grab.npz [--toho build/toho] [--subjects s1,s2]:
convert the GRAB sequences (GRAB_ROOT/grab/s*/*.npz) into the project's sequence data set
(docs/TRAINING.md, sections "The sequence data set" and "GRAB"). GRAB files are pickles: convert
only a trusted copy of the official release. Exit 0 done, 1 error, 77 without torch."""
import argparse
import glob
import importlib.util
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def sequence_paths(root, subjects):
    """The sequence files under GRAB_ROOT/grab/<subject>/, sorted; ValueError when there are none."""
    grab = os.path.join(root, "grab")
    if not os.path.isdir(grab):
        raise ValueError(f"{root}: no grab/ folder (GRAB_ROOT is the folder holding grab/ and tools/)")
    folders = sorted(glob.glob(os.path.join(grab, "s*"))) if subjects is None else \
        [os.path.join(grab, s) for s in subjects]
    paths = []
    for folder in folders:
        found = sorted(glob.glob(os.path.join(folder, "*.npz")))
        if subjects is not None and not found:
            raise ValueError(f"{folder}: no sequence files (subject '{os.path.basename(folder)}')")
        paths += found
    if not paths:
        raise ValueError(f"{grab}: no sequence files (grab/s*/*.npz)")
    return paths


def main(argv) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("grab_root")
    parser.add_argument("--body", required=True, help="body model npz from `toho body --npz`")
    parser.add_argument("--out", required=True, help="the data set .npz to write")
    parser.add_argument("--toho", default="build/toho", help="the toho binary (for `toho object`)")
    parser.add_argument("--subjects", default=None, help="comma-separated subject folders, e.g. s1,s2")
    args = parser.parse_args(argv)
    if importlib.util.find_spec("torch") is None or importlib.util.find_spec("numpy") is None:
        print("SKIPPED: convert_grab needs python3-torch and python3-numpy")
        return 77
    from toho_train.grab import convert_grab
    subjects = None if args.subjects is None else [s.strip() for s in args.subjects.split(",") if s.strip()]
    try:
        paths = sequence_paths(args.grab_root, subjects)
        summary = convert_grab(paths, args.body, args.toho, args.out, grab_root=args.grab_root)
    except ValueError as e:
        print(f"convert_grab: error: {e}", file=sys.stderr)
        return 1
    print(f"wrote {summary['out']}: {summary['sequences']} sequences, {summary['frames']} frames at 30 fps, "
          f"{len(summary['skipped'])} skipped")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
