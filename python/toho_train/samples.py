"""Training samples of the three networks from a sequence data set (docs/TRAINING.md, "The
sequence data set"; docs/TRAINING.md "Training" says what each sample is).

Everything a network sees is built here once, in float64 and then stored as float32, in the
frames the engine uses (frames.py): the object sampler's and the goal net's in the sequence's
canonical frame (from its frame 0), the inbetweener's keyframes in their window's own frame. The
per-step work left for the training loops is the networks, the post-processing and the FK/LBS of
the predictions. An inbetweener window is a (sequence, first frame, last frame) triple; its
per-frame targets are interpolated per batch, at whatever tau the step draws, from frame tables
(the frames' local rotations, transl, world markers, contacts), so memory grows with the frames,
not with the windows (which overlap four times).

`build_samples` caches its result next to the data set (`<data>.<key>.samples.pt`); the key
hashes the data set, the body, the BPS basis and this file's SAMPLES_VERSION."""
from __future__ import annotations

import hashlib
import math
import os
import sys
from typing import Dict, List, Optional, Tuple

import numpy as np
import torch

from toho_ref.modules import matrix_to_rot6d

from .body import JOINTS, Body, axis_angle_to_matrix, rest_joints
from .body import forward_kinematics, marker_positions, vertex_positions
from .dataset_io import load_sequences
from .frames import Frame, frame_from_start, object_to_frame, points_to_frame, pose_to_frame, transl_to_frame
from .windows import windows

SAMPLES_VERSION = 2    # 2: windows are (first, last) frame pairs, targets interpolated at any tau
WINDOW = 64            # tau samples per inbetweener training window (the batch's T, the paper's T)
WINDOW_SECONDS = 63 / 20.0  # the paper's overlapping window: 64 frames at 20 fps
SNAP = 1e-4            # frames: a tau this close to a frame takes that frame exactly
GOAL_SURFACE = 400   # body vertices of the goal net's vertex loss (GOAL samples 400)
HEAD_JOINT = 15
RIGHT_HAND_JOINTS = [21] + list(range(40, 55))  # right wrist and the 15 right finger joints

# --- vertex sets ----------------------------------------------------------------------------------

def evenly_spaced(ids: np.ndarray, count: int) -> np.ndarray:
    if len(ids) < count:
        raise ValueError(f"need {count} vertices, the body has {len(ids)}")
    return ids[np.round(np.linspace(0, len(ids) - 1, count)).astype(np.int64)]


def right_hand_vertices(body: Body, count: int = 99) -> torch.Tensor:
    """rh2obj's vertices: those whose largest skin weight is the right wrist (21) or a right finger
    joint (40..54), sorted by index, `count` evenly spaced."""
    owner = body.weights.argmax(1).numpy()
    ids = np.nonzero(np.isin(owner, RIGHT_HAND_JOINTS))[0]
    return torch.as_tensor(evenly_spaced(ids, count))


def goal_vertices(body: Body, count: int = GOAL_SURFACE) -> torch.Tensor:
    """The goal net's LBS loss vertices: the body's 14 markers, then `count` vertices evenly
    spaced over the index range."""
    spaced = evenly_spaced(np.arange(body.vertex_count), count)
    return torch.cat([body.marker_vertices, torch.as_tensor(spaced)])


# --- windows ---------------------------------------------------------------------------------------

def window_frames(fps: float) -> int:
    """Frames of the paper's overlapping window at `fps`: as long in seconds as its 64 frames at
    20 fps (63 / 20 = 3.15 s), round(3.15 fps) + 1: 64 at 20 fps, 95 at 30, 190 at 60."""
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps must be finite and > 0, got {fps}")
    return max(2, int(round(WINDOW_SECONDS * fps)) + 1)


def window_stride(fps: float) -> int:
    """A quarter of the window (16 frames at 20 fps, 24 at 30, 47 at 60)."""
    return max(1, int(round((window_frames(fps) - 1) / 4.0)))


def sequence_windows(frames: int, touch: int, fps: float = 20.0) -> List[Tuple[int, int]]:
    """(first, last) frame, within the sequence and both included, of every inbetweener window: the
    approach [0, touch], the manipulation [touch, last], and the paper's overlapping windows scaled
    to time (`window_frames(fps)` frames every `window_stride(fps)`, when the sequence is that
    long); duplicates once. Any window of two or more frames is used: the targets are interpolated
    at the drawn tau (`inbetween_targets`), so the frame count between its ends is free."""
    frames, touch = int(frames), int(touch)
    out = []
    if touch >= 1:
        out.append((0, touch))
    if frames - 1 > touch:
        out.append((touch, frames - 1))
    for start, end in windows(frames, window_frames(fps), window_stride(fps)):
        out.append((start, end - 1))
    unique, seen = [], set()
    for w in out:
        if w not in seen:
            seen.add(w)
            unique.append(w)
    return unique


def nearest_point(x: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
    """Index of the nearest of `points` [N, 3] for each of x [K, 3]: argmin of |p|^2 - 2 x.p."""
    return ((points * points).sum(-1)[None, :] - 2.0 * x @ points.T).argmin(-1)


def bps_features(points: torch.Tensor, R_o: torch.Tensor, basis: torch.Tensor) -> torch.Tensor:
    """toho_ref.modules.bps_encode (the engine's BPS: object-local points turned by R_o, the basis
    not rotated), found by a matrix product and then measured exactly: [K]."""
    rotated = points @ R_o.transpose(-1, -2)
    nearest = rotated[nearest_point(basis, rotated)]
    return torch.linalg.norm(basis - nearest, dim=-1)


# --- the builder -----------------------------------------------------------------------------------

def _sha1_file(path) -> str:
    h = hashlib.sha1()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def cache_key(data_path, body_path, basis: torch.Tensor, rh2obj_points: int) -> str:
    h = hashlib.sha1()
    for part in (_sha1_file(data_path), _sha1_file(body_path), str(SAMPLES_VERSION), str(rh2obj_points)):
        h.update(part.encode())
    h.update(basis.detach().to(torch.float32).contiguous().numpy().tobytes())
    return h.hexdigest()[:12]


def build_samples(data_path, body_path, body: Body, basis: torch.Tensor, rh2obj_points: int = 99,
                  cache: bool = True, log=None) -> Dict:
    """The samples dict (see `_build`), from the cache when it is current."""
    log = log or (lambda text: print(text, file=sys.stderr))
    key = cache_key(data_path, body_path, basis, rh2obj_points)
    cache_path = f"{os.path.splitext(str(data_path))[0]}.{key}.samples.pt"
    if cache and os.path.exists(cache_path):
        try:
            samples = torch.load(cache_path)
            if samples.get("key") == key:
                log(f"samples: {cache_path} (cached)")
                return samples
        except Exception as e:  # noqa: BLE001 - a broken cache is rebuilt
            log(f"samples: ignoring unreadable cache {cache_path}: {e}")
    samples = _build(load_sequences(data_path), body, basis, rh2obj_points, log)
    samples["key"] = key
    if cache:
        tmp = cache_path + ".tmp"
        try:
            torch.save(samples, tmp)
            os.replace(tmp, cache_path)
            log(f"samples: wrote {cache_path}")
        except OSError as e:
            log(f"samples: cannot write the cache {cache_path}: {e}")
    return samples


def _build(d: Dict[str, np.ndarray], body: Body, basis: torch.Tensor, rh2obj_points: int, log) -> Dict:
    f64 = torch.float64
    body64 = Body(**{k: (v.to(f64) if torch.is_tensor(v) and v.is_floating_point() else v)
                     for k, v in body.__dict__.items()})
    S, F = len(d["seq_start"]), len(d["poses"])
    K = len(d["tasks"])
    fps = float(d["fps"])
    start = torch.as_tensor(d["seq_start"])
    frames = torch.as_tensor(d["seq_frames"])
    touch = torch.as_tensor(d["touch_frame"])
    task = torch.as_tensor(d["task"])
    betas = torch.as_tensor(d["betas"], dtype=f64)
    J0 = rest_joints(body64, betas)[:, 0]                                           # [S, 3]
    # No float64 copy of every frame's pose (1 GB as float32 for 1.5 M frames): the float64 work
    # gathers the frames it needs.
    poses = torch.as_tensor(d["poses"], dtype=torch.float32)
    rotations = lambda ids: axis_angle_to_matrix(poses[ids].to(f64).reshape(-1, JOINTS, 3))
    trans = torch.as_tensor(d["trans"], dtype=f64)
    o_aa = torch.as_tensor(d["object_orient"])
    o_R = lambda ids: axis_angle_to_matrix(o_aa[ids].to(f64))
    o_t_all = torch.as_tensor(d["object_transl"], dtype=f64)
    frame_seq = torch.zeros(F, dtype=torch.long)
    for s in range(S):  # frames not in a sequence keep 0 and are never used
        frame_seq[start[s]:start[s] + frames[s]] = s

    # Canonical frame of every sequence, from its frame 0 (generator.cpp `prepare`).
    root0 = rotations(start)[:, 0]
    canon = frame_from_start(root0, J0, trans[start])

    # Object sampler: condition [onehot(task), beta, t_o_init, r_o_init], target t_off, r_off.
    last = start + frames - 1
    R_init, t_init = object_to_frame(canon, o_R(start), o_t_all[start])
    R_final, t_final = object_to_frame(canon, o_R(last), o_t_all[last])
    onehot = torch.nn.functional.one_hot(task, K).to(f64)
    R_off = R_final @ R_init.transpose(-1, -2)
    object_sampler = {
        "cond": torch.cat([onehot, betas, t_init, matrix_to_rot6d(R_init)], -1),
        "t_off": t_final - t_init, "R_off": R_off, "r_off": matrix_to_rot6d(R_off),
        "seq": torch.arange(S),
    }

    # Goal net: touch at touch_frame, the task at the last frame.
    seq2 = torch.cat([torch.arange(S), torch.arange(S)])
    gframe = torch.cat([start + touch, last])
    goal_task = torch.cat([torch.zeros(S, dtype=torch.long), 1 + task])
    c2 = canon[seq2]
    R_local = rotations(gframe)
    R_c = pose_to_frame(c2, R_local)
    t_c = transl_to_frame(c2, trans[gframe], J0[seq2])
    oR_c, ot_c = object_to_frame(c2, o_R(gframe), o_t_all[gframe])
    b2 = betas[seq2]
    rh_ids = right_hand_vertices(body64, rh2obj_points)
    surf_ids = goal_vertices(body64)
    with torch.no_grad():
        rh = vertex_positions(body64, b2, R_c, t_c, rh_ids)             # [2S, 99, 3], canonical
        surf = vertex_positions(body64, b2, R_c, t_c, surf_ids)         # [2S, 414, 3]
        _, G, _ = forward_kinematics(body64, b2, R_c, t_c)
    points = torch.as_tensor(d["object_points"], dtype=f64)
    obj_index = torch.as_tensor(d["object"])[seq2]
    bps, rh2obj = [], []
    for i in range(2 * S):
        p = points[obj_index[i]]
        bps.append(bps_features(p, oR_c[i], basis.to(f64)))
        world = p @ oR_c[i].T + ot_c[i]
        rh2obj.append(world[nearest_point(rh[i], world)] - rh[i])  # vertex -> its nearest object point
    goal_net = {
        "seq": seq2, "betas": b2, "t_o": ot_c, "bps": torch.stack(bps),
        "onehot": torch.nn.functional.one_hot(goal_task, K + 1).to(f64),
        "R": R_c, "pose": matrix_to_rot6d(R_c).reshape(2 * S, -1), "transl": t_c,
        "rh2obj": torch.stack(rh2obj), "head": G[:, HEAD_JOINT, :, 2],  # head joint's R e_z (facing)
        "verts": surf,
    }

    # Inbetweener windows: (sequence, first frame, last frame), each in its own segment frame
    # (cpu_segment_keyframes) made from its first frame; the keyframes are exact frames (tau 0, 1).
    w_seq, w_first, w_last = [], [], []
    for s in range(S):
        for a, b in sequence_windows(int(frames[s]), int(touch[s]), fps):
            w_seq.append(s)
            w_first.append(int(start[s]) + a)
            w_last.append(int(start[s]) + b)
    if not w_seq:
        raise ValueError("no sequence has a window of two or more frames: the inbetweener has no training window")
    w_seq, first, final = torch.as_tensor(w_seq), torch.as_tensor(w_first), torch.as_tensor(w_last)
    R_first, R_last = rotations(first), rotations(final)
    seg = frame_from_start(R_first[:, 0], J0[w_seq], trans[first])
    key_R = torch.stack([pose_to_frame(seg, R_first), pose_to_frame(seg, R_last)], 1)
    key_t = torch.stack([transl_to_frame(seg, trans[first], J0[w_seq]), transl_to_frame(seg, trans[final], J0[w_seq])], 1)
    inbetween = {
        "seq": w_seq, "first": first, "last": final, "frame": seg.packed(),
        "theta_1": matrix_to_rot6d(key_R[:, 0]).reshape(len(w_seq), -1),
        "theta_T": matrix_to_rot6d(key_R[:, 1]).reshape(len(w_seq), -1),
        "t_1": key_t[:, 0], "t_T": key_t[:, 1],
    }

    # Frame tables (float32): world markers by FK + LBS in float64, in chunks.
    markers = torch.zeros(F, body.marker_vertices.numel(), 3, dtype=torch.float32)
    with torch.no_grad():
        for a in range(0, F, 4096):
            b = min(F, a + 4096)
            ids = torch.arange(a, b)
            markers[a:b] = marker_positions(body64, betas[frame_seq[a:b]], rotations(ids), trans[a:b]).float()
    frame_tables = {
        "poses": poses, "trans": trans, "markers": markers,
        "contacts": torch.as_tensor(d["contacts"], dtype=torch.float32),
    }
    f32 = lambda table: {k: (v.to(torch.float32) if v.is_floating_point() else v) for k, v in table.items()}
    log(f"samples: {S} sequences, {2 * S} goal samples, {len(w_seq)} inbetween windows, {F} frames")
    return {
        "version": SAMPLES_VERSION, "source": str(d["source"]), "tasks": [str(t) for t in d["tasks"]],
        "sequences": S, "fps": fps,
        "betas": betas.to(torch.float32), "pelvis": J0.to(torch.float32),
        "rh_vertices": rh_ids, "goal_vertices": surf_ids,
        "object_sampler": f32(object_sampler), "goal_net": f32(goal_net), "inbetween": f32(inbetween),
        "frames": f32(frame_tables),
    }


# --- per-batch targets of the inbetweener ----------------------------------------------------------

def frame_rotations(samples: Dict) -> torch.Tensor:
    """Local joint rotations of every frame [F, 55, 3, 3] (float32, 2 KB a frame), made on first
    use and kept in memory, not in the cache file: the batches gather them."""
    fr = samples["frames"]
    if "R" not in fr:
        F = len(fr["poses"])
        R = torch.empty(F, JOINTS, 3, 3)
        for a in range(0, F, 8192):
            R[a:a + 8192] = axis_angle_to_matrix(fr["poses"][a:a + 8192].reshape(-1, JOINTS, 3))
        fr["R"] = R
    return fr["R"]


def frame_positions(samples: Dict, ids: torch.Tensor, tau: torch.Tensor):
    """Where tau [B, T] of windows `ids` falls in the frame tables: x = first + tau (last - first),
    i0 = floor(x), w = x - i0, i1 = min(i0 + 1, last). Computed in float64 relative to `first`
    (float32 cannot hold a frame index of millions to a fraction of a frame); x within SNAP of a
    whole frame is that frame (a float32 tau k / n times n is k only to about 1e-5). Returns (i0,
    i1, w) [B, T] (long, long, float32); w = 0 wherever tau hits a frame, tau 0 and 1 included."""
    w = samples["inbetween"]
    first, last = w["first"][ids][:, None], w["last"][ids][:, None]
    x = tau.to(torch.float64) * (last - first).to(torch.float64)
    nearest = torch.round(x)
    x = torch.where((x - nearest).abs() < SNAP, nearest, x)
    i = torch.clamp(torch.floor(x), min=0).to(torch.long)
    i0 = torch.minimum(first + i, last)
    frac = torch.clamp(x - i.to(torch.float64), 0.0, 1.0)
    frac = torch.where(i0 == last, torch.zeros_like(frac), frac)
    return i0, torch.minimum(i0 + 1, last), frac.to(torch.float32)


def _lerp(table: torch.Tensor, i0: torch.Tensor, i1: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
    a, b = table[i0], table[i1]
    w = w.reshape(w.shape + (1,) * (a.dim() - w.dim()))
    return a + w * (b - a)


def inbetween_targets(samples: Dict, ids: torch.Tensor, tau: torch.Tensor,
                      keys=("R", "t", "markers", "contacts")) -> Dict[str, torch.Tensor]:
    """The ground truth of windows `ids` at tau [B, T], in their segment frames, interpolated
    between the data set's frames (`frame_positions`): local rotations R [B, T, 55, 3, 3] (root
    turned), transl t [B, T, 3], markers [B, T, M, 3], contacts [B, T, 8] (in [0, 1]).

    Everything is lerped, the rotation matrices too: for an angle step theta between the two
    frames the lerp's matrix is off the rotation by about theta^2 / 8 at worst (half-way: the
    chord's midpoint is cos(theta / 2) of the arc's), 1e-3 for a joint turning at 5 rad/s at 60
    fps. `keys` picks what to gather (the acceleration term needs only the markers)."""
    w, fr = samples["inbetween"], samples["frames"]
    i0, i1, frac = frame_positions(samples, ids, tau)
    T = tau.shape[1]
    seg = Frame.unpack(w["frame"][ids])
    out = {}
    if "R" in keys:
        out["R"] = pose_to_frame(seg.expand(T), _lerp(frame_rotations(samples), i0, i1, frac))
    if "t" in keys:
        pelvis = samples["pelvis"][w["seq"][ids]]             # [B, 3]
        out["t"] = transl_to_frame(seg.expand(T), _lerp(fr["trans"], i0, i1, frac), pelvis[:, None, :])
    if "markers" in keys:
        out["markers"] = points_to_frame(seg.expand(T, 1), _lerp(fr["markers"], i0, i1, frac))
    if "contacts" in keys:
        out["contacts"] = _lerp(fr["contacts"], i0, i1, frac)
    return out
