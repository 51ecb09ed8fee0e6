"""Training samples of the three networks from a sequence data set (docs/TRAINING.md, "The
sequence data set"; docs/TRAINING.md "Training" says what each sample is).

Everything a network sees is built here once, in float64 and then stored as float32, in the
frames the engine uses (frames.py): the object sampler's and the goal net's in the sequence's
canonical frame (from its frame 0), the inbetweener's keyframes in their window's own frame. The
per-step work left for the training loops is the networks, the post-processing and the FK/LBS of
the predictions; the inbetweener's per-frame targets are gathered per batch from frame tables
(the frames' local rotations, transl, world markers), so memory grows with the frames, not with
the windows (which overlap four times).

`build_samples` caches its result next to the data set (`<data>.<key>.samples.pt`); the key
hashes the data set, the body, the BPS basis and this file's SAMPLES_VERSION."""
from __future__ import annotations

import hashlib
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

SAMPLES_VERSION = 1
WINDOW = 64          # inbetweener training frames (the paper's T)
STRIDE = 16          # the paper's window step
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

def segment_window(length: int, size: int = WINDOW) -> Optional[Tuple[np.ndarray, np.ndarray]]:
    """A whole segment of `length` frames as one training window of `size` frames: all frames when
    length == size, else `size` frames evenly spaced over it with their true tau (the INR is
    continuous in tau); None when the segment is shorter than the window."""
    if length == size:
        return np.arange(size), np.linspace(0.0, 1.0, size)
    if length < size:
        return None
    idx = np.round(np.linspace(0, length - 1, size)).astype(np.int64)
    return idx, idx / (length - 1.0)


def sequence_windows(frames: int, touch: int) -> List[Tuple[np.ndarray, np.ndarray]]:
    """(frame indices within the sequence, tau) of every inbetweener window: the approach
    [0, touch], the manipulation [touch, last], and the paper's stride-16 windows; duplicates once."""
    out, seen = [], set()
    approach = segment_window(touch + 1)
    if approach is not None:
        out.append(approach)
    manipulation = segment_window(frames - touch)
    if manipulation is not None:
        out.append((manipulation[0] + touch, manipulation[1]))
    for start, end in windows(frames, WINDOW, STRIDE):
        out.append((np.arange(start, end), np.linspace(0.0, 1.0, WINDOW)))
    unique = []
    for idx, tau in out:
        key = tuple(idx.tolist())
        if key not in seen:
            seen.add(key)
            unique.append((idx, tau))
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
    start = torch.as_tensor(d["seq_start"])
    frames = torch.as_tensor(d["seq_frames"])
    touch = torch.as_tensor(d["touch_frame"])
    task = torch.as_tensor(d["task"])
    betas = torch.as_tensor(d["betas"], dtype=f64)
    J0 = rest_joints(body64, betas)[:, 0]                                           # [S, 3]
    aa = torch.as_tensor(d["poses"], dtype=f64).reshape(F, JOINTS, 3)
    trans = torch.as_tensor(d["trans"], dtype=f64)
    o_R_all = axis_angle_to_matrix(torch.as_tensor(d["object_orient"], dtype=f64))  # [F, 3, 3]
    o_t_all = torch.as_tensor(d["object_transl"], dtype=f64)
    frame_seq = torch.zeros(F, dtype=torch.long)
    for s in range(S):  # frames not in a sequence keep 0 and are never used
        frame_seq[start[s]:start[s] + frames[s]] = s

    # Canonical frame of every sequence, from its frame 0 (generator.cpp `prepare`).
    root0 = axis_angle_to_matrix(aa[start, 0])
    canon = frame_from_start(root0, J0, trans[start])

    # Object sampler: condition [onehot(task), beta, t_o_init, r_o_init], target t_off, r_off.
    last = start + frames - 1
    R_init, t_init = object_to_frame(canon, o_R_all[start], o_t_all[start])
    R_final, t_final = object_to_frame(canon, o_R_all[last], o_t_all[last])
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
    R_local = axis_angle_to_matrix(aa[gframe])
    R_c = pose_to_frame(c2, R_local)
    t_c = transl_to_frame(c2, trans[gframe], J0[seq2])
    oR_c, ot_c = object_to_frame(c2, o_R_all[gframe], o_t_all[gframe])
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

    # Inbetweener windows, each in its own segment frame (cpu_segment_keyframes).
    w_seq, w_idx, w_tau = [], [], []
    for s in range(S):
        for idx, tau in sequence_windows(int(frames[s]), int(touch[s])):
            w_seq.append(s)
            w_idx.append(torch.as_tensor(idx) + start[s])
            w_tau.append(torch.as_tensor(tau))
    if not w_seq:
        raise ValueError(f"no sequence has {WINDOW} frames: the inbetweener has no training window")
    w_seq = torch.as_tensor(w_seq)
    w_idx = torch.stack(w_idx)
    first, final = w_idx[:, 0], w_idx[:, -1]
    R_first = axis_angle_to_matrix(aa[first])
    seg = frame_from_start(R_first[:, 0], J0[w_seq], trans[first])
    key_R = torch.stack([pose_to_frame(seg, R_first), pose_to_frame(seg, axis_angle_to_matrix(aa[final]))], 1)
    key_t = torch.stack([transl_to_frame(seg, trans[first], J0[w_seq]), transl_to_frame(seg, trans[final], J0[w_seq])], 1)
    inbetween = {
        "seq": w_seq, "idx": w_idx, "tau": torch.stack(w_tau), "frame": seg.packed(),
        "theta_1": matrix_to_rot6d(key_R[:, 0]).reshape(len(w_seq), -1),
        "theta_T": matrix_to_rot6d(key_R[:, 1]).reshape(len(w_seq), -1),
        "t_1": key_t[:, 0], "t_T": key_t[:, 1],
    }

    # Frame tables: world markers by FK + LBS, in chunks.
    markers = torch.zeros(F, body.marker_vertices.numel(), 3, dtype=f64)
    with torch.no_grad():
        for a in range(0, F, 4096):
            b = min(F, a + 4096)
            markers[a:b] = marker_positions(body64, betas[frame_seq[a:b]], axis_angle_to_matrix(aa[a:b]), trans[a:b])
    frame_tables = {
        "poses": torch.as_tensor(d["poses"], dtype=torch.float32), "trans": trans, "markers": markers,
        "contacts": torch.as_tensor(d["contacts"], dtype=torch.float32),
    }
    f32 = lambda table: {k: (v.to(torch.float32) if v.is_floating_point() else v) for k, v in table.items()}
    log(f"samples: {S} sequences, {2 * S} goal samples, {len(w_seq)} inbetween windows, {F} frames")
    return {
        "version": SAMPLES_VERSION, "source": str(d["source"]), "tasks": [str(t) for t in d["tasks"]],
        "sequences": S, "fps": float(d["fps"]),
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


def inbetween_targets(samples: Dict, ids: torch.Tensor) -> Dict[str, torch.Tensor]:
    """The target frames of windows `ids` in their segment frames: local rotations R [B, T, 55, 3,
    3] (root turned), transl [B, T, 3], markers [B, T, M, 3], contacts [B, T, 8]."""
    w, fr = samples["inbetween"], samples["frames"]
    idx = w["idx"][ids]                                   # [B, T]
    B, T = idx.shape
    seg = Frame.unpack(w["frame"][ids])
    pelvis = samples["pelvis"][w["seq"][ids]]             # [B, 3]
    R = frame_rotations(samples)[idx]
    return {
        "R": pose_to_frame(seg.expand(T), R),
        "t": transl_to_frame(seg.expand(T), fr["trans"][idx], pelvis[:, None, :]),
        "markers": points_to_frame(seg.expand(T, 1), fr["markers"][idx]),
        "contacts": fr["contacts"][idx],
    }
