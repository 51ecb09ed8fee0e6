"""Numpy forward kinematics over frames and the rotation helpers the motion builders use.
Conventions as the engine (docs/MODEL.md, "Conventions"): y up, the body faces +z, its left is +x;
G_j is joint j's global rotation, so a world bone vector is G_j times its rest vector."""
from __future__ import annotations

import numpy as np

JOINTS = 55
PELVIS, L_HIP, R_HIP, SPINE1, L_KNEE, R_KNEE, SPINE2, L_ANKLE, R_ANKLE, SPINE3 = range(10)
L_FOOT, R_FOOT, NECK, L_COLLAR, R_COLLAR, HEAD, L_SHOULDER, R_SHOULDER = range(10, 18)
L_ELBOW, R_ELBOW, L_WRIST, R_WRIST = range(18, 22)
L_FINGERS = range(25, 37)   # index, middle, pinky, ring: three joints each
L_THUMB = range(37, 40)
R_FINGERS = range(40, 52)
R_THUMB = range(52, 55)


def rot_x(a) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([o, z, z, z, c, -s, z, s, c], -1).reshape(*a.shape, 3, 3)


def rot_y(a) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([c, z, s, z, o, z, -s, z, c], -1).reshape(*a.shape, 3, 3)


def rot_z(a) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([c, -s, z, s, c, z, z, z, o], -1).reshape(*a.shape, 3, 3)


def axis_angle(axis, angle) -> np.ndarray:
    """Rotation about unit `axis` [..., 3] by `angle` [...] -> [..., 3, 3] (Rodrigues)."""
    axis = np.asarray(axis, dtype=np.float64)
    angle = np.asarray(angle, dtype=np.float64)
    x, y, z = axis[..., 0], axis[..., 1], axis[..., 2]
    zero = np.zeros_like(x)
    K = np.stack([zero, -z, y, z, zero, -x, -y, x, zero], -1).reshape(*x.shape, 3, 3)
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def normalize(v, eps=1e-12) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), eps)


def slerp(R0: np.ndarray, R1: np.ndarray, s) -> np.ndarray:
    """Per-element geodesic interpolation of rotations [..., 3, 3] with weights s [...]."""
    s = np.asarray(s, dtype=np.float64)
    D = np.swapaxes(R0, -1, -2) @ R1
    cos = np.clip((np.trace(D, axis1=-2, axis2=-1) - 1) / 2, -1.0, 1.0)
    angle = np.arccos(cos)
    w = np.stack([D[..., 2, 1] - D[..., 1, 2], D[..., 0, 2] - D[..., 2, 0], D[..., 1, 0] - D[..., 0, 1]], -1)
    axis = normalize(w)
    return R0 @ axis_angle(axis, angle * s)


def min_jerk(u) -> np.ndarray:
    """0 -> 1 with zero velocity and acceleration at both ends."""
    u = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
    return u * u * u * (10 - 15 * u + 6 * u * u)


def smoothstep(u) -> np.ndarray:
    u = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
    return u * u * (3 - 2 * u)


class Skeleton:
    """A body's rest joints for one β, and FK over frames."""

    def __init__(self, joint_template: np.ndarray, joint_shapedirs: np.ndarray, parents, betas: np.ndarray):
        self.rest = joint_template + np.einsum("jcs,s->jc", joint_shapedirs, betas)
        self.parents = [int(p) for p in parents]

    def bone(self, child: int) -> np.ndarray:
        return self.rest[child] - self.rest[self.parents[child]]

    def fk(self, local: np.ndarray, transl: np.ndarray, upto: int = JOINTS):
        """local [F, 55, 3, 3], transl [F, 3] -> (positions [F, upto, 3], globals [F, upto, 3, 3]).
        Joints are in parent order, so the first `upto` joints need only themselves."""
        F = local.shape[0]
        G = np.empty((F, upto, 3, 3))
        P = np.empty((F, upto, 3))
        G[:, 0] = local[:, 0]
        P[:, 0] = self.rest[0] + transl
        for j in range(1, upto):
            p = self.parents[j]
            G[:, j] = G[:, p] @ local[:, j]
            P[:, j] = P[:, p] + np.einsum("fij,j->fi", G[:, p], self.bone(j))
        return P, G


def two_bone_ik(root: np.ndarray, target: np.ndarray, pole: np.ndarray, l1: float, l2: float):
    """Mid-joint position of a two-bone chain from `root` reaching `target` [F, 3], bending
    toward `pole` (a direction). Returns (mid [F, 3], end [F, 3], hinge axis [F, 3]); the end is
    the target pulled inside the chain's reach when it is too far or too near."""
    d_vec = target - root
    d = np.linalg.norm(d_vec, axis=-1, keepdims=True)
    u = d_vec / np.maximum(d, 1e-9)
    d = np.clip(d, abs(l1 - l2) + 1e-4, (l1 + l2) * 0.9995)
    v = normalize(pole - np.sum(pole * u, -1, keepdims=True) * u)
    cos_a = np.clip((l1 * l1 + d * d - l2 * l2) / (2 * l1 * d), -1.0, 1.0)
    sin_a = np.sqrt(1 - cos_a * cos_a)
    mid = root + l1 * (cos_a * u + sin_a * v)
    end = root + d * u
    return mid, end, normalize(np.cross(v, u))


def frame_rotation(a0: np.ndarray, n0: np.ndarray, a1: np.ndarray, n1: np.ndarray) -> np.ndarray:
    """The rotation taking the rest frame (bone a0, hinge n0) to (a1, n1); [..., 3] each."""
    def basis(a, n):
        a = normalize(a)
        n = normalize(n - np.sum(n * a, -1, keepdims=True) * a)
        return np.stack([a, n, np.cross(a, n)], -1)  # columns
    return basis(a1, n1) @ np.swapaxes(basis(a0, n0), -1, -2)
