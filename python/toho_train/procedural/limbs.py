"""Inverse kinematics of the limbs on the engine's skeleton: legs and arms as two-bone chains
(hip-knee-ankle, shoulder-elbow-wrist) with a pole for the bend, then the end joint turned to a
wanted global rotation. Everything is vectorized over frames and writes local rotations."""
from __future__ import annotations

import numpy as np

from .skeleton import (L_ANKLE, L_ELBOW, L_HIP, L_KNEE, L_SHOULDER, L_WRIST, R_ANKLE, R_ELBOW, R_HIP, R_KNEE,
                       R_SHOULDER, R_WRIST, Skeleton, frame_rotation, two_bone_ik)

LEFT_LEG = (L_HIP, L_KNEE, L_ANKLE)
RIGHT_LEG = (R_HIP, R_KNEE, R_ANKLE)
LEFT_ARM = (L_SHOULDER, L_ELBOW, L_WRIST)
RIGHT_ARM = (R_SHOULDER, R_ELBOW, R_WRIST)
# The direction each chain bends toward in the rest (T) pose: knees forward, elbows back.
REST_POLE = {LEFT_LEG: (0, 0, 1), RIGHT_LEG: (0, 0, 1), LEFT_ARM: (0, 0, -1), RIGHT_ARM: (0, 0, -1)}


def chain_reach(skel: Skeleton, chain) -> float:
    root, mid, end = chain
    return float(np.linalg.norm(skel.bone(mid)) + np.linalg.norm(skel.bone(end)))


def solve_chain(skel: Skeleton, local: np.ndarray, chain, target: np.ndarray, pole: np.ndarray,
                end_rotation: np.ndarray | None = None) -> np.ndarray:
    """Sets local[:, root/mid(/end)] so the chain's end joint reaches `target` [F, 3] bending
    toward `pole` [F, 3], and the end joint's global rotation is `end_rotation` [F, 3, 3] when
    given. The joints above the chain must already be final. Returns the reached end [F, 3]."""
    root, mid, end = chain
    parent = skel.parents[root]
    P, G = skel.fk(local, np.zeros((local.shape[0], 3)), upto=root + 1)
    # fk ran with zero transl: targets are relative to the pelvis joint's world position.
    a0, b0 = skel.bone(mid), skel.bone(end)
    n0 = np.cross(np.asarray(REST_POLE[chain], dtype=np.float64), a0)
    l1, l2 = np.linalg.norm(a0), np.linalg.norm(b0)
    mid_p, end_p, hinge = two_bone_ik(P[:, root], target, pole, l1, l2)
    G_root = frame_rotation(a0, n0, mid_p - P[:, root], hinge)
    G_mid = frame_rotation(b0, n0, end_p - mid_p, hinge)
    local[:, root] = np.swapaxes(G[:, parent], -1, -2) @ G_root
    local[:, mid] = np.swapaxes(G_root, -1, -2) @ G_mid
    if end_rotation is not None:
        local[:, end] = np.swapaxes(G_mid, -1, -2) @ end_rotation
    return end_p
