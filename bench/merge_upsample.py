#!/usr/bin/env python3
"""Merges upsample_bench's JSON (the engine's backends) with python/bench_upsample.py's (PyTorch,
the same motions) into one: every row of both under "results", and per (motions, schedule) each
backend's evaluate frames/s over PyTorch's. Standard library only."""
import json
import sys


def main(engine_path, torch_path):
    with open(engine_path) as f:
        engine = json.load(f)
    with open(torch_path) as f:
        torch = json.load(f)
    reference = {(r["motions"], r["schedule"]): r for r in torch.get("results", [])}
    ratios = []
    for r in engine["results"]:
        ref = reference.get((r["motions"], r["schedule"]))
        if ref:
            ratios.append({"device": r["device"], "motions": r["motions"], "schedule": r["schedule"],
                           "evaluate_over_torch": r["evaluate_frames_per_second"] / ref["evaluate_frames_per_second"]})
    out = {"cpu": engine.get("cpu"), "engine": {k: v for k, v in engine.items() if k != "results"},
           "torch": {k: v for k, v in torch.items() if k != "results"},
           "results": engine["results"] + torch.get("results", []), "evaluate_over_torch": ratios}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
