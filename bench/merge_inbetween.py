#!/usr/bin/env python3
"""Merges inbetween_bench's JSON (the engine's backends) with python/bench_inbetween.py's
(PyTorch) into one: per (batch, frames), each backend's figures and their ratio to PyTorch's
end-to-end frames/s. Standard library only."""
import json
import sys


def main(engine_path, torch_path):
    with open(engine_path) as f:
        engine = json.load(f)
    with open(torch_path) as f:
        torch = json.load(f)
    torch_by_shape = {(r["batch"], r["frames"]): r for r in torch.get("results", [])}
    rows = []
    for r in engine["results"]:
        shape = (r["batch"], r["frames"])
        reference = torch_by_shape.get(shape)
        row = {"backend": r["backend"], "batch": shape[0], "frames": shape[1],
               "frames_per_second": r["frames_per_second"], "seconds": r["seconds"],
               "inr_gflops": r["inr_gflops"], "evaluate_frames_per_second": r["evaluate_frames_per_second"]}
        if reference:
            row["torch_frames_per_second"] = reference["frames_per_second"]
            row["ratio_to_torch"] = r["frames_per_second"] / reference["frames_per_second"]
        rows.append(row)
    print(json.dumps({"engine": engine, "torch": torch, "comparison": rows}, indent=2))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
