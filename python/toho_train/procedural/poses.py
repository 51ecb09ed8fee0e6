"""Named local poses. STAND is the engine's `preset_pose("stand")` (runtime/body/pose_presets.cpp,
the same numbers): the start of every procedural sequence and of `toho generate`."""
from __future__ import annotations

import numpy as np

from .skeleton import (JOINTS, L_ELBOW, L_FINGERS, L_SHOULDER, R_ELBOW, R_FINGERS, R_SHOULDER, R_THUMB,
                       axis_angle, normalize)


def _set(pose: np.ndarray, joint: int, aa) -> None:
    aa = np.asarray(aa, dtype=np.float64)
    angle = np.linalg.norm(aa)
    pose[joint] = np.eye(3) if angle == 0 else axis_angle(aa / angle, angle)


def stand() -> np.ndarray:
    """[55, 3, 3] local rotations."""
    pose = np.tile(np.eye(3), (JOINTS, 1, 1))
    _set(pose, L_SHOULDER, [0, 0, -1.25])
    _set(pose, R_SHOULDER, [0, 0, 1.25])
    _set(pose, L_ELBOW, [0, -0.25, 0])
    _set(pose, R_ELBOW, [0, 0.25, 0])
    for j in L_FINGERS:
        _set(pose, j, [0, 0, -0.15])
    for j in R_FINGERS:
        _set(pose, j, [0, 0, 0.15])
    return pose


def right_hand_curl(curl: np.ndarray) -> np.ndarray:
    """Per frame [F] curl (0 open .. 1 closed) -> local rotations [F, 15, 3, 3] of joints 40..54:
    the fingers flex about +z (toward the palm, -y), more at the base; the thumb opposes."""
    F = curl.shape[0]
    out = np.empty((F, 15, 3, 3))
    z = np.array([0.0, 0.0, 1.0])
    for k, j in enumerate(R_FINGERS):
        phalanx = k % 3
        out[:, k] = axis_angle(np.broadcast_to(z, (F, 3)), curl * (0.95, 0.85, 0.6)[phalanx])
    thumb_axis = normalize(np.array([0.0, -0.7, 0.5]))
    for k, j in enumerate(R_THUMB):
        out[:, 12 + k] = axis_angle(np.broadcast_to(thumb_axis, (F, 3)), curl * (0.55, 0.35, 0.3)[k])
    return out


def left_hand_curl(curl: np.ndarray) -> np.ndarray:
    """right_hand_curl mirrored through the body's x = 0 plane (joints 25..39): a mirrored
    rotation M R M (M = diag(-1, 1, 1)) has the axis (x, -y, -z)."""
    M = np.diag([-1.0, 1.0, 1.0])
    return M @ right_hand_curl(curl) @ M
