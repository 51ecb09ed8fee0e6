"""The whole four-stage request in PyTorch, mirroring the engine (runtime/pipeline/generator.cpp and the
cpu ops it records), so that `toho generate` can be checked against PyTorch on the same inputs
and the trained model can be evaluated without the engine.

What is mirrored, step by step (docs/MODEL.md, "Conventions" and "Stage 1" to "The whole request"):

- latents: Philox4x32-10 keyed by the seed, counter (stream low word, stage, block, stream high
  word), Box-Muller in double (runtime/math/philox.cpp), bit for bit;
- `prepare`: the canonical frame (start pelvis on the ground, start facing along +z; toho_train.frames,
  as in training), the start keyframe and the object's initial pose in it;
- stage 1 (object sampler), `object_placement` (t_final = t_init + t_off, R_final = R(r_off) R_init),
  BPS of the object points at the touch (initial) and the task (sampled) rotation, stage 2 (goal
  net, twice);
- `segment_keyframes`: each segment in the frame of its first keyframe, the inbetweener and its
  post-processing at the segment's tau, `segment_to_canonical`;
- stage 4: FK and marker LBS of the body (toho_train.body), the object carried by the right hand
  (Kabsch on palm + 5 fingertips, eqs. 7-8) through the manipulation, from the touch row (tau 0,
  inserted when the manipulation schedule does not start at 0);
- the output frames (the shared touch frame once), back to the world frame.

Everything runs in float64 (the model is copied to double) on float32 inputs; the engine runs in
float32, so the two agree to float32 rounding (about 1e-5 m), not bit for bit. The Kabsch rotation
is solved by an SVD here (the engine uses Horn's quaternion with Jacobi sweeps): same minimizer.
"""
from __future__ import annotations

import copy
import json
import math
import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import numpy as np
import torch

from toho_ref.modules import Model, bps_encode, inbetween_input, matrix_to_rot6d, postprocess, rot6d_to_matrix

from .body import Body, axis_angle_to_matrix, forward_kinematics, marker_positions, rest_joints
from .frames import (frame_from_start, points_from_frame, points_to_frame, pose_from_frame, pose_to_frame,
                     rotations_from_frame, rotations_to_frame, transl_from_frame, transl_to_frame)

# ----------------------------------------------------------------------------------------------
# Philox4x32-10 and the latents (runtime/math/philox.cpp)
# ----------------------------------------------------------------------------------------------

_M0, _M1 = 0xD2511F53, 0xCD9E8D57
_W0, _W1 = 0x9E3779B9, 0xBB67AE85
_MASK = 0xFFFFFFFF

STAGE_OBJECT_SAMPLER, STAGE_GOAL_TOUCH, STAGE_GOAL_TASK = 1, 2, 3


def philox4x32_10(counter, key) -> np.ndarray:
    """counter [..., 4], key [..., 2] (uint32, broadcast) -> [..., 4] uint32, 10 rounds."""
    x = np.asarray(counter, dtype=np.uint64) & np.uint64(_MASK)
    k = np.asarray(key, dtype=np.uint64) & np.uint64(_MASK)
    shape = np.broadcast_shapes(x.shape[:-1], k.shape[:-1])
    x, k = np.broadcast_to(x, shape + (4,)), np.broadcast_to(k, shape + (2,))
    x0, x1, x2, x3 = (x[..., i].astype(np.uint64) for i in range(4))
    k0, k1 = k[..., 0].astype(np.uint64), k[..., 1].astype(np.uint64)
    for _ in range(10):
        p0 = np.uint64(_M0) * x0  # < 2^64: exact in uint64
        p1 = np.uint64(_M1) * x2
        hi0, lo0 = p0 >> np.uint64(32), p0 & np.uint64(_MASK)
        hi1, lo1 = p1 >> np.uint64(32), p1 & np.uint64(_MASK)
        x0, x1, x2, x3 = hi1 ^ x1 ^ k0, lo1, hi0 ^ x3 ^ k1, lo0
        k0 = (k0 + np.uint64(_W0)) & np.uint64(_MASK)
        k1 = (k1 + np.uint64(_W1)) & np.uint64(_MASK)
    return np.stack([x0, x1, x2, x3], axis=-1).astype(np.uint32)


def standard_normals(seed: int, stream: int, stage: int, count: int, temperature: float = 1.0) -> np.ndarray:
    """N(0, 1) float32 [count] for stream (seed, stream, stage), as toho::standard_normals."""
    seed, stream = int(seed), int(stream)
    key = [seed & _MASK, (seed >> 32) & _MASK]
    blocks = (count + 3) // 4
    counters = np.array([[stream & _MASK, stage, i, (stream >> 32) & _MASK] for i in range(blocks)], dtype=np.uint64)
    words = philox4x32_10(counters, np.array(key, dtype=np.uint64)[None, :]) if blocks else np.zeros((0, 4))
    temp = float(np.float32(temperature))
    out = np.zeros(count, dtype=np.float32)
    two_pi = 6.283185307179586
    unit = lambda w: (float(int(w)) + 1.0) * 2.0 ** -32
    for b in range(blocks):
        for pair in range(2):
            radius = math.sqrt(-2.0 * math.log(unit(words[b, 2 * pair])))
            angle = two_pi * unit(words[b, 2 * pair + 1])
            normals = (radius * math.cos(angle), radius * math.sin(angle))
            for k in range(2):
                i = 4 * b + 2 * pair + k
                if i < count:
                    out[i] = np.float32(normals[k] * temp)
    return out


# ----------------------------------------------------------------------------------------------
# tau schedules (runtime/pipeline/tau_schedule.cpp; the curve form is not ported)
# ----------------------------------------------------------------------------------------------

def tau_uniform(frames: int) -> np.ndarray:
    if frames < 1:
        raise ValueError("tau_uniform: frames must be >= 1")
    tau = np.zeros(frames, dtype=np.float32)
    last = frames - 1
    for i in range(1, frames):
        tau[i] = np.float32(i / last)
    return tau


def _finish(values: Sequence[float]) -> np.ndarray:
    out = np.array([min(max(v, 0.0), 1.0) for v in values], dtype=np.float64).astype(np.float32)
    out[0] = 0.0
    if out.size > 1:
        out[-1] = 1.0
    return out


def _geometric(frames: int, ratio: float) -> List[float]:
    m = frames - 1
    log_q = math.log(ratio)
    tau, previous = [], 0.0
    for i in range(frames):
        if log_q == 0:
            value = i / m
        elif log_q > 0:
            value = math.exp((i - m) * log_q) * (math.expm1(-i * log_q) / math.expm1(-m * log_q))
        else:
            value = math.expm1(i * log_q) / math.expm1(m * log_q)
        previous = max(previous, value)
        tau.append(previous)
    return tau


def parse_tau_spec(spec: str) -> np.ndarray:
    """The forms N, uniform:N, list:..., speed:S@N, dense-start:N:Q, dense-end:N:Q, duration:S@F
    (as toho::parse_tau_spec; `curve:` raises NotImplementedError)."""
    spec = spec.strip()
    if ":" not in spec:
        return tau_uniform(int(spec))
    kind, body = spec.split(":", 1)
    kind = kind.strip()
    if kind == "uniform":
        return tau_uniform(int(body))
    if kind == "list":
        tau = np.array([float(v) for v in body.split(",")], dtype=np.float64).astype(np.float32)
        if np.any(~np.isfinite(tau)) or np.any(tau < 0) or np.any(tau > 1):
            raise ValueError(f"tau list {spec!r}: values must be in [0, 1]")
        return tau
    if kind == "speed":
        speed, n = body.split("@")
        return tau_uniform(int(max(2.0, round((int(n) - 1) / float(speed)) + 1)))
    if kind == "duration":
        seconds, fps = body.split("@")
        return tau_uniform(int(round(float(seconds) * float(fps)) + 1))
    if kind in ("dense-start", "dense-end"):
        n, q = body.split(":")
        n, q = int(n), float(q)
        if n == 1:
            return _finish([0.0])
        tau = _geometric(n, q)
        if kind == "dense-end":
            tau = [1 - v for v in reversed(tau)]
        return _finish(tau)
    raise NotImplementedError(f"tau spec {spec!r}: only N, uniform, list, speed, duration, dense-start, dense-end")


def tau_spec_for(tau: np.ndarray) -> str:
    """A spec the engine parses back to exactly these float32 values."""
    tau = np.asarray(tau, dtype=np.float32)
    if tau.size >= 1 and np.array_equal(tau, tau_uniform(tau.size)):
        return str(tau.size)
    return "list:" + ",".join(repr(float(v)) for v in tau)


# ----------------------------------------------------------------------------------------------
# the rest pelvis (the frames themselves: toho_train.frames)
# ----------------------------------------------------------------------------------------------

def shaped_pelvis(body: Body, betas: torch.Tensor) -> torch.Tensor:
    """Rest J_0 [..., 3] for betas [..., 10]."""
    return rest_joints(body, betas.reshape(-1, betas.shape[-1]))[:, 0].reshape(*betas.shape[:-1], 3)


# ----------------------------------------------------------------------------------------------
# Kabsch (runtime/math/kabsch.hpp's minimizer) and the object in the hand (eqs. 6-8)
# ----------------------------------------------------------------------------------------------

def kabsch(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """The proper rotation R minimizing sum_i |a_i - R b_i|^2, a, b [..., n, 3] -> [..., 3, 3]."""
    H = b.transpose(-1, -2) @ a  # sum_i b_i a_i^T
    U, _, Vh = torch.linalg.svd(H)
    V = Vh.transpose(-1, -2)
    d = torch.sign(torch.det(V @ U.transpose(-1, -2)))
    d = torch.where(d == 0, torch.ones_like(d), d)
    D = torch.diag_embed(torch.stack([torch.ones_like(d), torch.ones_like(d), d], -1))
    return V @ D @ U.transpose(-1, -2)


def object_motion(hand: torch.Tensor, rot_1: torch.Tensor, t_1: torch.Tensor):
    """hand [N, 6, 3] (palm, 5 fingertips; row 0 the touch frame), object pose at the touch
    (rot_1 [3, 3], t_1 [3]) -> rotations [N, 3, 3], translations [N, 3]:
    o_n^i = v_n^i - v_n^0, R_n = argmin sum |o_1^i - R o_n^i|^2, rot_n = R_n^T rot_1,
    t_n = c_n + R_n^T (t_1 - c_1), c the mean of the 6 markers."""
    o1 = hand[0, 1:] - hand[0, :1]
    on = hand[:, 1:] - hand[:, :1]
    R = kabsch(o1.expand_as(on), on)
    Rt = R.transpose(-1, -2)
    c1, cn = hand[0].mean(0), hand.mean(1)
    return Rt @ rot_1, cn + (Rt @ (t_1 - c1)[:, None])[..., 0]


# ----------------------------------------------------------------------------------------------
# requests
# ----------------------------------------------------------------------------------------------

IDENTITY_6D = np.array([1, 0, 0, 0, 1, 0], dtype=np.float32)


@dataclass
class Request:
    """One request as the engine's GenerateRequest (world frame; float32 values)."""
    task: str
    points: np.ndarray                       # [N, 3] object-local
    object_rotation: np.ndarray = field(default_factory=lambda: np.eye(3, dtype=np.float32))  # [3, 3]
    object_translation: np.ndarray = field(default_factory=lambda: np.array([0, 0.9, 0.45], np.float32))
    betas: np.ndarray = field(default_factory=lambda: np.zeros(10, np.float32))
    start_pose_6d: Optional[np.ndarray] = None  # [55, 6]; None: identity (rest)
    start_translation: np.ndarray = field(default_factory=lambda: np.zeros(3, np.float32))
    seed: int = 0
    stream: int = 0
    tau_approach: np.ndarray = field(default_factory=lambda: tau_uniform(64))
    tau_manipulation: np.ndarray = field(default_factory=lambda: tau_uniform(64))
    approach_duration: Optional[float] = None      # seconds; None: (frames - 1) / fps
    manipulation_duration: Optional[float] = None
    fps: float = 30.0
    temperature: float = 1.0
    object_name: str = ""                    # a built-in name or a file, for the engine's request file
    object_axis_angle: Optional[np.ndarray] = None  # written to the request file as is when set

    def durations(self):
        a = self.approach_duration or (max(len(self.tau_approach), 2) - 1) / self.fps
        m = self.manipulation_duration or (max(len(self.tau_manipulation), 2) - 1) / self.fps
        return a, m


def rotation_from_axis_angle(aa) -> np.ndarray:
    """As toho::rotation_from_axis_angle (double, rounded to float32)."""
    r = [float(v) for v in np.asarray(aa, dtype=np.float32)]
    angle = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    if angle < 1e-12:
        return np.eye(3, dtype=np.float32)
    x, y, z = r[0] / angle, r[1] / angle, r[2] / angle
    c, s = math.cos(angle), math.sin(angle)
    t = 1 - c
    return np.array([[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
                     [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
                     [t * x * z - s * y, t * y * z + s * x, t * z * z + c]], dtype=np.float64).astype(np.float32)


def write_point_cloud_ply(path: str, points: np.ndarray) -> None:
    """A binary little-endian PLY of float32 vertices and no faces: the engine reads it as a point
    cloud and keeps the points as they are (docs/OBJECTS.md)."""
    pts = np.ascontiguousarray(points, dtype="<f4")
    header = ("ply\nformat binary_little_endian 1.0\n"
              f"element vertex {pts.shape[0]}\nproperty float x\nproperty float y\nproperty float z\nend_header\n")
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(pts.tobytes())


def _floats(a) -> List[float]:
    return [float(v) for v in np.asarray(a, dtype=np.float32).reshape(-1)]


def engine_request_line(q: Request, workdir: str, name: str) -> str:
    """One line of a `toho generate --requests` file for q. The object is q.object_name when it
    is set (a built-in name or a mesh file: the caller gives the engine's own points in q.points),
    else a PLY point cloud of q.points written to workdir; a start pose becomes a pose_6d JSON
    file; the rotation goes as axis-angle (the engine turns it into a matrix with
    rotation_from_axis_angle, which q.object_rotation should equal)."""
    from .body import matrix_to_axis_angle
    d: Dict[str, object] = {"task": q.task}
    if q.object_name:
        d["object"] = q.object_name
    else:
        path = os.path.join(workdir, f"{name}_points.ply")
        write_point_cloud_ply(path, q.points)
        d["object"] = path
    d["object_translation"] = _floats(q.object_translation)
    aa = q.object_axis_angle if q.object_axis_angle is not None else matrix_to_axis_angle(
        np.asarray(q.object_rotation, np.float64))
    d["object_rotation"] = _floats(aa)
    d["betas"] = _floats(q.betas)
    if q.start_pose_6d is not None:
        path = os.path.join(workdir, f"{name}_start.json")
        with open(path, "w") as f:
            json.dump({"pose_6d": _floats(q.start_pose_6d), "translation": _floats(q.start_translation)}, f)
        d["start_pose"] = path
    else:
        d["start_pose"] = "rest"  # the engine's default is "stand"; None here means identity
    d["start_translation"] = _floats(q.start_translation)
    d["seed"] = int(q.seed)
    d["approach_tau"] = tau_spec_for(q.tau_approach)
    d["manipulation_tau"] = tau_spec_for(q.tau_manipulation)
    d["fps"] = float(q.fps)
    a, m = q.durations()
    d["approach_duration"], d["manipulation_duration"] = float(a), float(m)
    return json.dumps(d)


# ----------------------------------------------------------------------------------------------
# the pipeline
# ----------------------------------------------------------------------------------------------

class Pipeline:
    """model: toho_ref Model (copied to float64), body: toho_train.body Body (any dtype)."""

    def __init__(self, model: Model, body: Body):
        self.model = copy.deepcopy(model).double().eval()
        self.body = Body(**{k: (v.double() if isinstance(v, torch.Tensor) and v.is_floating_point() else v)
                            for k, v in body.__dict__.items()})
        m = self.model.manifest
        self.manifest = m
        self.joints = m.joints
        self.blend_tau = float(np.float32(m.blend_tau))  # the engine compares tau to a float
        ib = m["inbetween"]
        self.contacts = int(ib["contact_markers"]) if ib["contact_head"] else 0

    # --- pieces, reusable by evaluation ---------------------------------------------------------
    def inbetween_segment(self, R_1, t_1, R_T, t_T, tau, pelvis):
        """Keyframes in any yaw frame (local rotations [B, J, 3, 3], transl [B, 3]), tau [B, T],
        rest pelvis [B, 3] -> (R [B, T, J, 3, 3], t [B, T, 3], y [B, T, out]) in that frame: the
        segment frame of keyframe 1, the inbetweener, back (generator.cpp's stage 3)."""
        f = frame_from_start(R_1[:, 0], pelvis, t_1)
        R1s, RTs = pose_to_frame(f, R_1), pose_to_frame(f, R_T)
        t1s, tTs = transl_to_frame(f, t_1, pelvis), transl_to_frame(f, t_T, pelvis)
        B, J = R_1.shape[0], R_1.shape[1]
        th1, thT = matrix_to_rot6d(R1s).reshape(B, 6 * J), matrix_to_rot6d(RTs).reshape(B, 6 * J)
        tau = torch.as_tensor(tau, dtype=torch.float64)
        y = self.model.inbetween(inbetween_input(th1, thT, t1s, tTs), tau)
        R, t = postprocess(y, th1, thT, t1s, tTs, tau, J, self.blend_tau)
        R = pose_from_frame(f.expand(tau.shape[-1]), R)
        t = transl_from_frame(f.expand(tau.shape[-1]), t, pelvis[:, None, :])
        return R, t, y

    def generate(self, q: Request) -> Dict[str, np.ndarray]:
        m, model, body, J = self.manifest, self.model, self.body, self.joints
        d64 = lambda a: torch.as_tensor(np.asarray(a, dtype=np.float32), dtype=torch.float64)
        if q.task not in m.tasks:
            raise ValueError(f"task {q.task!r} is not one of the model's tasks {m.tasks}")
        task, goal_task = m.tasks.index(q.task), m.goal_tasks.index(q.task)
        betas = d64(np.pad(np.asarray(q.betas, np.float32), (0, 10 - len(q.betas))))[None]
        start6 = np.tile(IDENTITY_6D, (J, 1)) if q.start_pose_6d is None else np.asarray(q.start_pose_6d, np.float32)
        R_start = rot6d_to_matrix(d64(start6).reshape(J, 6))[None]  # [1, J, 3, 3] (orthonormalized)
        t_start = d64(q.start_translation)[None]
        pelvis = shaped_pelvis(body, betas)  # [1, 3]

        # prepare: the canonical frame
        frame = frame_from_start(R_start[:, 0], pelvis, t_start)
        R_start_c = pose_to_frame(frame, R_start)
        t_start_c = transl_to_frame(frame, t_start, pelvis)
        R_o = d64(q.object_rotation)[None]
        R_oc = rotations_to_frame(frame, R_o)
        t_oc = points_to_frame(frame, d64(q.object_translation)[None])
        z_obj = d64(standard_normals(q.seed, q.stream, STAGE_OBJECT_SAMPLER, m["object_sampler"]["latent_dim"],
                                     q.temperature))[None]
        z_touch = d64(standard_normals(q.seed, q.stream, STAGE_GOAL_TOUCH, m["goal_net"]["latent_dim"], q.temperature))[None]
        z_task = d64(standard_normals(q.seed, q.stream, STAGE_GOAL_TASK, m["goal_net"]["latent_dim"], q.temperature))[None]

        # stage 1
        onehot = torch.zeros(1, len(m.tasks), dtype=torch.float64)
        onehot[0, task] = 1
        x_obj = torch.cat([z_obj, onehot, betas, t_oc, R_oc[:, :2].reshape(1, 6)], -1)
        so = model.object_sampler(x_obj)
        t_final = t_oc + so["t_off"]
        R_final = rot6d_to_matrix(so["r_off"]) @ R_oc

        # stage 2
        points = d64(q.points)
        basis = model.bps.basis
        bps_touch = bps_encode(points, R_oc[0], basis)[None]
        bps_task = bps_encode(points, R_final[0], basis)[None]
        g_onehot = torch.zeros(2, len(m.goal_tasks), dtype=torch.float64)
        g_onehot[0, 0] = 1
        g_onehot[1, goal_task] = 1
        x_goal = torch.cat([torch.cat([betas, betas]), torch.cat([t_oc, t_final]), torch.cat([bps_touch, bps_task]),
                            g_onehot, torch.cat([z_touch, z_task])], -1)
        goal = model.goal(x_goal)
        R_goal = rot6d_to_matrix(goal["pose"].reshape(2, J, 6))
        t_goal = goal["transl"]

        # stage 3: both segments, in the canonical frame
        tau_a = np.asarray(q.tau_approach, np.float32)
        tau_m = np.asarray(q.tau_manipulation, np.float32)
        m_starts_at_zero = bool(tau_m[0] == 0.0)
        if not m_starts_at_zero:
            tau_m = np.concatenate([np.zeros(1, np.float32), tau_m])
        Ra, ta, ya = self.inbetween_segment(R_start_c, t_start_c, R_goal[:1], t_goal[:1], d64(tau_a)[None], pelvis)
        Rm, tm, ym = self.inbetween_segment(R_goal[:1], t_goal[:1], R_goal[1:], t_goal[1:], d64(tau_m)[None], pelvis)
        R_rows = torch.cat([Ra[0], Rm[0]])   # [rows, J, 3, 3], canonical
        t_rows = torch.cat([ta[0], tm[0]])
        y_rows = torch.cat([ya[0], ym[0]])
        na, nm = len(tau_a), len(tau_m)

        # stage 4
        rows = na + nm
        b_rows = betas.expand(rows, -1)
        joints_c, _, _ = forward_kinematics(body, b_rows, R_rows, t_rows)
        markers_c = marker_positions(body, b_rows, R_rows, t_rows)
        obj_R_m, obj_t_m = object_motion(markers_c[na:, 0:6], R_oc[0], t_oc[0])

        # output frames, world
        shared_touch = bool(tau_a[-1] == 1.0) and m_starts_at_zero
        skip = 1 if (not m_starts_at_zero or shared_touch) else 0
        keep = list(range(na)) + list(range(na + skip, rows))
        keep_t = torch.tensor(keep)
        n = len(keep)
        R_w = pose_from_frame(frame.expand(n), R_rows[keep_t][None])[0]
        t_w = transl_from_frame(frame.expand(n), t_rows[keep_t][None], pelvis[:, None])[0]
        j_w = points_from_frame(frame.expand(n, J), joints_c[keep_t][None])[0]
        obj_R = torch.cat([R_o.expand(na, 3, 3), rotations_from_frame(frame.expand(nm), obj_R_m[None])[0]])[keep_t]
        obj_t = torch.cat([d64(q.object_translation)[None].expand(na, 3),
                           points_from_frame(frame.expand(nm), obj_t_m[None])[0]])[keep_t]
        dur_a, dur_m = q.durations()
        taus = np.concatenate([tau_a, tau_m])[keep]
        segment = np.array([0] * na + [1] * nm, dtype=np.int32)[keep]
        time = np.where(segment == 0, taus * dur_a, dur_a + taus * dur_m)
        out = {
            "tau": taus, "segment": segment, "time": time,
            "rotations": R_w.numpy(), "translation": t_w.numpy(), "joints": j_w.numpy(),
            "object_rotation": obj_R.numpy(), "object_translation": obj_t.numpy(),
            "markers": points_from_frame(frame.expand(n, markers_c.shape[1]), markers_c[keep_t][None])[0].numpy(),
            "final_object_rotation": rotations_from_frame(frame, R_final)[0].numpy(),
            "final_object_translation": points_from_frame(frame, t_final)[0].numpy(),
            # internals (canonical frame)
            "z_object": z_obj[0].numpy(), "z_touch": z_touch[0].numpy(), "z_task": z_task[0].numpy(),
            "goal_pose_6d": goal["pose"].numpy(), "goal_transl": goal["transl"].numpy(),
            "bps_touch": bps_touch[0].numpy(), "bps_task": bps_task[0].numpy(),
        }
        if self.contacts:
            P6 = 6 * J
            out["contacts"] = torch.sigmoid(y_rows[keep_t][:, P6 + 3:P6 + 3 + self.contacts]).numpy()
        return out

    @torch.no_grad()
    def generate_all(self, requests: Sequence[Request]) -> List[Dict[str, np.ndarray]]:
        return [self.generate(q) for q in requests]


def read_engine_export(path_json: str, path_npz: Optional[str] = None) -> Dict[str, np.ndarray]:
    """A `toho generate` motion from its JSON export (and contacts from the npz when given)."""
    with open(path_json) as f:
        d = json.load(f)
    fd = d["frames_data"]
    aa = np.asarray(fd["axis_angle"], dtype=np.float64)
    out = {
        "tau": np.asarray(fd["tau"], np.float32), "segment": np.asarray(fd["segment"], np.int32),
        "time": np.asarray(fd["time"], np.float64),
        "axis_angle": aa, "rotations": axis_angle_to_matrix(torch.as_tensor(aa)).numpy(),
        "translation": np.asarray(fd["translation"], np.float64), "joints": np.asarray(fd["joints"], np.float64),
        "object_rotation": np.asarray(fd["object_rotation"], np.float64),
        "object_translation": np.asarray(fd["object_translation"], np.float64),
        "final_object_rotation": np.asarray(d["final_object_pose"]["rotation"], np.float64),
        "final_object_translation": np.asarray(d["final_object_pose"]["translation"], np.float64),
        "request": d.get("request"),
    }
    if "contacts" in fd:
        out["contacts"] = np.asarray(fd["contacts"], np.float64)
    if path_npz is not None and os.path.exists(path_npz):
        with np.load(path_npz, allow_pickle=False) as z:
            out["npz_poses"] = z["poses"].astype(np.float64)
            out["npz_joints"] = z["joints"].astype(np.float64)
            if "contacts" in z:
                out["npz_contacts"] = z["contacts"].astype(np.float64)
    return out


def compare_motions(ours: Dict[str, np.ndarray], engine: Dict[str, np.ndarray], body: Optional[Body] = None,
                    betas=None) -> Dict[str, float]:
    """Max abs differences between a pipeline output and an engine export (same frames)."""
    if len(ours["tau"]) != len(engine["tau"]):
        raise ValueError(f"frame counts differ: PyTorch {len(ours['tau'])}, engine {len(engine['tau'])}")
    diff = lambda a, b: float(np.max(np.abs(np.asarray(a, np.float64) - np.asarray(b, np.float64))))
    out = {
        "frames": len(ours["tau"]),
        "tau": diff(ours["tau"], engine["tau"]),
        "segment": diff(ours["segment"], engine["segment"]),
        "time": diff(ours["time"], engine["time"]),
        "joints_m": diff(ours["joints"], engine["joints"]),
        "rotations": diff(ours["rotations"], engine["rotations"]),
        "translation_m": diff(ours["translation"], engine["translation"]),
        "object_rotation": diff(ours["object_rotation"], engine["object_rotation"]),
        "object_translation_m": diff(ours["object_translation"], engine["object_translation"]),
        "final_object_rotation": diff(ours["final_object_rotation"], engine["final_object_rotation"]),
        "final_object_translation_m": diff(ours["final_object_translation"], engine["final_object_translation"]),
    }
    if "contacts" in ours and "contacts" in engine:
        out["contacts"] = diff(ours["contacts"], engine["contacts"])
    if body is not None:
        # The engine's joints against FK of its own exported poses (axis-angle, float32).
        R = torch.as_tensor(engine["rotations"], dtype=torch.float64)
        b = torch.as_tensor(np.asarray(betas, np.float64)).reshape(1, -1).expand(R.shape[0], -1)
        bd = Body(**{k: (v.double() if isinstance(v, torch.Tensor) and v.is_floating_point() else v)
                     for k, v in body.__dict__.items()})
        j, _, _ = forward_kinematics(bd, b, R, torch.as_tensor(engine["translation"]))
        out["engine_joints_vs_fk_of_its_poses_m"] = diff(j.numpy(), engine["joints"])
    return out
