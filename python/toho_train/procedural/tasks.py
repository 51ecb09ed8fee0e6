"""Where each task takes the object, in the frame of the person standing at the table (their
pelvis on the ground, facing f, left l, up y): the final object position and how it turns.
Heights are relative to the person's own shoulder and head, so they follow the body shape."""
from __future__ import annotations

import numpy as np

from .skeleton import axis_angle

UP = np.array([0.0, 1.0, 0.0])


def final_object_pose(task: str, ground: np.ndarray, f: np.ndarray, left: np.ndarray, shoulder_y: float,
                      head: np.ndarray, R0: np.ndarray, rng: np.random.Generator):
    """-> (translation [3], rotation [3, 3]) of the object when the task is done."""
    right = -left
    jitter = rng.uniform(-0.04, 0.04, 3)
    k = rng.uniform(0.8, 1.2)  # how far the turn goes
    if task == "lift":        # up to the chest
        t, R = ground + 0.32 * f + 0.10 * right + (shoulder_y - 0.12) * UP, R0
    elif task == "pass":      # held out, as to someone in front
        t, R = ground + 0.50 * f + 0.02 * right + (shoulder_y - 0.20) * UP, R0
    elif task == "offhand":   # brought in front of the belly, where the left hand takes it
        t, R = ground + 0.33 * f + (shoulder_y - 0.38) * UP, R0
    elif task == "drink":     # to the mouth, top tilted toward the face
        t = head + 0.13 * f + 0.02 * right - 0.06 * UP
        R = axis_angle(left, -1.0 * k) @ R0
    elif task == "pour":      # tipped over toward the left, as into a cup
        t = ground + 0.42 * f + 0.08 * left + (shoulder_y - 0.30) * UP
        R = axis_angle(f, -1.7 * k) @ R0
    elif task == "inspect":   # raised toward the eyes, top turned to the face
        t = ground + 0.35 * f + 0.05 * right + (head[1] - 0.15) * UP
        R = axis_angle(UP, 0.4 * k) @ axis_angle(left, -0.7 * k) @ R0
    else:
        raise ValueError(f"procedural data: no motion for task '{task}'")
    return t + jitter, R
