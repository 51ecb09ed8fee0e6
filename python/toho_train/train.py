#!/usr/bin/python3
"""Trains the three TOHO networks on a sequence data set and exports a toho-weights file
(docs/TRAINING.md, "Training").

  /usr/bin/python3 python/toho_train/train.py --data train.npz --body body.npz --preset demo \
      --out model.safetensors [--minutes 50] [--split 0.1,0.25,0.65] [--seed 0] [--dtype F16]
      [--provenance TEXT] [--tau-mix uniform=0.25,grid=0.3,...] [--smoothness-fps 30]

--minutes is the training wall clock of all three networks together (the sample preprocessing,
cached next to the data set, and the export come on top); --split gives each network its share,
in pipeline order object_sampler,goal_net,inbetween (or by name: object=0.1,goal=0.3,inbetween=0.6).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

NETWORKS = ("object_sampler", "goal_net", "inbetween")
ALIASES = {"object": "object_sampler", "object_sampler": "object_sampler", "goal": "goal_net",
           "goal_net": "goal_net", "inbetween": "inbetween", "inbetweener": "inbetween"}
DEFAULT_SPLIT = "0.1,0.25,0.65"
BATCH = {"object_sampler": 64, "goal_net": 64, "inbetween": 32}
LR = {"object_sampler": 1e-3, "goal_net": 1e-3, "inbetween": 5e-4}
BPS_SEED = 0  # the BPS basis is fixed (not --seed): one cached sample set serves every seed
HELD_OUT = 0.1
SMOOTHNESS_WINDOWS = 256  # held-out windows of the exported inbetweener's smoothness figures


def parse_split(text: str):
    parts = [p.strip() for p in text.split(",") if p.strip()]
    if len(parts) != 3:
        raise ValueError(f"--split needs three shares, got '{text}'")
    if all("=" in p for p in parts):
        shares = {}
        for p in parts:
            name, value = p.split("=", 1)
            if name.strip() not in ALIASES:
                raise ValueError(f"--split: unknown network '{name}' (object, goal, inbetween)")
            shares[ALIASES[name.strip()]] = float(value)
        if set(shares) != set(NETWORKS):
            raise ValueError("--split must name object, goal and inbetween once each")
    else:
        shares = dict(zip(NETWORKS, (float(p) for p in parts)))
    if any(not (v >= 0 and math.isfinite(v)) for v in shares.values()) or sum(shares.values()) <= 0:
        raise ValueError(f"--split shares must be >= 0 and not all 0, got '{text}'")
    total = sum(shares.values())
    return {k: v / total for k, v in shares.items()}


def parse_weights(text: str):
    """'goal_net.kl=0.05,inbetween.markers=10' -> {net: {term: weight}}."""
    out = {}
    for item in filter(None, (p.strip() for p in text.split(","))):
        key, _, value = item.partition("=")
        net, _, term = key.strip().partition(".")
        if ALIASES.get(net) is None or not term or not value:
            raise ValueError(f"--weights: '{item}' is not NET.TERM=VALUE (NET: object, goal, inbetween)")
        out.setdefault(ALIASES[net], {})[term] = float(value)
    return out


def parse_tau_mix(text: str):
    """'uniform=1,grid=2' -> {kind: share} (the inbetweener's tau draws; '' keeps TAU_MIX)."""
    from toho_train.inbetweener import TAU_MIX
    out = {}
    for item in filter(None, (p.strip() for p in text.split(","))):
        kind, _, value = item.partition("=")
        kind = kind.strip()
        if kind not in TAU_MIX or not value.strip():
            raise ValueError(f"--tau-mix: '{item}' is not KIND=SHARE (KIND: {', '.join(TAU_MIX)})")
        share = float(value)
        if not (share >= 0 and math.isfinite(share)):
            raise ValueError(f"--tau-mix: the share of '{kind}' must be >= 0, got {value}")
        out[kind] = share
    if out and sum(out.values()) <= 0:
        raise ValueError("--tau-mix: the shares are all 0")
    return out or None


def parse_learning_rates(text: str):
    """'inbetween=2e-4' -> {net: initial learning rate} ('' keeps LR)."""
    out = {}
    for item in filter(None, (p.strip() for p in text.split(","))):
        name, _, value = item.partition("=")
        if ALIASES.get(name.strip()) is None or not value.strip():
            raise ValueError(f"--lr: '{item}' is not NET=RATE (NET: object, goal, inbetween)")
        rate = float(value)
        if not (rate > 0 and math.isfinite(rate)):
            raise ValueError(f"--lr: the rate of '{name.strip()}' must be > 0, got {value}")
        out[ALIASES[name.strip()]] = rate
    return out


def warm_start_inbetween(tm, path) -> None:
    """Loads the inbetweener of a toho-weights file into `tm` to go on training it. The
    inbetweener has no batch norm, so its exported tensors are its training parameters (rounded
    to the file's dtype); the cVAE decoders' norms are folded at export and cannot be resumed
    this way. The file's inbetween section must equal the one being trained."""
    from toho_ref.modules import Model
    init = Model.load(path)
    if init.manifest["inbetween"] != tm.manifest["inbetween"]:
        raise ValueError(f"--init-inbetween {path}: its inbetween section {init.manifest['inbetween']} differs "
                         f"from the one being trained {tm.manifest['inbetween']} (same --preset, --contact-head "
                         f"and --time-frequencies?)")
    tm.inbetween.load_state_dict(init.inbetween.state_dict())


def split_sequences(count: int, seed: int, held_out: float = HELD_OUT):
    """(train, held-out) sequence indices; with one sequence both are that sequence."""
    import torch
    perm = torch.randperm(count, generator=torch.Generator().manual_seed(seed))
    if count < 2:
        return perm, perm
    held = max(1, int(round(held_out * count)))
    return perm[held:].sort().values, perm[:held].sort().values


def log(text: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {text}", flush=True)


def train(args) -> dict:
    import numpy as np
    import torch

    from toho_ref.manifest import preset
    from toho_ref.modules import uniform_ball
    from toho_ref.training import TrainingModel
    from toho_train.body import load_body
    from toho_train.export import check_model, export
    from toho_train.goal_net import GoalNetObjective
    from toho_train.inbetweener import InbetweenObjective
    from toho_train.loop import evaluate, fit
    from toho_train.object_sampler import ObjectSamplerObjective
    from toho_train.samples import build_samples

    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    shares = parse_split(args.split)
    with np.load(args.data, allow_pickle=False) as d:
        tasks = [str(t) for t in d["tasks"]]
        envelope = json.loads(str(d["envelope"])) if "envelope" in d.files else None
    manifest = preset(args.preset)
    if envelope is not None:  # what the data covers: the engine warns about requests outside it
        manifest = manifest.replace(envelope=envelope)
    if args.contact_head:
        manifest = manifest.replace(inbetween={"contact_head": True})
    if args.time_frequencies:
        manifest = manifest.replace(inbetween={"time_frequencies": args.time_frequencies})
    if tasks != manifest.tasks:
        log(f"tasks of the data set {tasks} replace the preset's {manifest.tasks}")
        manifest = manifest.replace(tasks=tasks, goal_tasks=["touch"] + tasks)
    tm = TrainingModel(manifest, seed=args.seed)
    with torch.no_grad():
        basis = uniform_ball(np.random.RandomState(BPS_SEED), manifest["bps"]["points"], manifest["bps"]["radius"])
        tm.bps.basis.copy_(torch.from_numpy(basis))
    body = load_body(args.body)
    t_prep = time.monotonic()
    samples = build_samples(args.data, args.body, body, tm.bps.basis, manifest["goal_net"]["rh2obj_points"],
                            cache=not args.no_cache, log=log)
    prep_seconds = time.monotonic() - t_prep
    S = samples["sequences"]
    train_seq, held_seq = split_sequences(S, args.seed)
    log(f"{S} sequences: {len(train_seq)} train, {len(held_seq)} held out; preset {args.preset}; "
        f"{args.minutes:g} min split {', '.join(f'{k} {v:.2f}' for k, v in shares.items())}")

    weights = parse_weights(args.weights)
    learning_rates = {**LR, **parse_learning_rates(args.lr)}
    objectives = {
        "object_sampler": ObjectSamplerObjective(tm, samples, weights.get("object_sampler")),
        "goal_net": GoalNetObjective(tm, samples, body, weights.get("goal_net")),
        "inbetween": InbetweenObjective(tm, samples, body, weights.get("inbetween"),
                                        seed=args.seed + NETWORKS.index("inbetween"), tau_mix=parse_tau_mix(args.tau_mix)),
    }
    for name, obj in objectives.items():
        unknown = set(weights.get(name, {})) - set(obj.default_weights)
        if unknown:
            raise ValueError(f"--weights: {name} has no loss term {sorted(unknown)} (terms: {sorted(obj.weights)})")
    if args.init_inbetween:  # after the objective's own initialisation; keeps the file's input norm
        warm_start_inbetween(tm, args.init_inbetween)
        log(f"inbetween: starts from {args.init_inbetween}")
    else:
        objectives["inbetween"].set_norm(objectives["inbetween"].sample_ids(train_seq))
    summary = {"data": os.path.abspath(args.data), "source": samples["source"], "sequences": S,
               "train_sequences": len(train_seq), "held_out_sequences": len(held_seq), "preset": args.preset,
               "minutes": args.minutes, "seed": args.seed, "learning_rates": learning_rates,
               "init_inbetween": os.path.abspath(args.init_inbetween) if args.init_inbetween else None, "threads": args.threads, "split": shares,
               "preprocessing_seconds": prep_seconds,
               "weights": {name: obj.weights for name, obj in objectives.items()},
               "tau_mix": objectives["inbetween"].tau_mix, "networks": {}}
    for i, name in enumerate(NETWORKS):
        obj = objectives[name]
        train_ids, held_ids = obj.sample_ids(train_seq), obj.sample_ids(held_seq)
        seconds = args.minutes * 60.0 * shares[name]
        if seconds <= 0 and not args.steps:
            log(f"{name}: no time (share 0): left untrained")
            continue
        log(f"{name}: {len(train_ids)} train / {len(held_ids)} held-out samples, {seconds:.0f} s")
        result = fit(obj, train_ids, held_ids, seconds=seconds if seconds > 0 else math.inf,
                     batch=args.batch or BATCH[name], lr=learning_rates[name], max_steps=args.steps,
                     log_every=args.log_every, keep_best=not args.keep_last, seed=args.seed + i,
                     warmup_steps=args.warmup_steps if name == "inbetween" and args.init_inbetween else 0, log=log)
        result["train_samples"], result["held_out_samples"] = len(train_ids), len(held_ids)
        summary["networks"][name] = result
        log(f"{name}: {result['steps']} steps in {result['seconds']:.0f} s, "
            f"{1000 * result['seconds_per_step']:.1f} ms/step (batch {result['batch']})")

    provenance = (f"toho_train preset {args.preset}: {S} sequences from '{samples['source']}' "
                  f"({len(train_seq)} train, {len(held_seq)} held out), {args.minutes:g} min on "
                  f"{args.threads} CPU threads, seed {args.seed}")
    if args.provenance:
        provenance += f"; {args.provenance}"
    model = export(tm, args.out, provenance, dtype=args.dtype)
    summary["provenance"] = provenance
    summary["check_model"] = check_model(args.out)
    log(summary["check_model"])
    # The exported file on the held-out samples (folded batch norms, rounded to --dtype).
    nets = {"object_sampler": model.object_sampler, "goal_net": model.goal_net, "inbetween": model.inbetween}
    for name in summary["networks"]:
        obj = objectives[name]
        held = obj.sample_ids(held_seq)
        summary["networks"][name]["exported_held_out"] = evaluate(obj, held, net=nets[name])
        log(f"{name} exported ({args.dtype}) held-out: "
            + " ".join(f"{k} {v:.4g}" for k, v in summary["networks"][name]["exported_held_out"].items()))
        if name == "inbetween" and args.smoothness_fps > 0 and len(held):
            some = held[torch.randperm(len(held), generator=torch.Generator().manual_seed(0))[:SMOOTHNESS_WINDOWS]]
            smooth = obj.smoothness(some, fps=args.smoothness_fps, net=nets[name])
            summary["networks"][name]["exported_smoothness"] = smooth
            log(f"{name} exported at {args.smoothness_fps:g} fps ({smooth['windows']} held-out windows): marker "
                f"acceleration {smooth['accel']:.3g} m/s^2 (ground truth {smooth['accel_gt']:.3g}), largest pelvis "
                f"step {100 * smooth['pelvis_step_max']:.2f} cm ({100 * smooth['pelvis_step_max_gt']:.2f}), "
                f"marker error {100 * smooth['marker_error']:.2f} cm")
    with open(args.out + ".train.json", "w") as f:
        json.dump(summary, f, indent=1)
    log(f"wrote {args.out} and {args.out}.train.json")
    return summary


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", required=True, help="sequence data set (.npz, docs/TRAINING.md)")
    p.add_argument("--body", required=True, help="body npz (`toho body --npz`)")
    p.add_argument("--preset", default="demo", help="manifest preset: paper, demo or tiny")
    p.add_argument("--contact-head", action="store_true",
                   help="add the INR's 8 foot-contact logits (docs/MODEL.md, 'Stage 3'), trained with BCE")
    p.add_argument("--time-frequencies", type=int, default=None,
                   help="K of the INR's time embedding (default: the preset's; docs/TRAINING.md \"Continuous τ\")")
    p.add_argument("--out", required=True, help="toho-weights file to write")
    p.add_argument("--minutes", type=float, default=50.0, help="training wall clock, all networks (default 50)")
    p.add_argument("--split", default=DEFAULT_SPLIT,
                   help=f"time shares object_sampler,goal_net,inbetween (default {DEFAULT_SPLIT})")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--dtype", default="F16", choices=["F32", "F16", "BF16"])
    p.add_argument("--provenance", default="", help="text appended to the manifest's provenance")
    p.add_argument("--weights", default="", help="loss weight overrides, e.g. goal.kl=0.05,inbetween.markers=10")
    p.add_argument("--tau-mix", default="",
                   help="the inbetweener's tau draws, shares of uniform, grid, dense_start, dense_end, curve, "
                        "native (e.g. uniform=1,grid=1; default: docs/TRAINING.md 'Continuous τ')")
    p.add_argument("--smoothness-fps", type=float, default=30.0,
                   help="frame rate of the exported inbetweener's smoothness check on held-out windows "
                        "(default 30; 0: skip)")
    p.add_argument("--threads", type=int, default=1,
                   help="torch CPU threads (default 1: the ops are small, a second thread gains little and "
                        "costs 10-100x when the cores are shared)")
    p.add_argument("--init-inbetween", default="", metavar="MODEL",
                   help="go on training the inbetweener of this toho-weights file (its manifest's inbetween "
                        "section must match) instead of starting from the initial weights")
    p.add_argument("--warmup-steps", type=int, default=300,
                   help="with --init-inbetween: steps over which the learning rate ramps up from 0 (default 300)")
    p.add_argument("--lr", default="", help="initial learning rate overrides, e.g. inbetween=2e-4 "
                   "(default object 1e-3, goal 1e-3, inbetween 5e-4; each decays to 1e-5)")
    p.add_argument("--steps", type=int, default=None, help="at most this many steps per network")
    p.add_argument("--batch", type=int, default=None, help="batch size of every network (default 64/64/32)")
    p.add_argument("--log-every", type=float, default=30.0, help="seconds between log lines (default 30)")
    p.add_argument("--keep-last", action="store_true", help="export the last state, not the best held-out one")
    p.add_argument("--no-cache", action="store_true", help="rebuild the samples, write no cache")
    args = p.parse_args(argv)
    try:
        args.split_shares = parse_split(args.split)
        parse_weights(args.weights)
        parse_learning_rates(args.lr)
    except ValueError as e:
        p.error(str(e))
    try:
        import torch  # noqa: F401
    except ImportError:
        print("SKIPPED: python3-torch is not installed", file=sys.stderr)
        return 77
    try:
        parse_tau_mix(args.tau_mix)
    except ValueError as e:
        p.error(str(e))
    train(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
