#!/usr/bin/python3
"""bench_upsample.py: the PyTorch side of bench/upsample_bench (docs/UPSAMPLING.md).

    bench_upsample.py --model FILE --keyframes FILE.npz [--motions 1,64,1024]
                      [--schedules 30,60,120,240,random] [--repeats 2] [--threads N]

The same motions as the engine's bench: the segment keyframes upsample_bench --keyframes-out
wrote (2 segments per motion). With toho_ref (float32, torch.no_grad()):

  evaluate     the segments' INR weights synthesized once (resident), then INR.evaluate and
               postprocess at the schedule's tau, in chunks of at most --chunk-frames frames
               (as the engine's Motion::evaluate); best of --repeats after a warm-up
  inbetween    the whole inbetweener from the keyframes (hypernetwork, synthesis, evaluate,
               postprocess): the part of the engine's end-to-end figure PyTorch has (no body,
               no object motion, no export)

Schedules as the engine's: round(3.15 s * F) + 1 uniform frames per segment, or 96 random tau
(uniform in [0, 1], seed 7; other values than the engine's, the same count). Prints one JSON
object on stdout; exit 77 without torch.
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

SEGMENT_SECONDS = 3.15
RANDOM_FRAMES = 96


def parse_args(argv):
    p = argparse.ArgumentParser(description="PyTorch reference of the upsampling benchmark")
    p.add_argument("--model", required=True)
    p.add_argument("--keyframes", required=True, help="upsample_bench --keyframes-out FILE")
    p.add_argument("--motions", default="1,64,1024")
    p.add_argument("--schedules", default="30,60,120,240,random")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    p.add_argument("--chunk-frames", type=int, default=16384)
    a = p.parse_args(argv)
    a.motions = [int(v) for v in a.motions.split(",")]
    a.schedules = a.schedules.split(",")
    for s in a.schedules:
        if s != "random" and not (s.replace(".", "", 1).isdigit() and float(s) > 0):
            p.error(f"--schedules: {s!r} is neither a frame rate nor 'random'")
    if a.repeats < 1 or a.threads < 1 or a.chunk_frames < 1 or min(a.motions) < 1:
        p.error("--repeats, --threads, --chunk-frames and --motions must be >= 1")
    return a


def schedule_tau(torch, schedule, segments, generator):
    if schedule == "random":
        return torch.rand(segments, RANDOM_FRAMES, generator=generator)
    frames = round(SEGMENT_SECONDS * float(schedule)) + 1
    return torch.linspace(0.0, 1.0, frames, dtype=torch.float64).float().expand(segments, frames).contiguous()


def main(argv):
    args = parse_args(argv)
    try:
        import numpy as np
        import torch
        from toho_ref import modules as M
    except ImportError as e:
        print(json.dumps({"skipped": f"needs python3-torch and python3-numpy ({e})"}))
        return 77
    from bench_inbetween import blas_info, cpu_model

    torch.set_num_threads(args.threads)
    blas, _ = blas_info(torch, args.threads)
    data = np.load(args.keyframes)
    keys_all = [torch.from_numpy(data[k].astype(np.float32)) for k in
                ("start_pose", "end_pose", "start_translation", "end_translation")]
    if keys_all[0].shape[0] < 2 * max(args.motions):
        print(f"bench_upsample.py: {args.keyframes} holds {keys_all[0].shape[0]} segments, "
              f"--motions needs {2 * max(args.motions)}", file=sys.stderr)
        return 2
    results = []
    clock = time.perf_counter
    with torch.no_grad():
        model = M.Model.load(args.model).float()
        ib = model.inbetween
        joints, blend = model.manifest.joints, model.manifest.blend_tau
        for n in args.motions:
            keys = [k[:2 * n].contiguous() for k in keys_all]
            theta_1, theta_T, t_1, t_T = keys
            weights = ib.synthesize(ib.connector_params(M.inbetween_input(theta_1, theta_T, t_1, t_T)))
            for schedule in args.schedules:
                tau = schedule_tau(torch, schedule, 2 * n, torch.Generator().manual_seed(7))
                frames = tau.numel()
                step = max(1, args.chunk_frames // tau.shape[1])

                def evaluate(w):
                    for lo in range(0, 2 * n, step):
                        hi = min(2 * n, lo + step)
                        part = [(W[lo:hi], b[lo:hi]) for W, b in w]
                        y = ib.inr.evaluate(part, tau[lo:hi])
                        M.postprocess(y, theta_1[lo:hi], theta_T[lo:hi], t_1[lo:hi], t_T[lo:hi], tau[lo:hi],
                                      joints, blend)

                evaluate(weights)  # warm-up
                best_eval = float("inf")
                for _ in range(args.repeats):
                    t0 = clock()
                    evaluate(weights)
                    best_eval = min(best_eval, clock() - t0)
                best_all = float("inf")
                for _ in range(args.repeats):
                    t0 = clock()
                    w = ib.synthesize(ib.connector_params(M.inbetween_input(theta_1, theta_T, t_1, t_T)))
                    evaluate(w)
                    best_all = min(best_all, clock() - t0)
                label = "random" if schedule == "random" else f"{float(schedule):g}fps"
                row = {"device": "pytorch", "motions": n, "schedule": label, "frames": frames,
                       "evaluate_seconds": best_eval, "evaluate_frames_per_second": frames / best_eval,
                       "inbetween_seconds": best_all, "inbetween_frames_per_second": frames / best_all}
                print(f"bench_upsample.py: pytorch {n} motions {label}: evaluate {frames / best_eval:.0f} frames/s, "
                      f"inbetween {frames / best_all:.0f} frames/s", file=sys.stderr, flush=True)
                results.append(row)
    print(json.dumps({"bench": "bench_upsample.py", "cpu": cpu_model(), "torch_version": torch.__version__,
                      "threads": torch.get_num_threads(), "blas": blas, "model": args.model,
                      "segment_seconds": SEGMENT_SECONDS, "random_frames_per_segment": RANDOM_FRAMES,
                      "repeats": args.repeats, "results": results}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
