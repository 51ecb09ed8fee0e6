"""Small random-but-valid inputs for tests and smoke runs: a toy body npz (the layout of
`toho body --npz`, 55 joints, a few vertices per joint) and a toy sequence data set (the layout
of docs/TRAINING.md). The motions are crude (a walk up to the object, then a task-dependent arm
raise with the object rigidly following the right wrist) but every field is consistent: the
object is static until the touch frame, contacts come from the foot markers' height."""
from __future__ import annotations

import math
from typing import Dict, Sequence

import numpy as np
import torch

from .body import (FOOT_MARKERS, JOINTS, axis_angle_to_matrix, forward_kinematics, load_body, marker_positions,
                   matrix_to_axis_angle)

PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15, 15, 20, 25, 26, 20,
           28, 29, 20, 31, 32, 20, 34, 35, 20, 37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50, 21, 52, 53]
MARKER_NAMES = ("right_palm,right_thumb_tip,right_index_tip,right_middle_tip,right_ring_tip,right_pinky_tip,"
                "left_heel,right_heel,left_big_toe,right_big_toe,left_small_toe,right_small_toe,left_ball,right_ball")


def write_toy_body(path, vertices_per_joint: int = 8, seed: int = 0) -> None:
    """A toy body: joints on a random tree around a standing pelvis, `vertices_per_joint`
    vertices rigidly skinned to each joint (so joints 21 and 40..54 own 16 x 8 = 128 right-hand
    vertices, enough for 99 rh2obj points)."""
    rs = np.random.RandomState(seed)
    J = np.zeros((JOINTS, 3))
    J[0] = [0.0, 0.9, 0.0]
    for j in range(1, JOINTS):
        d = rs.normal(size=3)
        J[j] = J[PARENTS[j]] + 0.08 * d / np.linalg.norm(d)
    J[[7, 8, 10, 11], 1] = [0.08, 0.08, 0.02, 0.02]  # ankles and feet near the ground
    k = vertices_per_joint
    offsets = rs.uniform(-0.03, 0.03, size=(JOINTS, k, 3))
    v = (J[:, None, :] + offsets).reshape(-1, 3)
    weights = np.repeat(np.eye(JOINTS), k, axis=0)
    markers = [21 * k, 54 * k, 42 * k, 45 * k, 51 * k, 48 * k, 7 * k, 8 * k, 10 * k, 11 * k, 10 * k + 1, 11 * k + 1,
               10 * k + 2, 11 * k + 2]
    faces = np.stack([np.arange(0, len(v) - 2), np.arange(1, len(v) - 1), np.arange(2, len(v))], 1)
    np.savez(path, v_template=v.astype(np.float32), faces=faces.astype(np.uint32),
             shapedirs=(0.005 * rs.normal(size=(len(v), 3, 10))).astype(np.float32),
             weights=weights.astype(np.float32), joint_template=J.astype(np.float32),
             joint_shapedirs=(0.005 * rs.normal(size=(JOINTS, 3, 10))).astype(np.float32),
             parents=np.asarray(PARENTS, dtype=np.int32), marker_vertices=np.asarray(markers, dtype=np.uint32),
             marker_names=np.asarray(MARKER_NAMES), gender=np.asarray("neutral"), name=np.asarray("toy"))


def _yaw_aa(psi: np.ndarray) -> np.ndarray:
    return np.stack([np.zeros_like(psi), psi, np.zeros_like(psi)], -1)


def _smooth(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def make_toy_sequences(body_path, tasks: Sequence[str], sequences: int = 8, frames: int = 127, touch: int = 63,
                       objects: int = 3, seed: int = 0) -> Dict[str, np.ndarray]:
    """The arrays of a sequence data set (docs/TRAINING.md) with `sequences` sequences."""
    rs = np.random.RandomState(seed)
    body = load_body(body_path, torch.float64)
    points = []
    for o in range(objects):
        p = rs.normal(size=(2048, 3))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        points.append(p * rs.uniform(0.03, 0.08, size=3))
    poses, trans, otrans, oorient, contacts = [], [], [], [], []
    betas_all, task_all, obj_all = [], [], []
    u = np.arange(frames, dtype=np.float64)
    for s in range(sequences):
        task = s % len(tasks)
        betas = 0.3 * rs.normal(size=10)
        psi0 = rs.uniform(-math.pi, math.pi)
        p0 = rs.uniform(-1, 1, size=2)
        psi = psi0 + rs.uniform(-0.5, 0.5)
        goal_dir = np.array([math.sin(psi), math.cos(psi)])
        dist = rs.uniform(0.8, 1.5)
        obj_xz = p0 + dist * goal_dir
        stop_xz = obj_xz - 0.45 * goal_dir
        a = _smooth(u / touch)                        # approach progress
        m = _smooth((u - touch) / (frames - 1 - touch))  # manipulation progress
        xz = p0[None] + a[:, None] * (stop_xz - p0)[None]
        heading = psi0 + a * (psi - psi0)
        pose = np.zeros((frames, JOINTS, 3))
        pose[:, 0] = _yaw_aa(heading)
        phase = 2 * math.pi * u / 32 + rs.uniform(0, 2 * math.pi)
        walk = (1 - a) * a * 4  # sway only while walking
        pose[:, 1, 0] = 0.4 * walk * np.sin(phase)
        pose[:, 2, 0] = -0.4 * walk * np.sin(phase)
        pose[:, 4, 0] = 0.3 * walk * (1 + np.sin(phase))
        pose[:, 5, 0] = 0.3 * walk * (1 - np.sin(phase))
        pose[:, 3, 1] = 0.1 * np.sin(2 * math.pi * u / 50 + rs.uniform(0, 6))
        reach = _smooth((u - touch + 20) / 20)
        pose[:, 17, 2] = -0.5 * reach - (0.3 + 0.4 * task / max(1, len(tasks) - 1)) * m  # right shoulder
        pose[:, 19, 1] = 0.4 * reach + 0.3 * m * (task % 2)                                  # right elbow
        pose[:, 9, 1] = 0.2 * m * (task % 3 - 1)                                             # spine twist
        pose[:, 40:55, 2] = 0.3 * _smooth((u - touch + 5) / 5)[:, None]                       # fingers close
        pose += 0.01 * rs.normal(size=pose.shape)
        b = torch.as_tensor(betas)[None].expand(frames, -1)
        R = axis_angle_to_matrix(torch.as_tensor(pose))
        J0 = (body.joint_template[0] + body.joint_shapedirs[0] @ torch.as_tensor(betas)).numpy()
        t = np.zeros((frames, 3))
        t[:, 0], t[:, 2] = xz[:, 0] - J0[0], xz[:, 1] - J0[2]
        with torch.no_grad():
            feet = marker_positions(body, b, R, torch.as_tensor(t))[:, FOOT_MARKERS].numpy()
            t[:, 1] = -feet[..., 1].min()  # the lowest foot marker on the ground
            P, G, _ = forward_kinematics(body, b, R, torch.as_tensor(t))
        P, G = P.numpy(), G.numpy()
        feet[..., 1] += t[:, 1:2]
        # The object: on the table (y 0.8) in front of the stop point, then rigid with the wrist.
        o_rot0 = axis_angle_to_matrix(torch.as_tensor(_yaw_aa(np.array(rs.uniform(-math.pi, math.pi))))).numpy()
        o_t0 = np.array([obj_xz[0], 0.8, obj_xz[1]])
        o_R = np.repeat(o_rot0[None], frames, 0)
        o_t = np.repeat(o_t0[None], frames, 0)
        rel = G[:, 21] @ G[touch, 21].T
        o_R[touch:] = rel[touch:] @ o_rot0
        o_t[touch:] = P[touch:, 21] + np.einsum("fij,j->fi", rel[touch:], o_t0 - P[touch, 21])
        poses.append(pose.reshape(frames, -1))
        trans.append(t)
        otrans.append(o_t)
        oorient.append(matrix_to_axis_angle(o_R))
        contacts.append((feet[..., 1] < feet[..., 1].min() + 0.03).astype(np.uint8))
        betas_all.append(betas)
        task_all.append(task)
        obj_all.append(s % objects)
    S = sequences
    return {
        "format": np.asarray("toho-sequences"), "version": np.asarray(1, dtype=np.int64),
        "source": np.asarray(f"toho_train.toy_data seed {seed}"), "fps": np.asarray(30.0),
        "tasks": np.asarray(list(tasks)), "objects": np.asarray([f"toy{o}@1.00" for o in range(objects)]),
        "object_points": np.stack(points).astype(np.float32),
        "seq_start": np.arange(S, dtype=np.int64) * frames, "seq_frames": np.full(S, frames, dtype=np.int64),
        "touch_frame": np.full(S, touch, dtype=np.int64), "task": np.asarray(task_all, dtype=np.int64),
        "object": np.asarray(obj_all, dtype=np.int64), "betas": np.stack(betas_all).astype(np.float32),
        "poses": np.concatenate(poses).astype(np.float32), "trans": np.concatenate(trans).astype(np.float32),
        "object_transl": np.concatenate(otrans).astype(np.float32),
        "object_orient": np.concatenate(oorient).astype(np.float32),
        "contacts": np.concatenate(contacts),
    }


def write_toy_dataset(path, body_path, tasks: Sequence[str], **kwargs) -> None:
    np.savez(path, **make_toy_sequences(body_path, tasks, **kwargs))
