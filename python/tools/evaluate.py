#!/usr/bin/env python3
"""Held-out evaluation of a toho-weights model, and the engine checked against PyTorch.

    /usr/bin/python3 python/tools/evaluate.py --model M.safetensors --body body.npz --data test.npz \\
        [--toho build/toho] [--requests 16] [--vulkan] [--json out.json]

1. Parity: a few requests (held-out start states and objects, plus a built-in object with uneven
   tau schedules) through `toho generate --backend cpu` (and `vulkan` with --vulkan) and through
   toho_train.pipeline (PyTorch); max abs differences of joints, rotations, translations and
   the object's motion.
2. Held-out metrics (docs/TRAINING.md, "Evaluation"): the inbetweener's marker ADE given the
   ground-truth keyframes, the full pipeline's marker ADE and keyframe errors, the foot-skating
   ratio (generated and ground truth) and the hand-object distance through the manipulation.

--make-dev-data writes a small random (but valid) data set to --data first, for development.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
PYTHON_DIR = os.path.dirname(HERE)
REPO_DIR = os.path.dirname(PYTHON_DIR)
if PYTHON_DIR not in sys.path:
    sys.path.insert(0, PYTHON_DIR)

try:
    import numpy as np
    import torch
except ImportError as e:  # pragma: no cover
    print(f"SKIPPED: {e}")
    sys.exit(77)

from toho_ref.modules import Model  # noqa: E402
from toho_train import pipeline as pl  # noqa: E402
from toho_train.body import Body, axis_angle_to_matrix, load_body, marker_positions  # noqa: E402
from toho_train.dataset_io import load_sequences, object_points, write_sequences  # noqa: E402

FOOT_HEIGHT_M = 0.05        # a foot marker this close to the ground counts as on it
FOOT_STEP_M_AT_30 = 0.0025  # horizontal motion per frame at 30 fps above which it skates
MARKERS_HAND = slice(0, 6)
MARKERS_FOOT = slice(6, 14)

DEFINITIONS = {
    "inbetween_ade_cm": "the inbetweener given the ground-truth keyframes of each held-out segment (approach "
                        "[0, touch], manipulation [touch, last]) in the segment frame and tau = the data's frames "
                        "(uniform); mean over all frames of the segment (endpoints included) and the 14 markers of "
                        "the L2 distance to the ground-truth markers, cm",
    "pipeline_ade_cm": "the full pipeline (object sampler, goal net, inbetweener, object motion) on the held-out "
                       "request (start state, object and initial pose, task, betas of the sequence; seed --seed, "
                       "stream = request index), tau = the data's frames, so frame n is compared with ground-truth "
                       "frame n; mean over frames and the 14 markers, cm; keyframe errors: the same at the touch "
                       "frame and the last frame",
    "foot_skating_ratio": "fraction of frame transitions n-1 -> n (n >= 1) in which at least one foot marker "
                          "(markers 6..13) is within 5 cm of the ground (y - ground < 0.05 m at both frames) and moves "
                          "more than 2.5 mm horizontally (xz), the threshold scaled by 30 / fps (7.5 cm/s); pooled "
                          "over requests",
    "hand_object_cm": "per manipulation frame (the touch frame to the last), the distance from the right palm marker "
                      "to the nearest object surface point (the object's 2048 points moved by the object pose of "
                      "that frame), and the mean over the 5 fingertip markers of the same; mean and max over frames "
                      "pooled over requests; 'touch' is the touch frame alone (the approach's end)",
}


# ----------------------------------------------------------------------------------------------
# inputs
# ----------------------------------------------------------------------------------------------

def find_toho(explicit=None):
    """--toho, else $TOHO_BINARY, else build/toho: the first that has `generate --requests`."""
    candidates = [explicit] if explicit else [os.environ.get("TOHO_BINARY"), os.path.join(REPO_DIR, "build", "toho")]
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            r = subprocess.run([c, "generate", "--help"], capture_output=True, text=True, timeout=60)
            if r.returncode == 0 and "--requests" in r.stdout + r.stderr:
                return os.path.abspath(c)
    return None


def sequence(data, s):
    a, n = int(data["seq_start"][s]), int(data["seq_frames"][s])
    sl = slice(a, a + n)
    return {
        "index": s, "frames": n, "touch": int(data["touch_frame"][s]),
        "task": str(data["tasks"][int(data["task"][s])]), "object": int(data["object"][s]),
        "object_name": str(data["objects"][int(data["object"][s])]),
        "points": np.asarray(data["object_points"][int(data["object"][s])], np.float32),
        "betas": np.asarray(data["betas"][s], np.float32),
        "poses": np.asarray(data["poses"][sl], np.float32), "trans": np.asarray(data["trans"][sl], np.float32),
        "object_transl": np.asarray(data["object_transl"][sl], np.float32),
        "object_orient": np.asarray(data["object_orient"][sl], np.float32),
    }


def sequence_request(seq, fps, seed, stream) -> pl.Request:
    """The held-out request of a sequence: its first state, object and task; tau = its frames."""
    R0 = axis_angle_to_matrix(torch.as_tensor(seq["poses"][0].reshape(55, 3), dtype=torch.float64)).numpy()
    start6 = R0[:, :2, :].reshape(55, 6).astype(np.float32)
    aa = seq["object_orient"][0]
    k, n = seq["touch"], seq["frames"]
    return pl.Request(task=seq["task"], points=seq["points"], object_rotation=pl.rotation_from_axis_angle(aa),
                      object_axis_angle=aa, object_translation=seq["object_transl"][0], betas=seq["betas"],
                      start_pose_6d=start6, start_translation=seq["trans"][0], seed=seed, stream=stream,
                      tau_approach=pl.tau_uniform(k + 1), tau_manipulation=pl.tau_uniform(n - k), fps=fps)


def gt_markers(body: Body, seq) -> np.ndarray:
    R = axis_angle_to_matrix(torch.as_tensor(seq["poses"].reshape(-1, 55, 3), dtype=torch.float64))
    b = torch.as_tensor(seq["betas"], dtype=torch.float64)[None].expand(R.shape[0], -1)
    return marker_positions(body, b, R, torch.as_tensor(seq["trans"], dtype=torch.float64)).numpy()


def object_poses_gt(seq):
    R = axis_angle_to_matrix(torch.as_tensor(seq["object_orient"], dtype=torch.float64)).numpy()
    return R, seq["object_transl"].astype(np.float64)


# ----------------------------------------------------------------------------------------------
# metrics
# ----------------------------------------------------------------------------------------------

def foot_skating(markers: np.ndarray, fps: float, ground: float = 0.0):
    """markers [N, 14, 3] -> (skating transitions, transitions, mean lowest foot height m)."""
    feet = markers[:, MARKERS_FOOT]
    h = feet[..., 1] - ground
    low = (h[1:] < FOOT_HEIGHT_M) & (h[:-1] < FOOT_HEIGHT_M)
    step = np.linalg.norm(feet[1:, :, [0, 2]] - feet[:-1, :, [0, 2]], axis=-1)
    skate = low & (step > FOOT_STEP_M_AT_30 * 30.0 / fps)
    return int(skate.any(axis=1).sum()), int(len(feet) - 1), float(h.min(axis=1).mean())


def hand_object_distances(markers: np.ndarray, obj_R: np.ndarray, obj_t: np.ndarray, points: np.ndarray):
    """markers [N, 14, 3], object poses [N, 3, 3], [N, 3], points [P, 3] -> (palm [N], mean fingertip [N]), m."""
    pts = torch.as_tensor(points, dtype=torch.float64)
    world = pts[None] @ torch.as_tensor(obj_R).transpose(-1, -2) + torch.as_tensor(obj_t)[:, None]
    d = torch.cdist(torch.as_tensor(markers[:, MARKERS_HAND], dtype=torch.float64), world).min(-1).values  # [N, 6]
    return d[:, 0].numpy(), d[:, 1:].mean(-1).numpy()


class Pool:
    def __init__(self):
        self.values = []

    def add(self, v):
        self.values.extend(np.asarray(v, np.float64).reshape(-1).tolist())

    def summary(self, scale=100.0):
        if not self.values:
            return {"mean": None, "max": None, "n": 0}
        v = np.asarray(self.values) * scale
        return {"mean": float(v.mean()), "max": float(v.max()), "n": int(v.size)}


@torch.no_grad()
def inbetween_ade(P: pl.Pipeline, data, seq_ids, log):
    """The inbetweener on the ground-truth keyframes of every segment -> ADE per segment kind, cm."""
    body = P.body
    per = {"approach": [0.0, 0], "manipulation": [0.0, 0]}
    for s in seq_ids:
        seq = sequence(data, s)
        gm = gt_markers(body, seq)
        R_gt = axis_angle_to_matrix(torch.as_tensor(seq["poses"].reshape(-1, 55, 3), dtype=torch.float64))
        t_gt = torch.as_tensor(seq["trans"], dtype=torch.float64)
        betas = torch.as_tensor(seq["betas"], dtype=torch.float64)[None]
        pelvis = pl.shaped_pelvis(body, betas)
        k, n = seq["touch"], seq["frames"]
        for name, a, b in (("approach", 0, k), ("manipulation", k, n - 1)):
            tau = torch.as_tensor(pl.tau_uniform(b - a + 1), dtype=torch.float64)[None]
            R, t, _ = P.inbetween_segment(R_gt[a:a + 1], t_gt[a:a + 1], R_gt[b:b + 1], t_gt[b:b + 1], tau, pelvis)
            m = marker_positions(body, betas.expand(b - a + 1, -1), R[0], t[0]).numpy()
            err = np.linalg.norm(m - gm[a:b + 1], axis=-1)
            per[name][0] += float(err.sum())
            per[name][1] += err.size
    out = {k: (100.0 * v[0] / v[1] if v[1] else None) for k, v in per.items()}
    tot = per["approach"][1] + per["manipulation"][1]
    out["all"] = 100.0 * (per["approach"][0] + per["manipulation"][0]) / tot if tot else None
    out["segments"] = 2 * len(seq_ids)
    return out


@torch.no_grad()
def pipeline_metrics(P: pl.Pipeline, body: Body, data, seq_ids, seed, fps, ground, log):
    tasks = P.manifest.tasks
    ade, key_touch, key_last = [0.0, 0], Pool(), Pool()
    skate = {"generated": [0, 0], "ground_truth": [0, 0]}
    low = {"generated": Pool(), "ground_truth": Pool()}
    ho = {w: {"palm": Pool(), "fingertips": Pool(), "touch_palm": Pool(), "touch_fingertips": Pool()}
          for w in ("generated", "ground_truth")}
    done, skipped = 0, []
    for stream, s in enumerate(seq_ids):
        seq = sequence(data, s)
        if seq["task"] not in tasks:
            skipped.append(f"sequence {s}: task {seq['task']!r} is not one of the model's tasks")
            continue
        q = sequence_request(seq, fps, seed, stream)
        out = P.generate(q)
        gm = gt_markers(body, seq)
        gen = out["markers"]
        if gen.shape != gm.shape:
            raise AssertionError(f"sequence {s}: {gen.shape[0]} generated frames for {gm.shape[0]} ground-truth ones")
        err = np.linalg.norm(gen - gm, axis=-1)  # [N, 14]
        ade[0] += float(err.sum())
        ade[1] += err.size
        k = seq["touch"]
        key_touch.add(err[k].mean())
        key_last.add(err[-1].mean())
        for who, markers in (("generated", gen), ("ground_truth", gm)):
            sk, tr, lo = foot_skating(markers, fps, ground)
            skate[who][0] += sk
            skate[who][1] += tr
            low[who].add(lo)
        Rg, tg = object_poses_gt(seq)
        for who, markers, R_o, t_o in (("generated", gen, out["object_rotation"], out["object_translation"]),
                                       ("ground_truth", gm, Rg, tg)):
            palm, tips = hand_object_distances(markers[k:], R_o[k:], t_o[k:], seq["points"])
            ho[who]["palm"].add(palm)
            ho[who]["fingertips"].add(tips)
            ho[who]["touch_palm"].add(palm[0])
            ho[who]["touch_fingertips"].add(tips[0])
        done += 1
    return {
        "requests": done, "skipped": skipped,
        "pipeline_ade_cm": 100.0 * ade[0] / ade[1] if ade[1] else None,
        "keyframe_touch_cm": key_touch.summary()["mean"], "keyframe_last_cm": key_last.summary()["mean"],
        "foot_skating_ratio": {w: (v[0] / v[1] if v[1] else None) for w, v in skate.items()},
        "foot_lowest_height_cm": {w: v.summary()["mean"] for w, v in low.items()},
        "hand_object_cm": {w: {k: v.summary() for k, v in d.items()} for w, d in ho.items()},
    }


# ----------------------------------------------------------------------------------------------
# the engine
# ----------------------------------------------------------------------------------------------

def run_engine(toho, model_path, requests, workdir, backend, engine_body=None, timeout=1800):
    """Writes the requests file, runs `toho generate`, returns the exports (in request order)."""
    os.makedirs(workdir, exist_ok=True)
    path = os.path.join(workdir, "requests.jsonl")
    with open(path, "w") as f:
        for i, q in enumerate(requests):
            f.write(pl.engine_request_line(q, workdir, f"request_{i}") + "\n")
    out = os.path.join(workdir, f"out_{backend}")
    cmd = [toho, "generate", "--model", model_path, "--requests", path, "--backend", backend, "--format", "npz,json",
           "--out", out, "--force", "--quiet"]
    if engine_body:
        cmd += ["--body", engine_body]
    start = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()}")
    exports = [pl.read_engine_export(os.path.join(out, f"request_{i}.json"), os.path.join(out, f"request_{i}.npz"))
               for i in range(len(requests))]
    return exports, time.time() - start


def parity_requests(P: pl.Pipeline, data, seq_ids, toho, workdir, fps, seed, count):
    """`count` held-out requests (their objects as point clouds) and one built-in object with
    uneven tau schedules, a shape and a turned start pose."""
    reqs = []
    for stream, s in enumerate(seq_ids[:count]):
        seq = sequence(data, s)
        if seq["task"] in P.manifest.tasks:
            q = sequence_request(seq, fps, seed, len(reqs))
            reqs.append(q)
    rs = np.random.RandomState(5)
    aa = (0.25 * rs.randn(55, 3)).astype(np.float32)
    aa[0] = [0.1, 2.5, -0.05]
    R = axis_angle_to_matrix(torch.as_tensor(aa, dtype=torch.float64)).numpy()
    obj_aa = np.array([0.2, -0.7, 0.1], np.float32)
    reqs.append(pl.Request(task=P.manifest.tasks[-1], points=object_points(toho, "mug"), object_name="mug",
                           object_rotation=pl.rotation_from_axis_angle(obj_aa), object_axis_angle=obj_aa,
                           object_translation=np.array([-0.3, 0.95, 0.6], np.float32),
                           betas=np.array([0.8, -0.4, 0.2, 0, 0, 0.1, 0, 0, 0, 0], np.float32),
                           start_pose_6d=R[:, :2].reshape(55, 6).astype(np.float32),
                           start_translation=np.array([0.4, 0.01, -0.7], np.float32), seed=seed + 17,
                           stream=len(reqs), tau_approach=pl.parse_tau_spec("dense-start:20:1.1"),
                           tau_manipulation=pl.parse_tau_spec("list:0.1,0.3,0.35,0.9,1"), fps=fps))
    return reqs


NEAR_PI = 3.1  # the engine's axis_angle_from_rotation switches method above this angle


def parity(P: pl.Pipeline, body, requests, exports):
    rows = []
    for q, e in zip(requests, exports):
        ours = P.generate(q)
        d = pl.compare_motions(ours, e, body, q.betas)
        angle = np.arccos(np.clip((np.trace(ours["rotations"], axis1=-2, axis2=-1) - 1) / 2, -1, 1))
        ok = angle < NEAR_PI
        diff = np.abs(ours["rotations"] - e["rotations"]).max(axis=(-1, -2))
        d["rotations_below_3.1rad"] = float(diff[ok].max()) if ok.any() else 0.0
        d["rotations_near_pi_count"] = int((~ok).sum())
        d["rotations_near_pi_max"] = float(diff[~ok].max()) if (~ok).any() else 0.0
        d["z_object_head"] = [float(v) for v in ours["z_object"][:2]]
        rows.append(d)
    keys = [k for k in rows[0] if isinstance(rows[0][k], float)]
    return {"requests": rows, "max": {k: max(r[k] for r in rows if k in r) for k in keys}}


# ----------------------------------------------------------------------------------------------
# a development data set
# ----------------------------------------------------------------------------------------------

def make_dev_data(path, body: Body, tasks, object_points, object_names, sequences=6, seed=0, fps=30.0):
    """Random but valid sequences (docs/TRAINING.md): a short walk with wobbling joints, the object
    static until the touch frame, then carried by the right palm. Ground at y = 0."""
    rs = np.random.RandomState(seed)
    zero = torch.zeros(1, 55, 3, 3, dtype=torch.float64) + torch.eye(3, dtype=torch.float64)
    poses, trans, ot, oo, contacts, starts, frames, touches, task_ids, objs, betas_all = ([] for _ in range(11))
    first = 0
    for s in range(sequences):
        n = int(rs.randint(30, 60))
        k = int(rs.randint(n // 3, 2 * n // 3))
        betas = (0.5 * rs.randn(10)).astype(np.float32)
        b = torch.as_tensor(betas, dtype=torch.float64)[None]
        rest = marker_positions(body, b, zero, torch.zeros(1, 3, dtype=torch.float64))[0].numpy()
        floor = float(rest[MARKERS_FOOT, 1].min())
        u = np.linspace(0.0, 1.0, n)[:, None]
        base, amp, ph = 0.15 * rs.randn(55, 3), 0.1 * rs.randn(55, 3), rs.uniform(0, 2 * np.pi, (55, 3))
        aa = base[None] + amp[None] * np.sin(2 * np.pi * u[..., None] + ph[None])
        yaw = rs.uniform(-np.pi, np.pi)
        aa[:, 0] = [0.0, yaw, 0.0]
        heading = np.array([np.sin(yaw), 0.0, np.cos(yaw)])
        t0 = np.array([rs.uniform(-1, 1), -floor, rs.uniform(-1, 1)])
        walk = np.minimum(u, k / (n - 1)) * 0.8
        tr = t0[None] + walk * heading[None]
        R = axis_angle_to_matrix(torch.as_tensor(aa.reshape(n, 55, 3)))
        m = marker_positions(body, b.expand(n, -1), R, torch.as_tensor(tr)).numpy()
        o_rot = np.array([0.0, rs.uniform(-np.pi, np.pi), 0.0])
        obj_t = np.repeat(m[k, 0][None] + [0.0, 0.0, 0.03], n, 0)
        obj_t[k:] = m[k:, 0] + [0.0, 0.0, 0.03]
        poses.append(aa.reshape(n, 165))
        trans.append(tr)
        ot.append(obj_t)
        oo.append(np.repeat(o_rot[None], n, 0))
        contacts.append((m[:, MARKERS_FOOT, 1] < 0.02).astype(np.uint8))
        starts.append(first)
        frames.append(n)
        touches.append(k)
        task_ids.append(s % len(tasks))
        objs.append(s % len(object_points))
        betas_all.append(betas)
        first += n
    f32 = lambda x: np.concatenate(x).astype(np.float32)
    arrays = dict(
        format=np.asarray("toho-sequences"), version=np.asarray(1, np.int64),
        source=np.asarray(f"evaluate.py --make-dev-data (random, seed {seed})"), fps=np.asarray(fps, np.float64),
        tasks=np.asarray(list(tasks)), objects=np.asarray(list(object_names)),
        object_points=np.stack(object_points).astype(np.float32),
        seq_start=np.asarray(starts, np.int64), seq_frames=np.asarray(frames, np.int64),
        touch_frame=np.asarray(touches, np.int64), task=np.asarray(task_ids, np.int64),
        object=np.asarray(objs, np.int64), betas=np.stack(betas_all).astype(np.float32),
        poses=f32(poses), trans=f32(trans), object_transl=f32(ot), object_orient=f32(oo),
        contacts=np.concatenate(contacts).astype(np.uint8))
    write_sequences(path, arrays)


# ----------------------------------------------------------------------------------------------
# main
# ----------------------------------------------------------------------------------------------

def fmt(v, spec=".3g"):
    return "-" if v is None else format(v, spec)


def print_report(r):
    print(f"model {r['model']}  data {r['data']} ({r['sequences']} sequences, {r['fps']:g} fps)")
    for backend, p in r.get("parity", {}).items():
        mx = p["max"]
        print(f"parity {backend} ({len(p['requests'])} requests, {p['seconds']:.1f} s): max |diff| joints "
              f"{fmt(mx['joints_m'])} m, transl {fmt(mx['translation_m'])} m, rotations {fmt(mx['rotations_below_3.1rad'])}"
              f" (angles < 3.1 rad; {fmt(mx['rotations_near_pi_max'])} near pi), object R {fmt(mx['object_rotation'])},"
              f" object t {fmt(mx['object_translation_m'])} m, final object t {fmt(mx['final_object_translation_m'])} m"
              + (f", contacts {fmt(mx['contacts'])}" if "contacts" in mx else ""))
    a = r["inbetween_ade_cm"]
    print(f"inbetweener marker ADE (GT keyframes, {a['segments']} segments): approach {fmt(a['approach'], '.2f')} cm, "
          f"manipulation {fmt(a['manipulation'], '.2f')} cm, all {fmt(a['all'], '.2f')} cm")
    p = r["pipeline"]
    print(f"full pipeline ({p['requests']} requests): marker ADE {fmt(p['pipeline_ade_cm'], '.2f')} cm; keyframe error "
          f"touch {fmt(p['keyframe_touch_cm'], '.2f')} cm, last {fmt(p['keyframe_last_cm'], '.2f')} cm")
    print(f"{'':36s}{'generated':>14s}{'ground truth':>16s}")
    fs, lo = p["foot_skating_ratio"], p["foot_lowest_height_cm"]
    print(f"{'foot skating ratio':36s}{fmt(fs['generated'], '14.3f')}{fmt(fs['ground_truth'], '16.3f')}")
    print(f"{'lowest foot height cm (mean)':36s}{fmt(lo['generated'], '14.2f')}{fmt(lo['ground_truth'], '16.2f')}")
    ho = p["hand_object_cm"]
    for key, label in (("palm", "palm-object"), ("fingertips", "fingertips-object"), ("touch_palm", "touch: palm"),
                       ("touch_fingertips", "touch: fingertips")):
        g, t = ho["generated"][key], ho["ground_truth"][key]
        print(f"{label + ' cm, mean / max':36s}{fmt(g['mean'], '.2f') + ' / ' + fmt(g['max'], '.2f'):>14s}"
              f"{fmt(t['mean'], '.2f') + ' / ' + fmt(t['max'], '.2f'):>16s}")
    for s in p["skipped"]:
        print(f"skipped: {s}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", required=True)
    ap.add_argument("--body", required=True, help="the body npz (`toho body --npz`)")
    ap.add_argument("--data", required=True, help="held-out sequence data set (docs/TRAINING.md)")
    ap.add_argument("--toho", help="the toho binary (default: $TOHO_BINARY, else build/toho)")
    ap.add_argument("--requests", type=int, default=16, help="held-out requests for the full pipeline (default 16)")
    ap.add_argument("--parity", type=int, default=2,
                    help="held-out requests for the engine check, plus one built-in object (default 2; 0: none)")
    ap.add_argument("--no-engine", action="store_true", help="skip the engine check")
    ap.add_argument("--vulkan", action="store_true", help="also check `--backend vulkan` (lavapipe is slow)")
    ap.add_argument("--engine-body", help="--body for `toho generate` (a SMPL-X npz; default the procedural body)")
    ap.add_argument("--max-sequences", type=int, default=0, help="sequences for the inbetweener ADE (default all)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ground", type=float, default=0.0, help="ground height for foot skating (default 0)")
    ap.add_argument("--make-dev-data", action="store_true", help="first write a small random data set to --data")
    ap.add_argument("--json", help="write every figure here")
    ap.add_argument("--keep", help="keep the engine's files in this directory")
    args = ap.parse_args(argv)
    torch.set_num_threads(min(2, torch.get_num_threads()))

    body = load_body(args.body, dtype=torch.float64)
    model = Model.load(args.model)
    P = pl.Pipeline(model, body)
    toho = None if args.no_engine else find_toho(args.toho)
    if args.make_dev_data:
        if os.path.exists(args.data):
            with np.load(args.data, allow_pickle=False) as d:
                if "source" not in d or "--make-dev-data" not in str(d["source"]):
                    sys.exit(f"evaluate: {args.data} exists and is not a --make-dev-data file; not overwriting it")
        names = ["mug", "bottle", "box"]
        if toho:
            pts = [object_points(toho, n) for n in names]
        else:
            rs = np.random.RandomState(1)
            pts = [(0.04 * rs.randn(2048, 3)).astype(np.float32) for _ in names]
        make_dev_data(args.data, body, model.manifest.tasks, pts, [n + "@1.00" for n in names], seed=args.seed)
        print(f"wrote a development data set to {args.data}")

    data = load_sequences(args.data)
    fps = float(data["fps"])
    S = len(data["seq_start"])
    ids = np.arange(S) if args.max_sequences <= 0 else np.unique(
        np.round(np.linspace(0, S - 1, min(S, args.max_sequences))).astype(int))
    req_ids = [int(i) for i in np.unique(np.round(np.linspace(0, S - 1, min(S, args.requests))).astype(int))]
    report = {"model": args.model, "body": args.body, "data": args.data, "sequences": S, "fps": fps,
              "seed": args.seed, "definitions": DEFINITIONS, "parity": {}}
    if str(body.name) != "procedural" and not args.engine_body:
        print(f"note: the body is '{body.name}'; the engine check uses the procedural body unless --engine-body is given")

    if not args.no_engine:
        if toho is None:
            print("note: no toho binary with `generate` found (--toho, $TOHO_BINARY, build/toho): "
                  "engine check skipped")
        else:
            work = args.keep or tempfile.mkdtemp(prefix="toho-eval-")
            try:
                reqs = parity_requests(P, data, req_ids, toho, work, fps, args.seed, args.parity)
                for backend in ["cpu"] + (["vulkan"] if args.vulkan else []):
                    exports, seconds = run_engine(toho, args.model, reqs, work, backend, args.engine_body)
                    with torch.no_grad():
                        report["parity"][backend] = parity(P, body, reqs, exports)
                    report["parity"][backend]["seconds"] = seconds
            finally:
                if not args.keep:
                    shutil.rmtree(work, ignore_errors=True)

    t0 = time.time()
    report["inbetween_ade_cm"] = inbetween_ade(P, data, [int(i) for i in ids], print)
    report["pipeline"] = pipeline_metrics(P, body, data, req_ids, args.seed, fps, args.ground, print)
    report["seconds"] = time.time() - t0
    print_report(report)
    if args.json:
        tmp = args.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(report, f, indent=1)
        os.replace(tmp, args.json)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
