#!/usr/bin/python3
"""Combines toho-weights files that were trained network by network into one model.

The three networks train independently (docs/TRAINING.md, "Training"), so on a machine with two
cores two `train.py` runs, one per core, each with its own `--split` (for example 0.2,0.8,0 and
0,0,1), finish in half the wall clock of one. This takes each network's tensors from the file
that trained it:

  /usr/bin/python3 python/tools/combine_models.py --out model.safetensors \\
      object_sampler,goal_net=a.safetensors inbetween=b.safetensors

Every file must agree on what the networks share (format, tasks, body, BPS and its `bps.basis`,
envelope); each network's own manifest section (its sizes) comes from the file that trained it,
and the provenances are joined. Tensors are copied byte for byte (no dtype conversion).
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

NETWORKS = ("object_sampler", "goal_net", "inbetween")


def parse_source(text: str):
    names, sep, path = text.partition("=")
    nets = [n.strip() for n in names.split(",") if n.strip()]
    if not sep or not path or not nets or any(n not in NETWORKS for n in nets):
        raise ValueError(f"'{text}' is not NET[,NET...]=FILE (NET: {', '.join(NETWORKS)})")
    return nets, path


def combine(sources, out_path):
    from toho_ref.manifest import METADATA_KEY
    from toho_ref.safetensors_io import read_safetensors, write_safetensors

    owner = {}
    for nets, path in sources:
        for net in nets:
            if net in owner:
                raise ValueError(f"{net} is taken from both {owner[net]} and {path}")
            owner[net] = path
    missing = [n for n in NETWORKS if n not in owner]
    if missing:
        raise ValueError(f"no file gives {', '.join(missing)}")
    files = {}
    for _, path in sources:
        _, metadata, raw = read_safetensors(path)
        if METADATA_KEY not in metadata:
            raise ValueError(f"{path}: no toho manifest in the metadata")
        files[path] = (json.loads(metadata[METADATA_KEY]), metadata, raw)
    first_path = sources[0][1]
    manifest, metadata, raw = files[first_path]

    def shared(m):
        return {k: v for k, v in m.items() if k != "provenance" and k not in NETWORKS}
    for path, (m, _, r) in files.items():
        if shared(m) != shared(manifest):
            raise ValueError(f"{path}: its manifest differs from {first_path}'s in what the networks share")
        if r.get("bps.basis") != raw.get("bps.basis"):
            raise ValueError(f"{path}: its bps.basis differs from {first_path}'s")
    tensors = {}
    for name, value in raw.items():
        net = name.split(".", 1)[0]
        tensors[name] = files[owner[net]][2][name] if net in owner else value
    for net, path in owner.items():
        if not any(n.startswith(net + ".") for n in files[path][2]):
            raise ValueError(f"{path} has no {net} tensors")
    combined = dict(manifest)
    for net, path in owner.items():
        combined[net] = files[path][0][net]
    combined["provenance"] = "; ".join(
        f"{','.join(nets)} from: {files[path][0]['provenance']}" for nets, path in sources)
    out_metadata = dict(metadata)
    out_metadata[METADATA_KEY] = json.dumps(combined, separators=(",", ":"))
    write_safetensors(out_path, tensors, out_metadata)
    return combined


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sources", nargs="+", help="NET[,NET...]=FILE")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    try:
        sources = [parse_source(s) for s in args.sources]
        combined = combine(sources, args.out)
    except (ValueError, OSError) as e:
        print(f"combine_models: {e}", file=sys.stderr)
        return 1
    print(f"wrote {args.out}: {combined['provenance']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
