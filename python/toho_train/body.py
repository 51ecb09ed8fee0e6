"""The body model as the training scripts need it: a differentiable FK and LBS of the rig the
engine uses, read from `toho body --npz FILE` (the procedural body or a SMPL-X file, joints
already regressed). Shapes: betas [B, 10], local rotations [B, 55, 3, 3], transl [B, 3]."""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

import numpy as np
import torch

JOINTS = 55
HAND_MARKERS = slice(0, 6)   # right palm, thumb, index, middle, ring, pinky tips
FOOT_MARKERS = slice(6, 14)  # L/R heel, L/R big toe, L/R small toe, L/R ball


@dataclass
class Body:
    name: str
    v_template: torch.Tensor       # [V, 3]
    shapedirs: torch.Tensor        # [V, 3, S]
    posedirs: Optional[torch.Tensor]  # [V, 3, 486] or None
    weights: torch.Tensor          # [V, 55]
    joint_template: torch.Tensor   # [55, 3]
    joint_shapedirs: torch.Tensor  # [55, 3, S]
    parents: List[int]
    faces: np.ndarray              # [T, 3]
    marker_vertices: torch.Tensor  # [M] long
    marker_names: List[str]

    @property
    def vertex_count(self) -> int:
        return self.v_template.shape[0]


def load_body(path, dtype=torch.float32) -> Body:
    """Reads a body npz written by `toho body --npz`; ValueError names a missing key."""
    with np.load(path, allow_pickle=False) as d:
        need = ["v_template", "faces", "shapedirs", "weights", "joint_template", "joint_shapedirs", "parents",
                "marker_vertices", "marker_names"]
        for key in need:
            if key not in d:
                raise ValueError(f"{path}: key '{key}' is missing (write it with `toho body --npz`)")
        t = lambda a: torch.as_tensor(np.asarray(a, dtype=np.float64)).to(dtype)
        parents = [int(p) for p in d["parents"]]
        if len(parents) != JOINTS or parents[0] != -1 or any(not 0 <= parents[j] < j for j in range(1, JOINTS)):
            raise ValueError(f"{path}: parents must list 55 joints in parent order")
        return Body(
            name=str(d["name"]) if "name" in d else str(path),
            v_template=t(d["v_template"]), shapedirs=t(d["shapedirs"]),
            posedirs=t(d["posedirs"]) if "posedirs" in d else None,
            weights=t(d["weights"]), joint_template=t(d["joint_template"]),
            joint_shapedirs=t(d["joint_shapedirs"]), parents=parents, faces=np.asarray(d["faces"]),
            marker_vertices=torch.as_tensor(np.asarray(d["marker_vertices"], dtype=np.int64)),
            marker_names=str(d["marker_names"]).split(","))


def rest_joints(body: Body, betas: torch.Tensor) -> torch.Tensor:
    """[B, 10] -> rest joint positions [B, 55, 3]."""
    return body.joint_template + torch.einsum("jcs,bs->bjc", body.joint_shapedirs, betas)


def _levels(parents):
    """Joints grouped by depth in the tree: each group's parents are all in earlier groups."""
    depth = [0] * len(parents)
    for j in range(1, len(parents)):
        depth[j] = depth[parents[j]] + 1
    return [[j for j in range(len(parents)) if depth[j] == d] for d in range(1, max(depth) + 1)]


def forward_kinematics(body: Body, betas: torch.Tensor, rotations: torch.Tensor, transl: torch.Tensor):
    """-> (joint positions [B, 55, 3] with transl, global rotations [B, 55, 3, 3], rest joints).
    One batched product per tree level (11 for SMPL-X) instead of one per joint; the joints are
    unbound once, since indexing one joint at a time out of a [B, 55, 3, 3] tensor makes autograd
    build a full-size zero tensor per joint in the backward pass (most of a training step)."""
    J = rest_joints(body, betas)
    parents = body.parents
    bone = J[:, 1:] - J[:, parents[1:]]  # joint j's offset from its parent at bone[:, j - 1]
    G = [None] * JOINTS
    P = [None] * JOINTS
    G[0], P[0] = rotations[:, 0], J[:, 0]
    R = rotations.unbind(1)
    for level in _levels(parents):
        par = [parents[j] for j in level]
        Gp = torch.stack([G[p] for p in par], 1)                       # [B, n, 3, 3]
        Gl = Gp @ torch.stack([R[j] for j in level], 1)
        Pl = torch.stack([P[p] for p in par], 1) + (Gp @ bone[:, [j - 1 for j in level], :, None])[..., 0]
        for k, j in enumerate(level):
            G[j], P[j] = Gl[:, k], Pl[:, k]
    return torch.stack(P, 1) + transl[:, None, :], torch.stack(G, 1), J


def vertex_positions(body: Body, betas: torch.Tensor, rotations: torch.Tensor, transl: torch.Tensor,
                     vertex_ids: Optional[torch.Tensor] = None) -> torch.Tensor:
    """LBS of the given vertices (all when None) -> [B, n, 3], as the engine's rig: shape blend,
    pose correctives, then sum_j w_j (G_j (v - J_j) + P_j) + transl."""
    ids = torch.arange(body.vertex_count) if vertex_ids is None else vertex_ids
    v = body.v_template[ids] + torch.einsum("vcs,bs->bvc", body.shapedirs[ids], betas)
    if body.posedirs is not None:
        eye = torch.eye(3, dtype=rotations.dtype)
        features = (rotations[:, 1:] - eye).reshape(rotations.shape[0], -1)
        v = v + torch.einsum("vcp,bp->bvc", body.posedirs[ids], features)
    P, G, J = forward_kinematics(body, betas, rotations, torch.zeros_like(transl))
    w = body.weights[ids]
    offset = P - (G @ J[..., None])[..., 0]
    # Blend the joint transforms first (n x 12 per frame), then apply them once.
    A = torch.einsum("vj,bjcd->bvcd", w, G)
    o = torch.einsum("vj,bjc->bvc", w, offset)
    return (A @ v[..., None])[..., 0] + o + transl[:, None, :]


def marker_positions(body: Body, betas, rotations, transl) -> torch.Tensor:
    """The 14 markers (6 right hand, 8 foot) and the extras -> [B, M, 3]."""
    return vertex_positions(body, betas, rotations, transl, body.marker_vertices)


# --- rotations ----------------------------------------------------------------------------------

def axis_angle_to_matrix(aa: torch.Tensor) -> torch.Tensor:
    """[..., 3] -> [..., 3, 3] (Rodrigues; stable at 0)."""
    angle = torch.linalg.norm(aa, dim=-1, keepdim=True)
    safe = torch.where(angle > 1e-8, angle, torch.ones_like(angle))
    k = aa / safe
    x, y, z = k.unbind(-1)
    zero = torch.zeros_like(x)
    K = torch.stack([zero, -z, y, z, zero, -x, -y, x, zero], -1).reshape(*aa.shape[:-1], 3, 3)
    s, c = torch.sin(angle)[..., None], torch.cos(angle)[..., None]
    eye = torch.eye(3, dtype=aa.dtype).expand(K.shape)
    R = eye + s * K + (1 - c) * (K @ K)
    small = (angle < 1e-8)[..., None]
    return torch.where(small, eye + _skew(aa), R)


def _skew(v: torch.Tensor) -> torch.Tensor:
    x, y, z = v.unbind(-1)
    zero = torch.zeros_like(x)
    return torch.stack([zero, -z, y, z, zero, -x, -y, x, zero], -1).reshape(*v.shape[:-1], 3, 3)


def matrix_to_axis_angle(R: np.ndarray) -> np.ndarray:
    """numpy [..., 3, 3] -> [..., 3], robust near 0 and pi."""
    R = np.asarray(R, dtype=np.float64)
    q = matrix_to_quaternion(R)
    w = np.clip(q[..., 0], -1.0, 1.0)
    xyz = q[..., 1:]
    s = np.linalg.norm(xyz, axis=-1)
    angle = 2.0 * np.arctan2(s, w)
    scale = np.where(s > 1e-12, angle / np.maximum(s, 1e-12), 2.0)
    return xyz * scale[..., None]


def matrix_to_quaternion(R: np.ndarray) -> np.ndarray:
    """numpy [..., 3, 3] -> [..., 4] (w, x, y, z), w >= 0; vectorized Shepperd: each matrix
    uses the candidate with the largest diagonal term, which keeps the division well away from 0."""
    R = np.asarray(R, dtype=np.float64)
    m = R.reshape(-1, 3, 3)
    r00, r11, r22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    cand = np.stack([
        np.stack([1 + r00 + r11 + r22, m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]], -1),
        np.stack([m[:, 2, 1] - m[:, 1, 2], 1 + r00 - r11 - r22, m[:, 0, 1] + m[:, 1, 0], m[:, 0, 2] + m[:, 2, 0]], -1),
        np.stack([m[:, 0, 2] - m[:, 2, 0], m[:, 0, 1] + m[:, 1, 0], 1 - r00 + r11 - r22, m[:, 1, 2] + m[:, 2, 1]], -1),
        np.stack([m[:, 1, 0] - m[:, 0, 1], m[:, 0, 2] + m[:, 2, 0], m[:, 1, 2] + m[:, 2, 1], 1 - r00 - r11 + r22], -1),
    ], 1)  # [n, 4 candidates, 4]
    best = np.argmax(np.stack([1 + r00 + r11 + r22, 1 + r00 - r11 - r22, 1 - r00 + r11 - r22, 1 - r00 - r11 + r22], -1), -1)
    q = cand[np.arange(m.shape[0]), best]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(q[:, :1] < 0, -q, q)
    return q.reshape(*R.shape[:-2], 4)


def axis_angle_to_matrix_np(aa: np.ndarray) -> np.ndarray:
    """numpy [..., 3] -> [..., 3, 3]."""
    return axis_angle_to_matrix(torch.as_tensor(np.asarray(aa, dtype=np.float64))).numpy()
