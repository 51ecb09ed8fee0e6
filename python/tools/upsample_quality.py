#!/usr/bin/env python3
"""Upsampling quality (issue 21): a motion at 60, 120 or 240 fps from toho's continuous motion
function (the INR evaluated at the new τ) against classical interpolation of keys at a lower base
rate (30, 15, 10 fps), on held-out procedural sequences whose ground truth is known at any τ.

    /usr/bin/python3 python/tools/upsample_quality.py [--toho build/toho] [--data train-work/test.npz] \\
        [--body train-work/body.npz] [--requests 24] [--rates 60,120,240] [--base-rates 30,15,10] \\
        [--workdir DIR] [--json OUT]

The requests are the quality gate's held-out ones (evaluate.py gate_heldout_requests: the same
sequences, seed and latent streams, the default request `{}` as line 0 of every requests file and
not measured), through `toho generate --backend cpu --fps F` with the default 3.15 s segments, one
run per rate (a rate that is both a base and a target runs once). The ground truth is evaluate.py's
GateGroundTruth: the procedural generator's own sequence rebuilt with the schedule's frame count
per segment. Methods, each at the F fps frames (τ, segment), for every base rate B:

  toho_inr            `toho generate --fps F`: the INR at the new τ (what `toho upsample` gives)
  toho{B}_slerp       toho's B fps output (`--fps B`): per-joint quaternion slerp of the local
                      rotations, linear root translation; the object pose the same way
  toho{B}_catmull_rom the same keys: uniform Catmull-Rom in τ (quality.catmull_rom: phantom end
                      points on the parabola through the three end keys) on the translations and on
                      the hemisphere-aligned quaternions (w, x, y, z), then normalised
  toho{B}_cubic       the same keys: natural cubic spline in τ (second derivative 0 at both ends of
                      each segment) on the translations and the aligned quaternions, normalised
  gt{B}_slerp, gt{B}_catmull_rom   the same on the ground truth sampled at B fps (as many frames per
                      segment as toho's B fps run: the floor a user with B fps mocap has)

B = 30 gives the names toho30_*, gt30_* (B = 7.5: toho7.5_*). Each segment is interpolated on its
own τ (the manipulation's keys start at the touch frame the two segments share). F = 30 is always
a target (the reference row: interpolation of 30 fps keys at the keys gives the keys). Metrics
against the ground truth at the same frames, pooled over the requests: world-joint error (FK of
the interpolated local rotations + translation with the request's betas, evaluate.posed_points)
mean and p95, local-rotation geodesic error (mean over frames and the 55 joints),
quality.foot_skating (pooled as the gate does), quality.joint_accelerations (mean; its ratio to the
ground truth's at the same rate = "jitter"), the mean |acceleration - the ground truth's|, and the
largest horizontal (xz) pelvis step between frames. For the toho{B}_* rows also the world-joint
distance to toho_inr at the same frames (to_inr_mean_cm, _p95_cm, _max_cm): the interpolation's
own error on toho's motion, whatever the model's error to the ground truth. The INR's values at
a τ do not depend on the schedule it is evaluated on (checked: inr_endpoint_spread_m, the largest
joint difference between the runs at the segments' end frames, τ = 0 and 1), so that distance is
the interpolation error alone.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
PYTHON_DIR = os.path.dirname(HERE)
REPO_DIR = os.path.dirname(PYTHON_DIR)
for _p in (PYTHON_DIR, HERE):
    if _p not in sys.path:
        sys.path.insert(0, _p)

import numpy as np  # noqa: E402

from toho_train import quality as Q  # noqa: E402

KEY_FPS = 30.0                       # always a target rate; the base rate of the toho30_* / gt30_* methods
TOHO_KINDS = ("slerp", "catmull_rom", "cubic")   # interpolations of toho's keys
GT_KINDS = ("slerp", "catmull_rom")              # ... and of the ground truth's


def rate_label(fps):
    """30.0 -> '30', 7.5 -> '7.5': the base rate as it appears in method names."""
    return f"{float(fps):g}"


def method_specs(base_rates):
    """[(method, keys source 'toho'/'gt' or None, base fps or None, kind or None)]: toho_inr, then per
    base rate (in the order given) toho{B}_{slerp, catmull_rom, cubic}, gt{B}_{slerp, catmull_rom}."""
    out = [("toho_inr", None, None, None)]
    for b in base_rates:
        out += [(f"toho{rate_label(b)}_{k}", "toho", float(b), k) for k in TOHO_KINDS]
        out += [(f"gt{rate_label(b)}_{k}", "gt", float(b), k) for k in GT_KINDS]
    return out


def parse_rates(text):
    """'30,15,10' -> [30.0, 15.0, 10.0] (order kept, duplicates dropped); each > 0."""
    rates = list(dict.fromkeys(float(r) for r in text.split(",") if r.strip()))
    if any(r <= 0 for r in rates):
        raise ValueError(f"frame rates must be positive: {text!r}")
    return rates


METHODS = tuple(m for m, *_ in method_specs([KEY_FPS]))  # the 30 fps base's methods


# ----------------------------------------------------------------------------------------------
# interpolation of keys [M, ...] at increasing key τ [M] to τ [Q] in [τ_0, τ_M-1] (numpy)
# ----------------------------------------------------------------------------------------------

def intervals(key_tau, tau):
    """(k [Q], s [Q]): the key interval [τ_k, τ_k+1] holding each τ and the position in it, 0..1."""
    key_tau = np.asarray(key_tau, np.float64)
    k = np.clip(np.searchsorted(key_tau, tau, side="right") - 1, 0, len(key_tau) - 2)
    return k, np.clip((np.asarray(tau, np.float64) - key_tau[k]) / (key_tau[k + 1] - key_tau[k]), 0.0, 1.0)


def _col(s, x):
    return s.reshape((-1,) + (1,) * (np.ndim(x) - 1))


def linear(key_tau, x, tau):
    k, s = intervals(key_tau, tau)
    x = np.asarray(x, np.float64)
    return x[k] + _col(s, x) * (x[k + 1] - x[k])


def align_hemisphere(q):
    """Unit quaternions [M, ..., 4] with each one's sign flipped where needed so that consecutive
    ones (along axis 0) have a non-negative dot product: the same rotations, the short way."""
    q = np.asarray(q, np.float64)
    flip = np.where((q[1:] * q[:-1]).sum(-1) < 0, -1.0, 1.0)
    sign = np.concatenate([np.ones((1,) + flip.shape[1:]), np.cumprod(flip, axis=0)])
    return q * sign[..., None]


def slerp(key_tau, q, tau):
    """Quaternion slerp between consecutive keys q [M, ..., 4] (hemisphere-aligned, unit)."""
    k, s = intervals(key_tau, tau)
    q0, q1 = np.asarray(q, np.float64)[k], np.asarray(q, np.float64)[k + 1]
    s = _col(s, q0[..., 0])
    theta = np.arccos(np.clip((q0 * q1).sum(-1), -1.0, 1.0))
    sin = np.sin(theta)
    small = sin < 1e-9
    safe = np.where(small, 1.0, sin)
    w0 = np.where(small, 1.0 - s, np.sin((1.0 - s) * theta) / safe)
    w1 = np.where(small, s, np.sin(s * theta) / safe)
    return normalize(w0[..., None] * q0 + w1[..., None] * q1)


def catmull_rom(key_tau, x, tau):
    """Uniform Catmull-Rom through keys evenly spaced in τ (quality.catmull_rom)."""
    key_tau = np.asarray(key_tau, np.float64)
    a, b = key_tau[0], key_tau[-1]
    if np.abs(key_tau - np.linspace(a, b, len(key_tau))).max() > 1e-6 * max(1.0, b - a):
        raise ValueError("catmull_rom: the keys must be evenly spaced")
    return Q.catmull_rom(x, (np.asarray(tau, np.float64) - a) / (b - a))


def natural_cubic(key_tau, x, tau):
    """Natural cubic spline through keys x [M, ...] at key_tau [M] (M >= 2; S'' = 0 at both ends),
    evaluated at tau [Q]: the tridiagonal system for the knots' second derivatives, Thomas algorithm."""
    t = np.asarray(key_tau, np.float64)
    y = np.asarray(x, np.float64).reshape(len(t), -1)
    h = np.diff(t)
    n = len(t)
    M = np.zeros_like(y)
    if n > 2:
        diag = 2.0 * (h[:-1] + h[1:])
        rhs = 6.0 * (np.diff(y[1:], axis=0) / h[1:, None] - np.diff(y[:-1], axis=0) / h[:-1, None])
        for i in range(1, n - 2):  # forward elimination (sub- and super-diagonal: h[i], h[i])
            w = h[i] / diag[i - 1]
            diag[i] -= w * h[i]
            rhs[i] -= w * rhs[i - 1]
        M[n - 2] = rhs[-1] / diag[-1]
        for i in range(n - 4, -1, -1):  # back substitution
            M[i + 1] = (rhs[i] - h[i + 1] * M[i + 2]) / diag[i]
    k, s = intervals(t, tau)
    a, b, hk = 1.0 - s[:, None], s[:, None], h[k][:, None]
    out = a * y[k] + b * y[k + 1] + ((a ** 3 - a) * M[k] + (b ** 3 - b) * M[k + 1]) * hk ** 2 / 6.0
    return out.reshape((len(k),) + np.shape(x)[1:])


def normalize(q):
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def matrices_to_quaternions(R):
    from toho_train.body import matrix_to_quaternion
    return matrix_to_quaternion(R)


def quaternions_to_matrices(q):
    import torch
    from toho_ref.modules import quaternion_to_matrix
    return quaternion_to_matrix(torch.as_tensor(np.asarray(q, np.float64))).numpy()


INTERPOLATORS = {  # method -> (rotations, translations)
    "slerp": (slerp, linear),
    "catmull_rom": (lambda kt, q, t: normalize(catmull_rom(kt, q, t)), catmull_rom),
    "cubic": (lambda kt, q, t: normalize(natural_cubic(kt, q, t)), natural_cubic),
}


def segment_rows(segment):
    """Per segment, (key rows, target rows): the approach's frames; the manipulation's frames with
    the touch frame (the approach's last) in front, as the segment's τ = 0."""
    segment = np.asarray(segment)
    a, m = np.where(segment == 0)[0], np.where(segment == 1)[0]
    return [(0, a), (1, np.concatenate([a[-1:], m]))]


def interpolate_motion(keys, tau, segment, kind):
    """keys: a motion (dict of `rotations` [N, 55, 3, 3] local, `translation` [N, 3],
    `object_rotation` [N, 3, 3], `object_translation` [N, 3], `tau`, `segment`) -> the same
    fields at the frames (tau [Q], segment [Q]), each segment interpolated on its own τ with
    INTERPOLATORS[kind]."""
    rot_fn, pos_fn = INTERPOLATORS[kind]
    key_tau = np.asarray(keys["tau"], np.float64)
    q_body = align_hemisphere(matrices_to_quaternions(keys["rotations"]))
    q_obj = align_hemisphere(matrices_to_quaternions(keys["object_rotation"]))
    tau, segment = np.asarray(tau, np.float64), np.asarray(segment)
    Qn = len(tau)
    out = {"q": np.zeros((Qn, q_body.shape[1], 4)), "translation": np.zeros((Qn, 3)),
           "q_object": np.zeros((Qn, 4)), "object_translation": np.zeros((Qn, 3))}
    for seg, rows in segment_rows(keys["segment"]):
        kt = key_tau[rows].copy()
        if seg == 1:
            kt[0] = 0.0  # the touch frame: τ = 1 of the approach, τ = 0 of the manipulation
        dst = segment == seg
        if not dst.any():
            continue
        out["q"][dst] = rot_fn(kt, q_body[rows], tau[dst])
        out["q_object"][dst] = rot_fn(kt, q_obj[rows], tau[dst])
        out["translation"][dst] = pos_fn(kt, np.asarray(keys["translation"], np.float64)[rows], tau[dst])
        out["object_translation"][dst] = pos_fn(kt, np.asarray(keys["object_translation"], np.float64)[rows], tau[dst])
    return {"rotations": quaternions_to_matrices(out.pop("q")), "translation": out["translation"],
            "object_rotation": quaternions_to_matrices(out.pop("q_object")),
            "object_translation": out["object_translation"]}


# ----------------------------------------------------------------------------------------------
# metrics
# ----------------------------------------------------------------------------------------------

def rotation_angle(Ra, Rb):
    """Geodesic angle (rad) between rotations [..., 3, 3]: |Ra - Rb|_F = 2 sqrt(2) sin(θ / 2)."""
    d = np.linalg.norm(np.asarray(Ra) - np.asarray(Rb), axis=(-2, -1))
    return 2.0 * np.arcsin(np.clip(d / (2.0 * np.sqrt(2.0)), 0.0, 1.0))


def max_pelvis_step(joints):
    p = np.asarray(joints, np.float64)[:, 0, [0, 2]]
    return float(np.linalg.norm(np.diff(p, axis=0), axis=-1).max())


class Row:
    """Figures of one (method, fps), pooled over requests."""

    def __init__(self, method, fps, frames, keys=None, base_fps=None, kind=None):
        self.method, self.fps, self.frames = method, fps, frames
        self.keys, self.base_fps, self.kind = keys, base_fps, kind
        self.err, self.rot, self.obj, self.vs_inr = [], [], [], []
        self.skate, self.gt_skate = [0, 0], [0, 0]
        self.acc, self.gt_acc, self.acc_err = [0.0, 0], [0.0, 0], [0.0, 0]
        self.step, self.gt_step = 0.0, 0.0

    def add(self, m, g, inr=None):
        """m: the method's motion (joints, markers, rotations, object_translation); g: the ground
        truth's at the same frames (also time, fps); inr: toho_inr's joints at the same frames."""
        self.err.append(np.linalg.norm(m["joints"] - g["joints"], axis=-1).astype(np.float32).ravel())
        self.rot.append(rotation_angle(m["rotations"], g["rotations"]).astype(np.float32).ravel())
        self.obj.append(np.linalg.norm(m["object_translation"] - g["object_translation"], axis=-1).ravel())
        if inr is not None:
            self.vs_inr.append(np.linalg.norm(m["joints"] - inr, axis=-1).astype(np.float32).ravel())
        for acc, skate, x in ((self.acc, self.skate, m), (self.gt_acc, self.gt_skate, g)):
            sk, tr, _ = Q.foot_skating(x["markers"], g["fps"])
            skate[0] += sk
            skate[1] += tr
        a = Q.second_derivative(m["joints"], g["time"])
        ag = Q.second_derivative(g["joints"], g["time"])
        for pool, v in ((self.acc, np.linalg.norm(a, axis=-1)), (self.gt_acc, np.linalg.norm(ag, axis=-1)),
                        (self.acc_err, np.linalg.norm(a - ag, axis=-1))):
            pool[0] += float(v.sum())
            pool[1] += v.size
        self.step = max(self.step, max_pelvis_step(m["joints"]))
        self.gt_step = max(self.gt_step, max_pelvis_step(g["joints"]))

    def as_dict(self):
        err, rot = np.concatenate(self.err), np.concatenate(self.rot)
        acc, gt_acc = self.acc[0] / self.acc[1], self.gt_acc[0] / self.gt_acc[1]
        skate, gt_skate = self.skate[0] / self.skate[1], self.gt_skate[0] / self.gt_skate[1]
        d = {"method": self.method, "fps": self.fps, "frames_per_segment": self.frames, "keys": self.keys,
             "base_fps": self.base_fps, "interpolation": self.kind,
             "joint_error_mean_cm": 100 * float(err.mean()), "joint_error_p95_cm": 100 * float(np.percentile(err, 95)),
             "joint_error_max_cm": 100 * float(err.max()),
             "rotation_error_deg": float(np.degrees(rot.mean())),
             "object_error_mean_cm": 100 * float(np.concatenate(self.obj).mean()),
             "foot_skating": skate, "gt_foot_skating": gt_skate, "foot_skating_ratio": skate / max(gt_skate, 0.01),
             "accel": acc, "gt_accel": gt_acc, "accel_ratio": acc / gt_acc, "jitter": acc / gt_acc,
             "accel_error": self.acc_err[0] / self.acc_err[1],
             "max_pelvis_step_cm": 100 * self.step, "gt_max_pelvis_step_cm": 100 * self.gt_step}
        if self.vs_inr:
            v = np.concatenate(self.vs_inr)
            d["to_inr_mean_cm"], d["to_inr_p95_cm"] = 100 * float(v.mean()), 100 * float(np.percentile(v, 95))
            d["to_inr_max_cm"] = 100 * float(v.max())
        return d


# ----------------------------------------------------------------------------------------------
# the run
# ----------------------------------------------------------------------------------------------

TABLE_COLUMNS = (("joint_error_mean_cm", "err cm", ".3f"), ("joint_error_p95_cm", "p95 cm", ".3f"),
                 ("rotation_error_deg", "rot deg", ".2f"), ("accel", "accel", ".2f"), ("accel_ratio", "acc/gt", ".3f"),
                 ("accel_error", "|a-a_gt|", ".2f"), ("foot_skating", "skate", ".3f"),
                 ("gt_foot_skating", "gt skate", ".3f"), ("max_pelvis_step_cm", "pelvis", ".2f"),
                 ("to_inr_mean_cm", "to inr", ".4f"), ("to_inr_p95_cm", "inr p95", ".4f"),
                 ("to_inr_max_cm", "inr max", ".3f"))


def table(rows):
    head = f"{'method':20s} {'fps':>4s} " + " ".join(f"{h:>9s}" for _, h, _ in TABLE_COLUMNS)
    lines = [head]
    for i, r in enumerate(rows):
        if i and r["fps"] != rows[i - 1]["fps"]:
            lines.append("")
        lines.append(f"{r['method']:20s} {r['fps']:4g} " + " ".join(
            f"{format(r[k], spec) if k in r else '-':>9s}" for k, _, spec in TABLE_COLUMNS))
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--toho", help="the toho binary (default: $TOHO_BINARY, else build/toho)")
    ap.add_argument("--model", help="a model file (default: the engine's embedded default model)")
    ap.add_argument("--data", default=os.path.join(REPO_DIR, "train-work", "test.npz"),
                    help="held-out procedural sequences (default train-work/test.npz)")
    ap.add_argument("--body", default=os.path.join(REPO_DIR, "train-work", "body.npz"),
                    help="the body npz (`toho body --npz`; default train-work/body.npz)")
    ap.add_argument("--requests", type=int, default=24, help="held-out requests (default 24, as the gate's figures)")
    ap.add_argument("--rates", default="60,120,240", help="target frame rates (default 60,120,240; 30 is always added)")
    ap.add_argument("--base-rates", default="30,15,10",
                    help="the interpolations' key rates (default 30,15,10): toho{B}_* and gt{B}_* per rate B")
    ap.add_argument("--seed", type=int, default=0, help="latent seed (default 0, as the gate)")
    ap.add_argument("--workdir", help="keep the engine's files here (default: a temporary directory, removed)")
    ap.add_argument("--json", help="write the rows here")
    args = ap.parse_args(argv)
    t_start = time.time()

    import torch
    import evaluate as E
    from bench_inbetween import cpu_model
    from toho_train.body import load_body
    from toho_train.dataset_io import load_sequences
    torch.set_num_threads(min(2, torch.get_num_threads()))

    toho = E.find_toho(args.toho)
    if toho is None:
        print("SKIPPED: no toho binary with `generate` (--toho, $TOHO_BINARY, build/toho)")
        return 77
    rates = sorted({KEY_FPS} | set(parse_rates(args.rates)))
    base_rates = parse_rates(args.base_rates)
    if not base_rates:
        ap.error("--base-rates: at least one rate")
    engine_rates = sorted(set(rates) | set(base_rates))  # one engine run per rate
    specs = method_specs(base_rates)
    methods = [m for m, *_ in specs]
    model = os.path.abspath(args.model) if args.model else None
    body = load_body(args.body, dtype=torch.float64)
    no_soles = torch.zeros(0, dtype=torch.long)
    data = load_sequences(args.data)
    work = args.workdir or tempfile.mkdtemp(prefix="toho-upsample-")
    os.makedirs(work, exist_ok=True)
    report = {"command": " ".join([os.path.relpath(sys.argv[0], REPO_DIR)] + (argv if argv is not None else sys.argv[1:])),
              "cpu": cpu_model(), "toho": toho, "model": model or "embedded default", "data": args.data,
              "data_source": str(data["source"]), "body": args.body, "seed": args.seed, "base_rates": base_rates,
              "segment_seconds": E.GATE_SECONDS, "methods": methods, "notes": []}
    try:
        held, skipped = E.gate_heldout_requests(data, args.requests, E.model_tasks(toho, model), args.seed, work)
        report["notes"] += skipped
        lines = [{}] + [d for _, _, d in held]  # line 0: the default request, so each keeps the gate's stream
        runs, engine_seconds = {}, {}
        for fps in engine_rates:
            exports, _, seconds, errors = E.gate_generate(toho, model, lines, work, f"fps{fps:g}", ["--fps", f"{fps:g}"])
            runs[fps], engine_seconds[f"{fps:g}"] = exports[1:], seconds
            report["notes"] += [f"{fps:g} fps: {e}" for e in errors]
            print(f"toho generate --fps {fps:g}: {len(lines)} requests, {seconds:.1f} s", flush=True)
        report["engine_seconds"] = engine_seconds
        gt = E.GateGroundTruth(body, args.body, toho, data, no_soles, print)

        def posed(x, betas):
            joints, markers, _ = E.posed_points(body, betas, x["rotations"], x["translation"], no_soles)
            return dict(x, joints=joints, markers=markers)

        def frames_per_segment(e):
            return int((e["segment"] == 0).sum())

        def ground_truth(s, e):
            g = gt.sequence(s, frames_per_segment(e))
            if g["source"].startswith("data set") or np.abs(g["tau"] - e["tau"]).max() > 1e-6:
                raise RuntimeError(f"sequence {s}: no procedural ground truth at the export's τ ({g['source']})")
            return g

        def end_frames(e):  # the first frame, the touch frame and the last: τ = 0 and 1 of each segment
            return [0, frames_per_segment(e) - 1, len(e["segment"]) - 1]

        t_metrics = time.time()
        rows = {}
        max_fk_diff = endpoint_spread = 0.0
        frames = {}
        done = 0
        for i, (s, seq, _) in enumerate(held):
            if any(runs[f][i] is None for f in engine_rates):
                report["notes"].append(f"sequence {s}: a run wrote no output; left out")
                continue
            ref = runs[KEY_FPS][i] if KEY_FPS in runs else runs[engine_rates[0]][i]
            for f in engine_rates:
                e = runs[f][i]
                frames[f"{f:g}"] = frames_per_segment(e)
                endpoint_spread = max(endpoint_spread, float(np.abs(e["joints"][end_frames(e)] - ref["joints"][end_frames(ref)]).max()))
            keys = {}
            for b in base_rates:
                keys[("toho", b)] = runs[b][i]
                keys[("gt", b)] = ground_truth(s, runs[b][i])
            for fps in rates:
                e = runs[fps][i]
                g = ground_truth(s, e)
                inr = posed(e, e["betas"])
                max_fk_diff = max(max_fk_diff, float(np.abs(inr["joints"] - e["joints"]).max()))
                for name, src, b, kind in specs:
                    m = inr if src is None else posed(interpolate_motion(keys[(src, b)], e["tau"], e["segment"], kind), e["betas"])
                    row = rows.setdefault((name, fps), Row(name, fps, frames_per_segment(e), src, b, kind))
                    row.add(m, g, inr["joints"] if src == "toho" else None)
            done += 1
        report["requests"] = done
        report["rates"] = rates
        report["frames_per_segment"] = frames
        report["fk_vs_export_joints_max_m"] = max_fk_diff
        report["inr_endpoint_spread_m"] = endpoint_spread
        report["rows"] = [rows[(m, f)].as_dict() for f in rates for m in methods if (m, f) in rows]
        report["metrics_seconds"] = time.time() - t_metrics
        report["seconds"] = time.time() - t_start
    finally:
        if not args.workdir:
            shutil.rmtree(work, ignore_errors=True)
    print(f"upsampling quality: {done} held-out requests of {args.data}, target rates {', '.join(f'{f:g}' for f in rates)} "
          f"fps, base rates {', '.join(f'{b:g}' for b in base_rates)} fps, {report['cpu']}")
    print(table(report["rows"]))
    print("err: world joints vs ground truth (mean, p95); rot: local rotations' geodesic error; accel: mean |d2x/dt2| "
          "of the joints (m/s2), acc/gt = jitter; skate: quality.foot_skating; pelvis: largest xz step (cm); "
          "to inr, inr p95, inr max: toho{B}_* rows' joint distance to toho_inr at the same frames (cm)")
    print(f"INR at the segments' end frames, largest joint difference between the runs: {endpoint_spread:.2e} m; "
          f"FK vs the export's joints: {max_fk_diff:.2e} m")
    for n in report["notes"]:
        print(f"note: {n}")
    print(f"wall time {report['seconds']:.1f} s (engine {sum(engine_seconds.values()):.1f} s, metrics "
          f"{report['metrics_seconds']:.1f} s)")
    if args.json:
        E.write_json(args.json, report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
