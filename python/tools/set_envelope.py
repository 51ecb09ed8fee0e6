#!/usr/bin/python3
"""set_envelope.py IN OUT (--envelope JSON | --remove): write OUT, a copy of the toho-weights file
IN whose manifest has the envelope JSON (docs/WEIGHTS.md, "The envelope"), or none; every
tensor's dtype and bytes are kept. Exit 0, 1 with a message for a bad file or envelope."""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main(argv) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("input")
    parser.add_argument("output")
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--envelope", help='e.g. \'{"object_distance": [0.4, 4.0], "betas": [-2, 2]}\'')
    which.add_argument("--remove", action="store_true", help="write the manifest without an envelope")
    args = parser.parse_args(argv)
    from toho_ref import manifest as mf
    from toho_ref.safetensors_io import read_safetensors, write_safetensors
    try:
        _, metadata, raw = read_safetensors(args.input)
        data = mf.Manifest.from_json(metadata[mf.METADATA_KEY]).to_dict()
        if args.remove:
            data.pop("envelope", None)
        else:
            try:
                data["envelope"] = json.loads(args.envelope)
            except ValueError as e:
                raise ValueError(f"--envelope is not valid JSON: {e}") from None
        metadata = dict(metadata, **{mf.METADATA_KEY: mf.Manifest.from_dict(data).to_json()})
        write_safetensors(args.output, raw, metadata)
    except (ValueError, OSError, KeyError) as e:
        print(f"set_envelope.py: {e}", file=sys.stderr)
        return 1
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
