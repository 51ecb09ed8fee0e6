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

3. --gate: the motion quality gate (docs/TRAINING.md, "Quality gate"): off-grid smoothness at 15,
   30, 60 and 120 fps and at random tau, contact, feet and the acceptance scenarios, through
   `toho generate --backend cpu`; one row per check, exit 1 when a row fails:

    /usr/bin/python3 python/tools/evaluate.py --gate --body body.npz --data heldout.npz \\
        [--model M.safetensors] [--gate-requests 6] [--json gate.json]

--make-dev-data writes a small random (but valid) data set to --data first, for development.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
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
from toho_train import quality as Q  # noqa: E402
from toho_train.body import (Body, axis_angle_to_matrix, forward_kinematics, load_body, marker_positions,  # noqa: E402
                             vertex_positions)
from toho_train.dataset_io import load_sequences, object_npz, object_points, write_sequences  # noqa: E402
from toho_train.quality import FOOT_HEIGHT_M, FOOT_STEP_M_AT_30, MARKERS_FOOT, MARKERS_HAND  # noqa: E402,F401
from toho_train.quality import foot_skating  # noqa: E402,F401  (the metric lives in toho_train.quality)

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
    """Writes the requests file, runs `toho generate --refine off` (the networks' motion, which the
    PyTorch pipeline reproduces; stage 5 is C++ only), returns the exports (in request order)."""
    os.makedirs(workdir, exist_ok=True)
    path = os.path.join(workdir, "requests.jsonl")
    with open(path, "w") as f:
        for i, q in enumerate(requests):
            f.write(pl.engine_request_line(q, workdir, f"request_{i}") + "\n")
    out = os.path.join(workdir, f"out_{backend}")
    cmd = [toho, "generate", "--model", model_path, "--requests", path, "--backend", backend, "--format", "npz,json",
           "--out", out, "--force", "--quiet", "--refine", "off"]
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
# the quality gate (--gate): docs/TRAINING.md, "Quality gate"; metrics and thresholds in
# toho_train.quality
# ----------------------------------------------------------------------------------------------

GATE_FPS = (15.0, 30.0, 60.0, 120.0)   # the uniform schedules: `toho generate --fps F`, 3.15 s segments
GATE_SECONDS = 3.15                    # each segment, as `toho generate`'s default
RANDOM_TAU_FRAMES = 96                 # per segment of the random-tau schedule (as many as 30 fps gives)
TAU_KEYS = ("approach_tau", "manipulation_tau", "fps", "approach_duration", "manipulation_duration")
FOOT_JOINTS = (7, 8, 10, 11)           # ankles and feet: vertices mostly bound to them are foot vertices
SOLE_BAND_M = 0.02                     # ... and those this close to the rest sole are the sole
SOLE_VERTICES = 200                    # at most this many, evenly spread over the index range
SCENARIO_TABLE_M, SCENARIO_SHELF_M = 0.87, 1.5

GATE_DEFINITIONS = {
    "requests": "A: the default request (`toho generate` with no options: a requests line {}, stream 0) and the "
                "held-out requests (sequence_request of --gate-requests sequences of --data, evenly spaced; their "
                "objects as point clouds), each through `toho generate --backend cpu` at 15, 30, 60 and 120 fps "
                "(`--fps F`, 3.15 s segments, the engine's frame counts), at a random tau per segment "
                f"({RANDOM_TAU_FRAMES} values, stratified: (i + U(-0.4, 0.4)) / {RANDOM_TAU_FRAMES - 1}, 0 and 1 "
                "included, `list:` specs, 3.15 s segments) and at uniform:64 per segment (the native grid). One "
                "requests file per schedule, the requests in the same order, so each keeps its latent stream.",
    "ground_truth": "held-out: the procedural generator's own sequence (toho_train.procedural.dataset.build_sequence, "
                    "the data set's seed and index) built with as many frames per segment as the schedule has (the "
                    "same tau; the random schedule: 96 uniform frames), checked to be the data set's scene (betas, "
                    "object start); without the generator (another data set): the data set's own frames. Default "
                    "request: the procedural scene of the same request (the mug at the same place, lift, beta 0, "
                    "mid-range stance and gait parameters) built the same way; without it, the held-out ground "
                    "truth pooled. Pelvis path of the default request: the straight walk, i.e. the horizontal "
                    "distance from the first to the touch frame's generated pelvis.",
    "accel": "mean over interior frames and the 55 joints of |d2x/dt2|, the three-point second difference over "
             "the frames' times (uneven for the random tau); both segments as one motion; row value: generated / "
             "ground truth (held-out: pooled over the requests' frames)",
    "native": "per frame and joint, the distance from the position to the uniform Catmull-Rom curve (in tau, per "
              "segment; parabolic end points) through the same request at uniform:64; per joint its max over the "
              "frames, minus the same max for the ground truth at the same tau against its own 64-frame version "
              "(what a 64-frame grid cannot represent of that motion); row value: the largest such excess over "
              "joints (and requests), cm",
    "path": "sum of the horizontal pelvis displacements over the approach frames (touch frame included); row "
            "value: |generated - ground truth| / ground truth (the worst request); a row also passes when the "
            "absolute error is within path_floor_cm",
    "palm_touch": "the palm marker's distance to the object's surface (the built-in mesh of the object, "
                  "`toho object NAME --scale S --npz`, exact point-triangle distance) at the touch frame (the "
                  "approach's last), 30 fps run",
    "penetration": "per manipulation frame (touch frame included) of the 30 fps runs, the 6 right-hand markers in "
                   "the object's frame of that frame; depth = -signed distance to the mesh when inside (generalized "
                   "winding number > 1/2), else 0; mean over frames and markers (max reported)",
    "foot_skating": "evaluate.py's foot-skating ratio, pooled over the held-out requests at 15/30/60/120 fps; the "
                    "ground truth the same over its sequences at the same frame counts; row value: generated / "
                    "ground truth (the latter floored at 0.01)",
    "lowest_foot": f"lowest point over all frames of every run of the 8 foot markers and up to {SOLE_VERTICES} sole "
                   f"vertices (vertices mostly bound to joints {FOOT_JOINTS}, within {SOLE_BAND_M * 100:g} cm of the "
                   "rest sole), LBS of the exported pose",
    "object_still": "largest displacement of any of the object's 2048 points from frame 0 over the frames before "
                    "the touch frame, every run",
    "airborne": "manipulation frames in which all 4 markers of each foot are above 3 cm, every run",
    "scenarios": "C: named requests at 30 fps: the mug behind the person (0, 0.92, -1.5), on the floor and on a "
                 "1.5 m shelf (its lowest point at 0 / 1.5 m, 1.6 m ahead, 0.15 m right), the 40 cm crate on a "
                 "0.87 m table, and the mug 10 m away (its files must be written, with a warning naming the model's envelope)",
}


def _json_line(d):
    return json.dumps(d)


def _npz_mesh(toho, name, scale, cache):
    """The built-in's mesh and surface samples (`toho object --npz`), once per (name, scale); None
    when the engine cannot make it."""
    key = (name, round(float(scale), 4))
    if key not in cache:
        try:
            d = object_npz(toho, name, scale)
            cache[key] = {"vertices": d["vertices"].astype(np.float64), "triangles": d["triangles"].astype(np.int64),
                          "points": d["points"].astype(np.float64)}
        except ValueError:
            cache[key] = None
    return cache[key]


def mesh_for_object_name(toho, object_name, cache):
    """The built-in mesh behind a data set object name ('mug@1.10') or a built-in name, else None."""
    m = re.fullmatch(r"([A-Za-z_]+)(?:@([0-9.]+))?", object_name or "")
    if not m:
        return None
    return _npz_mesh(toho, m.group(1), float(m.group(2) or 1.0), cache)


def sole_vertex_ids(body: Body) -> torch.Tensor:
    w = body.weights.double()
    top = w.argmax(1)
    foot = torch.isin(top, torch.tensor(FOOT_JOINTS))
    y = body.v_template[:, 1].double()
    ids = torch.nonzero(foot & (y < y[foot].min() + SOLE_BAND_M)).flatten()
    if len(ids) > SOLE_VERTICES:
        ids = ids[torch.as_tensor(np.round(np.linspace(0, len(ids) - 1, SOLE_VERTICES)).astype(np.int64))]
    return ids


@torch.no_grad()
def posed_points(body: Body, betas, R, t, sole_ids):
    """Local rotations [N, 55, 3, 3], transl [N, 3] -> (joints [N, 55, 3], markers [N, 14, 3], soles [N, S, 3])."""
    R = torch.as_tensor(np.asarray(R), dtype=torch.float64)
    t = torch.as_tensor(np.asarray(t), dtype=torch.float64)
    b = torch.as_tensor(np.asarray(betas, np.float64).reshape(1, -1)).expand(R.shape[0], -1)
    joints, _, _ = forward_kinematics(body, b, R, t)
    ids = torch.cat([body.marker_vertices[:14], sole_ids])
    v = vertex_positions(body, b, R, t, ids)
    return joints.numpy(), v[:, :14].numpy(), v[:, 14:].numpy()


def motion_from_export(e, body, sole_ids):
    _, markers, soles = posed_points(body, e["betas"], e["rotations"], e["translation"], sole_ids)
    return {"joints": e["joints"], "markers": markers, "soles": soles, "time": e["time"].astype(np.float64),
            "tau": e["tau"].astype(np.float64), "segment": e["segment"], "object_rotation": e["object_rotation"],
            "object_translation": e["object_translation"]}


def segments_of(T):
    """The frame layout of two T-frame segments sharing the touch frame: (tau, segment, time)."""
    u = np.linspace(0.0, 1.0, T)
    tau = np.concatenate([u, u[1:]])
    seg = np.array([0] * T + [1] * (T - 1), np.int32)
    return tau, seg, np.where(seg == 0, tau * GATE_SECONDS, GATE_SECONDS + tau * GATE_SECONDS)


class GateGroundTruth:
    """Ground-truth motions for the gate (GATE_DEFINITIONS['ground_truth']), cached by (key, frames)."""

    def __init__(self, body, body_npz, toho, data, sole_ids, log):
        self.body, self.body_npz, self.toho, self.data, self.sole_ids, self.log = body, body_npz, toho, data, sole_ids, log
        self.cache, self.notes = {}, []
        src = str(data["source"])
        seed = re.search(r"procedural seed (\d+)", src)
        first = re.search(r"sequences (\d+)\.\.", src)
        self.seed = int(seed.group(1)) if seed else None
        self.first = int(first.group(1)) if first else 0
        self.generator = None
        if self.seed is not None:
            try:
                from toho_train.procedural import dataset as D
                from toho_train.procedural.rig import BodyArrays
                self.D, self.arrays = D, BodyArrays(body_npz)
                self.table = D.object_table(toho)[1] if hasattr(D, "object_table") else None
                self.generator = getattr(D, "build_sequence", None) if self.table is not None else None
            except Exception as e:  # noqa: BLE001 - any failure means: use the data's own frames
                self.notes.append(f"procedural generator unavailable ({type(e).__name__}: {e}); ground truth = the data set's frames")
        if self.seed is None:
            self.notes.append("the data set is not from toho_train.procedural (no 'procedural seed N' in its source): "
                              "ground truth = the data set's own frames")
        elif self.generator is None and not self.notes:
            self.notes.append("this generator has no build_sequence(arrays, table, seed, index, frames); ground truth = the data set's frames")
        self.mismatch = set()

    def _pack(self, local, transl, obj_R, obj_t, betas, T, source):
        joints, markers, soles = posed_points(self.body, betas, local, transl, self.sole_ids)
        tau, seg, time_ = segments_of(T)
        return {"joints": joints, "markers": markers, "soles": soles, "tau": tau, "segment": seg, "time": time_,
                "object_rotation": obj_R, "object_translation": obj_t, "source": source, "fps": (T - 1) / GATE_SECONDS,
                "rotations": np.asarray(local, np.float64), "translation": np.asarray(transl, np.float64),
                "betas": np.asarray(betas, np.float64)}

    def _data_motion(self, s):
        seq = sequence(self.data, s)
        R = axis_angle_to_matrix(torch.as_tensor(seq["poses"].reshape(-1, 55, 3), dtype=torch.float64)).numpy()
        joints, markers, soles = posed_points(self.body, seq["betas"], R, seq["trans"], self.sole_ids)
        n, k, fps = seq["frames"], seq["touch"], float(self.data["fps"])
        seg = (np.arange(n) > k).astype(np.int32)
        tau = np.where(seg == 0, np.arange(n) / k, (np.arange(n) - k) / max(n - 1 - k, 1))
        Ro, to = object_poses_gt(seq)
        return {"joints": joints, "markers": markers, "soles": soles, "tau": tau, "segment": seg,
                "time": np.arange(n) / fps, "object_rotation": Ro, "object_translation": to,
                "source": f"data set frames ({fps:g} fps)", "fps": fps, "rotations": R,
                "translation": seq["trans"].astype(np.float64), "betas": seq["betas"].astype(np.float64)}

    def sequence(self, s, T):
        key = ("seq", s, T)
        if key in self.cache:
            return self.cache[key]
        out = None
        if self.generator is not None and s not in self.mismatch:
            scene, _, _, local, transl, R_o, t_o = self.generator(self.arrays, self.table, self.seed, self.first + s, T)
            d0 = int(self.data["seq_start"][s])
            same = (np.allclose(np.asarray(scene.betas, np.float32), self.data["betas"][s], atol=1e-5)
                    and np.allclose(t_o[0], self.data["object_transl"][d0], atol=1e-4))
            if same:
                out = self._pack(local, transl, R_o, t_o, scene.betas, T,
                                 f"procedural seed {self.seed} sequence {self.first + s}, {T} frames per segment")
            else:
                self.mismatch.add(s)
                self.notes.append(f"sequence {s}: the generator's scene differs from the data set's (made by another "
                                  "version?); ground truth = the data set's frames")
        if out is None:
            out = self._data_motion(s)
        self.cache[key] = out
        return out

    def default_scene(self, request, points, T):
        """The procedural scene of a `toho generate` request (built-in object upright, the person at the
        origin facing +z in stand), or None when this generator cannot build it."""
        key = ("default", T)
        if key in self.cache:
            return self.cache[key]
        out = None
        try:
            from toho_train.procedural.rig import BodyArrays, PosedBody
            from toho_train.procedural.sequence import Scene, SequenceBuilder
            arrays = getattr(self, "arrays", None) or BodyArrays(self.body_npz)
            x, y, z = [float(v) for v in request["object_translation"]]
            betas = np.zeros(10)
            betas[:len(request.get("betas") or [])] = request.get("betas") or []
            pts = np.asarray(points, np.float64)
            extent = pts.max(0) - pts.min(0)
            distance = math.hypot(x, z)
            values = dict(betas=betas, task=request["task"], object_points=pts, support_height=y + pts[:, 1].min(),
                          table_height=y + pts[:, 1].min(), object_distance=distance, object_bearing=math.atan2(x, z),
                          object_yaw=0.0, side=0.2, front=0.32, grasp_turn=0.6,
                          two_hands=bool(min(extent[0], extent[2]) >= getattr(getattr(self, "D", None), "TWO_HANDS_WIDTH", 0.14)),
                          walk_end=float(np.clip(0.65 + 0.02 * distance, 0.5, 0.82)), step_length=0.375, start_yaw=0.0)
            names = [f.name for f in dataclasses.fields(Scene)]
            missing = [n for n in names if n not in values]
            if missing:
                raise TypeError(f"Scene fields {missing} unknown to the gate")
            scene = Scene(**{n: values[n] for n in names})
            pb = PosedBody(arrays, betas)
            local, transl, R_o, t_o = SequenceBuilder(pb, scene, T, np.random.default_rng([0, 0])).build()
            out = self._pack(local, transl, R_o, t_o, betas, T, f"procedural scene of the default request, {T} frames per segment")
        except Exception as e:  # noqa: BLE001
            note = f"default request: no procedural scene ({type(e).__name__}: {e}); ground truth = the held-out pooled"
            if note not in self.notes:
                self.notes.append(note)
        self.cache[key] = out
        return out


def read_export_npz(path):
    """A `toho generate` motion from its AMASS-style npz (docs/EXPORTS.md; the same float32 values as
    the JSON export, much faster to read): the fields read_engine_export gives that the gate uses."""
    with np.load(path, allow_pickle=False) as z:
        aa = z["poses"].astype(np.float64).reshape(-1, 55, 3)
        return {"rotations": axis_angle_to_matrix(torch.as_tensor(aa)).numpy(),
                "translation": z["trans"].astype(np.float64), "joints": z["joints"].astype(np.float64),
                "time": z["time"].astype(np.float64), "tau": z["tau"].astype(np.float64),
                "segment": z["segment"].astype(np.int32), "betas": z["betas"].astype(np.float64),
                "object_rotation": axis_angle_to_matrix(torch.as_tensor(z["object_orient"].astype(np.float64))).numpy(),
                "object_translation": z["object_transl"].astype(np.float64)}


def gate_generate(toho, model, lines, workdir, tag, flags=(), read_warnings=False):
    """One `toho generate --backend cpu` run over a requests file -> (exports or None, per request;
    warnings per request; seconds; error lines)."""
    path = os.path.join(workdir, f"{tag}.jsonl")
    with open(path, "w") as f:
        for d in lines:
            f.write(_json_line(d) + "\n")
    out = os.path.join(workdir, f"out_{tag}")
    cmd = [toho, "generate", "--requests", path, "--backend", "cpu", "--format", "npz,json", "--out", out, "--force",
           "--json"] + (["--model", model] if model else []) + list(flags)
    start = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    seconds = time.time() - start
    if r.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()}")
    try:
        summary = json.loads(r.stdout)
    except ValueError:
        summary = {}
    outputs = summary.get("outputs", [])
    exports, warnings, errors = [], [], []
    for i in range(len(lines)):
        pj, pn = os.path.join(out, f"request_{i}.json"), os.path.join(out, f"request_{i}.npz")
        w = list(outputs[i].get("warnings", [])) if i < len(outputs) else []
        if i < len(outputs) and outputs[i].get("error"):
            errors.append(f"request {i}: {outputs[i]['error']}")
        if os.path.exists(pj) and os.path.exists(pn):
            if read_warnings:
                with open(pj) as f:
                    w += list(json.load(f).get("warnings", []) or [])
            exports.append(read_export_npz(pn))
        else:
            exports.append(None)
        warnings.append(w)
    return exports, warnings, seconds, errors


def random_tau_spec(seed, line, segment):
    tau = Q.stratified_tau(np.random.default_rng([seed, 7919, line, segment]), RANDOM_TAU_FRAMES)
    return "list:" + ",".join(repr(float(np.float32(v))) for v in tau)


def model_tasks(toho, model):
    r = subprocess.run([toho, "info", "--json"] + ([model] if model else ["--default"]), capture_output=True, text=True,
                       timeout=120)
    if r.returncode != 0:
        raise RuntimeError(f"toho info {model or '--default'}: {r.stderr.strip()}")
    return list(json.loads(r.stdout)["manifest"]["tasks"])


def gate_scenarios(toho, workdir, cache):
    mug = _npz_mesh(toho, "mug", 1.0, cache)
    low = float(mug["vertices"][:, 1].min())  # the mug's lowest point, object-local
    crate = _npz_mesh(toho, "crate", 1.0, cache)
    crate_obj, crate_note = "crate", "built-in crate (40 x 30 x 30 cm)"
    if crate is None:  # an older engine: the box at scale 4, as a point cloud
        crate = _npz_mesh(toho, "box", 4.0, cache)
        crate_obj = os.path.join(workdir, "box_x4_points.ply")
        pl.write_point_cloud_ply(crate_obj, crate["points"].astype(np.float32))
        crate_note = "no built-in crate in this engine: the box at scale 4 (40 x 24 x 16 cm) as a point cloud"
    c_low = float(crate["vertices"][:, 1].min())
    return [
        ("behind", {"object": "mug", "object_translation": [0.0, 0.92, -1.5]}, mug, "the mug 1.5 m behind the person"),
        ("floor", {"object": "mug", "object_translation": [-0.15, -low, 1.6]}, mug, "the mug on the floor, 1.6 m ahead"),
        ("shelf", {"object": "mug", "object_translation": [-0.15, SCENARIO_SHELF_M - low, 1.6]}, mug,
         "the mug on a 1.5 m shelf, 1.6 m ahead"),
        ("crate_table", {"object": crate_obj, "object_translation": [-0.15, SCENARIO_TABLE_M - c_low, 1.6]}, crate,
         crate_note + f" on a {SCENARIO_TABLE_M} m table, 1.6 m ahead"),
        ("far", {"object": "mug", "object_translation": [0.0, 0.92, 10.0]}, mug, "the mug 10 m away"),
    ]


def touch_index(m):
    return int(np.where(np.asarray(m["segment"]) == 0)[0][-1])


def palm_surface_distance(m, mesh):
    k = touch_index(m)
    p = Q.to_object_frame(m["markers"][k:k + 1, :1], m["object_rotation"][k:k + 1], m["object_translation"][k:k + 1])
    return float(abs(Q.signed_distance(p.reshape(-1, 3), mesh["vertices"], mesh["triangles"])[0]))


def penetration_depths(m, mesh):
    rows = np.arange(touch_index(m), len(m["segment"]))
    p = Q.to_object_frame(m["markers"][rows][:, Q.MARKERS_HAND], m["object_rotation"][rows], m["object_translation"][rows])
    return Q.penetration_depth(p.reshape(-1, 3), mesh["vertices"], mesh["triangles"])


def lowest_foot(m):
    return float(min(m["markers"][:, Q.MARKERS_FOOT, 1].min(), m["soles"][..., 1].min() if m["soles"].size else np.inf))


def gate_heldout_requests(data, count, tasks, seed, workdir):
    """The gate's held-out requests: `count` sequences evenly spaced through the data set, those
    whose task the model has, as requests lines without a tau schedule (the caller adds one).
    Stream = 1 + the request's place (the default request is line 0 of every requests file)
    -> ([(sequence index, sequence, requests line)], [skip notes])."""
    S = len(data["seq_start"])
    held, skipped = [], []
    for s in [int(i) for i in np.unique(np.round(np.linspace(0, S - 1, min(S, count))).astype(int))]:
        seq = sequence(data, s)
        if seq["task"] not in tasks:
            skipped.append(f"sequence {s}: task {seq['task']!r} is not one of the model's tasks")
            continue
        q = sequence_request(seq, float(data["fps"]), seed, 1 + len(held))
        d = json.loads(pl.engine_request_line(q, workdir, f"heldout_{s}"))
        for k in TAU_KEYS:
            d.pop(k, None)
        held.append((s, seq, d))
    return held, skipped


def gate_main(args):
    torch.set_num_threads(min(2, torch.get_num_threads()))
    t_start = time.time()
    log = print if not args.quiet else (lambda *a, **k: None)
    toho = find_toho(args.toho)
    if toho is None:
        print("SKIPPED: no toho binary with `generate` (--toho, $TOHO_BINARY, build/toho)")
        return 77
    model = None if args.model in (None, "", "embedded") else os.path.abspath(args.model)
    body = load_body(args.body, dtype=torch.float64)
    sole_ids = sole_vertex_ids(body)
    data = load_sequences(args.data)
    tasks = model_tasks(toho, model)
    work = args.keep or tempfile.mkdtemp(prefix="toho-gate-")
    os.makedirs(work, exist_ok=True)
    meshes, held = {}, []
    gate = Q.Gate()
    body_flags = (["--body", args.engine_body] if args.engine_body else []) + ["--refine", args.refine]
    if str(body.name) != "procedural" and not args.engine_body:
        print(f"note: the body is '{body.name}'; `toho generate` runs the procedural body unless --engine-body is given")
    report = {"mode": "gate", "model": model or "embedded default", "toho": toho, "body": args.body, "data": args.data,
              "data_source": str(data["source"]), "seed": args.seed, "definitions": GATE_DEFINITIONS,
              "thresholds": {k: dataclasses.asdict(v) for k, v in Q.THRESHOLDS.items()}, "notes": []}
    try:
        # --- the requests -----------------------------------------------------------------------
        held, skipped = gate_heldout_requests(data, args.gate_requests, tasks, args.seed, work)
        report["notes"] += skipped
        lines = [{}] + [d for _, _, d in held]
        names = ["default"] + [f"heldout_{s}" for s, _, _ in held]
        log(f"gate: {len(lines)} requests (the default and {len(held)} held-out of {args.data}), model "
            f"{model or 'embedded default'}, {toho}")

        runs = {}
        for fps in GATE_FPS:
            runs[f"{fps:g}fps"] = gate_generate(toho, model, lines, work, f"fps{fps:g}", ["--fps", f"{fps:g}"] + body_flags)
        rnd = [dict(d, approach_tau=random_tau_spec(args.seed, i, 0), manipulation_tau=random_tau_spec(args.seed, i, 1),
                    approach_duration=GATE_SECONDS, manipulation_duration=GATE_SECONDS) for i, d in enumerate(lines)]
        runs["random"] = gate_generate(toho, model, rnd, work, "random", body_flags)
        nat = [dict(d, approach_tau=f"uniform:{Q.NATIVE_FRAMES}", manipulation_tau=f"uniform:{Q.NATIVE_FRAMES}",
                    approach_duration=GATE_SECONDS, manipulation_duration=GATE_SECONDS) for d in lines]
        native = gate_generate(toho, model, nat, work, "native", body_flags)
        scenarios = gate_scenarios(toho, work, meshes)
        scen_run = gate_generate(toho, model, [d for _, d, _, _ in scenarios], work, "scenarios", body_flags, read_warnings=True)
        report["engine_seconds"] = {k: v[2] for k, v in runs.items()}
        report["engine_seconds"].update(native=native[2], scenarios=scen_run[2])
        for tag, run in list(runs.items()) + [("native", native)]:
            for e in run[3]:
                report["notes"].append(f"{tag}: {e}")
        log(f"gate: engine runs done in {sum(report['engine_seconds'].values()):.1f} s")

        gt = GateGroundTruth(body, args.body, toho, data, sole_ids, log)
        mug_points = _npz_mesh(toho, "mug", 1.0, meshes)["points"]
        schedules = [f"{fps:g}fps" for fps in GATE_FPS] + ["random"]
        details = {n: {} for n in names}

        def motion(run, i):
            e = run[0][i]
            return None if e is None else motion_from_export(e, body, sole_ids)

        missing = [f"{tag}/{names[i]}" for tag, run in list(runs.items()) + [("native", native)]
                   for i, e in enumerate(run[0]) if e is None]
        gate.flag("A.all_outputs_written", not missing,
                  note=f"{len(lines)} requests x {len(runs) + 1} schedules" + (f"; missing: {', '.join(missing)}" if missing else ""))
        native_motions = [motion(native, i) for i in range(len(lines))]
        default_request = {"task": tasks[0], "object": "mug", "object_translation": [-0.15, 0.92, 1.6], "betas": []}
        try:
            with open(os.path.join(work, "out_fps30", "request_0.json")) as f:
                default_request = json.load(f)["request"]  # what the engine understood: task, object, pose, betas
        except (OSError, ValueError, KeyError):
            pass
        # --- A. off-grid smoothness ---------------------------------------------------------------
        B = {"palm": [], "pen": [], "skate": [0, 0], "skate_gt": [0, 0], "lowest": [], "still": [], "air": 0,
             "gt_lowest": [], "gt_palm": [], "gt_pen": [], "gt_air": 0}
        for i, name in enumerate(names):
            nm = native_motions[i]
            for sch in schedules:
                m = motion(runs[sch], i)
                if m is None or nm is None:
                    details[name][sch] = {"error": "no output"}
                    continue
                T = int((m["segment"] == 0).sum())
                T_gt = RANDOM_TAU_FRAMES if sch == "random" else T
                if i == 0:
                    req = default_request
                    obj = mesh_for_object_name(toho, req.get("object", "mug"), meshes)
                    pts = obj["points"] if obj is not None else mug_points
                    g = gt.default_scene(req, pts, T_gt)
                    g64 = gt.default_scene(req, pts, Q.NATIVE_FRAMES) if g else None
                else:
                    s = held[i - 1][0]
                    g = gt.sequence(s, T_gt)
                    g64 = gt.sequence(s, Q.NATIVE_FRAMES)
                row = Q.smoothness(m, nm, g, g64 if g is not None and g["source"].startswith("procedural") else None)
                if g is not None:
                    row["gt_source"] = g["source"]
                if i == 0:
                    row["path"] = dict(Q.path_error(row["path_m"], row["chord_m"]), reference="straight walk")
                else:
                    if "gt_path_m" in row:
                        row["path"] = dict(Q.path_error(row["path_m"], row["gt_path_m"]), reference="ground truth")
                    # B: feet and object on every run; skating on the uniform ones
                    B["lowest"].append(lowest_foot(m))
                    B["air"] += Q.airborne_frames(m["markers"], m["segment"])
                    B["still"].append(Q.object_motion_before_touch(m["object_rotation"], m["object_translation"],
                                                                   m["segment"], held[i - 1][1]["points"]))
                    if sch != "random":
                        fps = (T - 1) / GATE_SECONDS
                        sk, tr, _ = Q.foot_skating(m["markers"], fps)
                        B["skate"][0] += sk; B["skate"][1] += tr
                        if g is not None:
                            sk, tr, _ = Q.foot_skating(g["markers"], g["fps"])
                            B["skate_gt"][0] += sk; B["skate_gt"][1] += tr
                            B["gt_lowest"].append(lowest_foot(g))
                    if sch == "30fps":
                        mesh = mesh_for_object_name(toho, held[i - 1][1]["object_name"], meshes)
                        if mesh is not None:
                            row["palm_touch_cm"] = 100 * palm_surface_distance(m, mesh)
                            pen = penetration_depths(m, mesh)
                            row["penetration_mean_cm"], row["penetration_max_cm"] = 100 * float(pen.mean()), 100 * float(pen.max())
                            B["palm"].append(row["palm_touch_cm"])
                            B["pen"].extend((100 * pen).tolist())
                        if g is not None and mesh is not None:
                            row["gt_palm_touch_cm"] = 100 * palm_surface_distance(g, mesh)
                            B["gt_palm"].append(row["gt_palm_touch_cm"])
                            B["gt_pen"].extend((100 * penetration_depths(g, mesh)).tolist())
                            B["gt_air"] += Q.airborne_frames(g["markers"], g["segment"])
                details[name][sch] = {k: v for k, v in row.items()}
        log(f"gate: metrics done ({time.time() - t_start:.0f} s)")

        for sch in schedules:  # the default request: the fallback ground truth is the held-out one pooled
            held_figs = [(n, details[n][sch]) for n in names[1:] if "accel_sum" in details[n].get(sch, {})]
            with_gt = [f for _, f in held_figs if "gt_accel_sum" in f]
            fallback = (sum(f["gt_accel_sum"] for f in with_gt) / sum(f["gt_accel_count"] for f in with_gt)) if with_gt else None
            d = details["default"].get(sch, {})
            Q.smoothness_rows(gate, f"A.default.{sch}", [("default", d)] if "accel_sum" in d else [], straight=True,
                              fallback_gt_accel=fallback)
        for sch in schedules:
            Q.smoothness_rows(gate, f"A.heldout.{sch}",
                              [(n, details[n][sch]) for n in names[1:] if "accel_sum" in details[n].get(sch, {})])
        # --- B. held-out contact, feet, object ------------------------------------------------------
        palm, gpalm = Q.summary(B["palm"]), Q.summary(B["gt_palm"])
        if palm["n"]:
            gate.add("B.palm_touch_mean_cm", palm["mean"], "palm_touch_mean_cm",
                     note=f"{palm['n']} requests, max {palm['max']:.3g} cm; ground truth mean {fmt(gpalm['mean'])} cm")
            gate.add("B.palm_touch_p95_cm", palm["p95"], "palm_touch_p95_cm", note=f"ground truth {fmt(gpalm['p95'])} cm")
            pen, gpen = Q.summary(B["pen"]), Q.summary(B["gt_pen"])
            gate.add("B.penetration_mean_cm", pen["mean"], "penetration_mean_cm",
                     note=f"max {pen['max']:.3g} cm over {pen['n']} marker-frames; ground truth mean {fmt(gpen['mean'])}, "
                          f"max {fmt(gpen['max'])} cm")
        else:
            for key in ("palm_touch_mean_cm", "palm_touch_p95_cm", "penetration_mean_cm"):
                gate.skip(f"B.{key}", key, "no object mesh for the held-out objects")
        if B["skate"][1]:
            gen = B["skate"][0] / B["skate"][1]
            gtr = B["skate_gt"][0] / B["skate_gt"][1] if B["skate_gt"][1] else None
            if gtr is None:
                gate.skip("B.foot_skating_ratio", "skating_ratio", f"no ground truth (generated {gen:.3f})")
            else:
                gate.add("B.foot_skating_ratio", gen / max(gtr, 0.01), "skating_ratio",
                         note=f"generated {gen:.3f}, ground truth {gtr:.3f} (15-120 fps pooled)")
        if B["lowest"]:
            gate.add("B.lowest_foot_cm", 100 * min(B["lowest"]), "lowest_foot_cm",
                     note=f"ground truth {fmt(100 * min(B['gt_lowest']) if B['gt_lowest'] else None)} cm")
            gate.add("B.object_still_mm", 1000 * max(B["still"]), "object_still_mm")
            gate.add("B.airborne_frames", B["air"], "airborne_frames",
                     note=f"all runs; ground truth {B['gt_air']} (30 fps frame counts)")
        # --- R. stage 5's own figures (toho generate's "refinement", held-out requests at 30 fps) ----
        refined = []
        for i in range(1, len(lines)):
            try:
                with open(os.path.join(work, "out_fps30", f"request_{i}.json")) as f:
                    figures = json.load(f).get("refinement")
            except (OSError, ValueError):
                figures = None
            if figures:
                refined.append(figures)
        report["refinement"] = refined
        if refined:
            for key, unit, worst in (("foot_slide_cm", "cm", max), ("lowest_foot_cm", "cm", min),
                                     ("palm_gap_cm", "cm", max), ("object_error_cm", "cm", max),
                                     ("object_error_degrees", "deg", max)):
                before = [r[key][0] for r in refined]
                after = [r[key][1] for r in refined]
                gate.note(f"R.{key}", f"{len(refined)} held-out requests, 30 fps: before mean {np.mean(before):.3g}, "
                          f"worst {worst(before):.3g}; after mean {np.mean(after):.3g}, worst {worst(after):.3g}",
                          float(np.mean(after)), unit)
        # --- C. scenarios -------------------------------------------------------------------------
        scen_details = {}
        for i, (sname, d, mesh, what) in enumerate(scenarios):
            e = scen_run[0][i]
            warn = scen_run[1][i]
            scen_details[sname] = {"request": d, "what": what, "warnings": warn}
            if sname == "far":
                gate.flag("C.far.files_written", e is not None, note=what + ("; " + "; ".join(warn) if warn else ""))
                env = [w for w in warn if "envelope" in w.lower()]
                gate.flag("C.far.envelope_warning", bool(env),
                          note=env[0] if env else "no warning names the model's envelope (a model without one has none)")
                if e is None:
                    continue
            if e is None:
                gate.add(f"C.{sname}.palm_touch_cm", None, "scenario_palm_touch_cm", note="no output: " + "; ".join(scen_run[3]))
                continue
            m = motion_from_export(e, body, sole_ids)
            pt = 100 * palm_surface_distance(m, mesh)
            lo = 100 * lowest_foot(m)
            air = Q.airborne_frames(m["markers"], m["segment"])
            still = 1000 * Q.object_motion_before_touch(m["object_rotation"], m["object_translation"], m["segment"], mesh["points"])
            scen_details[sname].update(palm_touch_cm=pt, lowest_foot_cm=lo, airborne_frames=air, object_still_mm=still)
            if sname == "far":
                gate.note("C.far.palm_touch_cm", "outside every envelope: reported, not gated", pt, "cm")
                continue
            gate.add(f"C.{sname}.palm_touch_cm", pt, "scenario_palm_touch_cm", note=what)
            gate.add(f"C.{sname}.lowest_foot_cm", lo, "lowest_foot_cm")
            gate.add(f"C.{sname}.airborne_frames", air, "airborne_frames")
            gate.add(f"C.{sname}.object_still_mm", still, "object_still_mm")
        if args.gated_rows:  # the other rows are reported, not gated
            gate.only([p.strip() for p in args.gated_rows.split(",") if p.strip()])
        report["notes"] += gt.notes
        report["requests"] = {n: (lines[i] if i else "{} (the default request)") for i, n in enumerate(names)}
        report["details"] = details
        report["scenarios"] = scen_details
        report["rows"] = [r.as_dict() for r in gate.rows]
        report["passed"] = gate.passed
        report["failed_rows"] = [r.name for r in gate.failed]
        report["seconds"] = time.time() - t_start
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    print(f"quality gate: model {report['model']}, data {args.data} ({len(held)} held-out requests), "
          f"{report['seconds']:.0f} s")
    print(gate.table())
    for n in report["notes"]:
        print(f"note: {n}")
    if args.json:
        tmp = args.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(report, f, indent=1, default=float)
        os.replace(tmp, args.json)
        print(f"wrote {args.json}")
    return 0 if gate.passed else 1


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
    ap.add_argument("--model", help="the model file (--gate: default the engine's embedded model)")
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
    ap.add_argument("--gate", action="store_true",
                    help="run the motion quality gate instead (docs/TRAINING.md, 'Quality gate'); exit 1 when a row fails")
    ap.add_argument("--gate-requests", type=int, default=6, help="--gate: held-out requests (default 6)")
    ap.add_argument("--gated-rows", default="",
                    help="--gate: gate only the rows whose names match one of these comma-separated shell patterns "
                         "(e.g. 'A.*.accel_ratio,C.far.*'); the others are reported as notes (default: every row)")
    ap.add_argument("--quiet", action="store_true", help="--gate: no progress lines")
    ap.add_argument("--refine", default="on", choices=["on", "off"],
                    help="--gate: toho generate's stage 5 (default on, as toho generate; off: the networks' motion)")
    args = ap.parse_args(argv)
    if args.gate:
        return gate_main(args)
    if not args.model:
        ap.error("--model is required (except with --gate)")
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
        write_json(args.json, report)
    return 0


def write_json(path, report):
    """The report as indented JSON, atomically (a temporary beside it, then a rename)."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(report, f, indent=1)
    os.replace(tmp, path)
    print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(main())
