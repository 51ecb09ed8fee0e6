"""Reading and writing the sequence data set (docs/TRAINING.md), and the two things every
source of it takes from the engine's view of the world: the objects' surface samples
(`toho object --npz`) and the foot-contact labels."""
from __future__ import annotations

import os
import subprocess
import tempfile
from typing import Dict

import numpy as np

JOINTS = 55  # SMPL-X joints (docs/MODEL.md, "Conventions"); no torch import, so numpy-only readers can use this

OBJECT_POINTS = 2048
CONTACT_HEIGHT = 0.05   # m: a foot marker this close to the ground ...
CONTACT_SPEED = 0.5     # m/s: ... and slower than this (horizontally) is in contact

_REQUIRED = {"format": None, "version": None, "source": None, "fps": None, "tasks": None, "objects": None,
             "object_points": 3, "seq_start": 1, "seq_frames": 1, "touch_frame": 1, "task": 1, "object": 1,
             "betas": 2, "poses": 2, "trans": 2, "object_transl": 2, "object_orient": 2, "contacts": 2}


def load_sequences(path) -> Dict[str, np.ndarray]:
    """Reads and checks a sequence data set; ValueError names the first bad key."""
    with np.load(path, allow_pickle=False) as d:
        data = {k: d[k] for k in d.files}
    for key, ndim in _REQUIRED.items():
        if key not in data:
            raise ValueError(f"{path}: key '{key}' is missing (docs/TRAINING.md)")
        if ndim is not None and data[key].ndim != ndim:
            raise ValueError(f"{path}: '{key}' must have {ndim} dimensions, has shape {data[key].shape}")
    if str(data["format"]) != "toho-sequences" or int(data["version"]) != 1:
        raise ValueError(f"{path}: format must be 'toho-sequences' version 1")
    S, F = len(data["seq_start"]), len(data["poses"])
    for key, shape in (("betas", (S, 10)), ("poses", (F, 3 * JOINTS)), ("trans", (F, 3)), ("object_transl", (F, 3)),
                       ("object_orient", (F, 3)), ("contacts", (F, 8))):
        if data[key].shape != shape:
            raise ValueError(f"{path}: '{key}' has shape {data[key].shape}, expected {shape}")
    start, frames, touch = data["seq_start"], data["seq_frames"], data["touch_frame"]
    if np.any(frames < 2) or np.any(start < 0) or np.any(start + frames > F):
        raise ValueError(f"{path}: seq_start/seq_frames out of the frame tables")
    if np.any(touch < 1) or np.any(touch >= frames - 1):
        raise ValueError(f"{path}: touch_frame must be inside every sequence (1 <= touch < frames - 1)")
    if np.any(data["task"] < 0) or np.any(data["task"] >= len(data["tasks"])):
        raise ValueError(f"{path}: 'task' indexes outside 'tasks'")
    if np.any(data["object"] < 0) or np.any(data["object"] >= len(data["object_points"])):
        raise ValueError(f"{path}: 'object' indexes outside 'object_points'")
    return data


def write_sequences(path: str, arrays: Dict[str, np.ndarray]) -> None:
    """Writes the data set atomically: a temporary file in the same folder, then a rename, so a
    reader never sees half a file and a failed write leaves nothing."""
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(path)), suffix=".npz.tmp")
    try:
        with os.fdopen(fd, "wb") as f:  # a file object: np.savez would append .npz to a name
            np.savez(f, **arrays)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def concatenate_sequences(parts) -> Dict[str, np.ndarray]:
    """One data set of several that share their tables (fps, tasks, objects and their points):
    the frame tables and per-sequence tables appended, seq_start shifted."""
    first = parts[0]
    for key in ("fps", "tasks", "objects", "object_points"):
        for part in parts[1:]:
            if not np.array_equal(part[key], first[key]):
                raise ValueError(f"cannot concatenate data sets whose '{key}' differ")
    out = dict(first)
    frames = [len(p["poses"]) for p in parts]
    offsets = np.cumsum([0] + frames[:-1])
    out["seq_start"] = np.concatenate([p["seq_start"] + o for p, o in zip(parts, offsets)])
    for key in ("seq_frames", "touch_frame", "task", "object", "betas", "poses", "trans", "object_transl",
                "object_orient", "contacts"):
        out[key] = np.concatenate([p[key] for p in parts])
    return out


def object_npz(toho_binary: str, source: str, scale: float = 1.0) -> Dict[str, np.ndarray]:
    """`toho object SOURCE --scale S --npz OUT` of a built-in object or a mesh file: its keys
    (vertices, triangles, points, radius) as arrays. ValueError names the command when it fails."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "object.npz")
        command = [toho_binary, "object", source, "--scale", f"{scale}", "--npz", out]
        try:
            run = subprocess.run(command, capture_output=True, text=True, timeout=300)
        except OSError as e:
            raise ValueError(f"cannot run the toho binary '{toho_binary}' ({e})") from None
        if run.returncode != 0:
            raise ValueError(f"`{toho_binary} object {source}` failed: {(run.stderr or run.stdout).strip()}")
        with np.load(out, allow_pickle=False) as d:
            return {k: d[k] for k in d.files}


def object_points(toho_binary: str, source: str, scale: float = 1.0) -> np.ndarray:
    """The engine's 2048 object-local surface samples of a built-in object or a mesh file
    (`object_npz`, key points)."""
    points = np.asarray(object_npz(toho_binary, source, scale)["points"], dtype=np.float32)
    if points.shape != (OBJECT_POINTS, 3):
        raise ValueError(f"`toho object {source}`: points have shape {points.shape}, expected ({OBJECT_POINTS}, 3)")
    return points


def foot_contacts(feet: np.ndarray, fps: float, central: bool = False) -> np.ndarray:
    """Foot markers [F, 8, 3] (y up, the ground at y = 0) -> [F, 8] uint8: 1 where a marker is
    within CONTACT_HEIGHT of the ground and moves slower than CONTACT_SPEED horizontally. The
    speed is a backward difference (frame 0 takes frame 1's), or with `central` a central one
    (np.gradient: smoother on captured motion such as GRAB)."""
    speed = np.zeros(feet.shape[:2])
    if feet.shape[0] > 1:
        horizontal = feet[..., [0, 2]]
        if central:
            speed = np.linalg.norm(np.gradient(horizontal, 1.0 / fps, axis=0), axis=-1)
        else:
            speed[1:] = np.linalg.norm(np.diff(horizontal, axis=0), axis=-1) * fps
            speed[0] = speed[1]
    return ((feet[..., 1] < CONTACT_HEIGHT) & (speed < CONTACT_SPEED)).astype(np.uint8)
