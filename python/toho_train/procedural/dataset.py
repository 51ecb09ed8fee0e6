"""The procedural data set: scenes drawn from a seeded generator, each built into a sequence,
all written in the sequence data set format of docs/TRAINING.md.

The scenes cover the envelope that `ENVELOPE` states (and that the trained model's manifest
carries, so the engine can warn about a request outside it): the object anywhere around the
person at 0.4-4 m, on a support from the floor to a 1.7 m shelf, 3-45 cm across."""
from __future__ import annotations

import functools
import json
import math
import os
from typing import Dict, List, Tuple

import numpy as np

from ..body import matrix_to_axis_angle
from ..dataset_io import foot_contacts, object_points
from .rig import BodyArrays, PosedBody
from .sequence import Scene, SequenceBuilder, Unreachable

TASKS = ["lift", "pass", "offhand", "drink", "pour", "inspect"]
# Built-in objects (docs/OBJECTS.md) and the scales each is drawn at: 3 to 44 cm across.
OBJECT_SCALES = {
    "ball": (0.5, 0.8, 1.2, 2.0, 3.0),          # 3 - 18 cm
    "mug": (0.8, 1.0, 1.2, 1.5),                # 9 - 17 cm
    "bottle": (0.6, 0.8, 1.0, 1.2),             # 15 - 30 cm tall
    "box": (0.4, 0.7, 1.0, 1.5, 2.5, 3.5),      # 4 - 35 cm
    "bowl": (0.6, 1.0, 1.4),                    # 10 - 22 cm
    "crate": (0.6, 0.8, 1.0, 1.1),              # 24 - 44 cm
}
TWO_HANDS_WIDTH = 0.14  # an object whose narrower horizontal side is at least this is held by both hands
# Supports: (name, probability, height range in m of the object's lowest point).
SUPPORTS = (("floor", 0.15, (0.0, 0.0)), ("low table", 0.15, (0.3, 0.55)), ("table", 0.35, (0.7, 0.95)),
            ("counter", 0.15, (0.95, 1.15)), ("shelf", 0.20, (1.2, 1.7)))
DISTANCE = (0.4, 4.0)   # m, horizontal, from the start pelvis to the object
BETA_RANGE = 2.0
SEGMENT_SECONDS = 3.15  # each segment (approach, manipulation): 63 frames at 20 fps
DEFAULT_FPS = 60.0      # dense enough that interpolating between frames is exact to ~1 mm


def segment_frames(fps: float) -> int:
    frames = SEGMENT_SECONDS * fps
    if fps <= 0 or abs(frames - round(frames)) > 1e-6:
        raise ValueError(f"fps {fps:g}: {SEGMENT_SECONDS} s segments need a whole number of frames")
    return int(round(frames)) + 1


@functools.lru_cache(maxsize=4)
def object_table(toho: str) -> Tuple[List[str], List[np.ndarray]]:
    """The objects' names and surface points, from the engine (one `toho object` per entry, so
    kept per binary)."""
    names, table = [], []
    for name, scales in OBJECT_SCALES.items():
        for scale in scales:
            names.append(f"{name}@{scale:.2f}")
            table.append(object_points(toho, name, scale))
    return names, table


def object_size(points: np.ndarray) -> float:
    """The longest side of the object-local bounding box (the envelope's object_size)."""
    return float((points.max(0) - points.min(0)).max())


def envelope(table: List[np.ndarray]) -> Dict[str, List[float]]:
    """The ranges the scenes are drawn from, as the manifest's `envelope` (docs/WEIGHTS.md)."""
    sizes = [object_size(p) for p in table]
    heights = [h for _, _, r in SUPPORTS for h in r]
    return {"object_distance": list(DISTANCE), "object_azimuth": [-180.0, 180.0],
            "object_height": [min(heights), max(heights)],
            # rounded outward, so the smallest and the largest object are inside
            "object_size": [math.floor(1000 * min(sizes)) / 1000, math.ceil(1000 * max(sizes)) / 1000],
            "betas": [-BETA_RANGE, BETA_RANGE]}


def draw_scene(rng: np.random.Generator, table: List[np.ndarray]) -> tuple:
    betas = np.concatenate([[rng.uniform(-BETA_RANGE, BETA_RANGE)], np.clip(rng.normal(0.0, 0.7, 9), -BETA_RANGE, BETA_RANGE)])
    obj = int(rng.integers(len(table)))
    points = table[obj].astype(np.float64)
    extent = points.max(0) - points.min(0)
    kind = rng.choice(len(SUPPORTS), p=[p for _, p, _ in SUPPORTS])
    low, high = SUPPORTS[kind][2]
    # Half the scenes ahead (where most requests are), half anywhere around.
    bearing = rng.uniform(-0.6, 0.6) if rng.random() < 0.5 else rng.uniform(-math.pi, math.pi)
    distance = rng.uniform(DISTANCE[0], 2.6) if rng.random() < 0.7 else rng.uniform(2.6, DISTANCE[1])
    walk_end = float(np.clip(rng.uniform(0.5, 0.8) + 0.02 * distance, 0.5, 0.82))
    scene = Scene(betas=betas, task=TASKS[int(rng.integers(len(TASKS)))], object_points=points,
                  support_height=rng.uniform(low, high), object_distance=distance, object_bearing=bearing,
                  object_yaw=rng.uniform(-math.pi, math.pi), side=rng.uniform(0.15, 0.25), front=rng.uniform(0.28, 0.36),
                  grasp_turn=rng.uniform(0.45, 0.75), two_hands=bool(min(extent[0], extent[2]) >= TWO_HANDS_WIDTH),
                  walk_end=walk_end, step_length=rng.uniform(0.3, 0.45), start_yaw=rng.uniform(-math.pi, math.pi))
    return scene, obj


def build_sequence(arrays: BodyArrays, table: List[np.ndarray], seed: int, index: int, frames: int):
    """(scene, object index, body, local rotations, transl, object R, object t) of sequence
    `index`: a pure function of (seed, index). A scene the body cannot reach is drawn again from
    the same stream."""
    rng = np.random.default_rng([seed, index])
    for _ in range(100):
        scene, obj = draw_scene(rng, table)
        body = PosedBody(arrays, scene.betas)
        try:
            return (scene, obj, body) + SequenceBuilder(body, scene, frames, rng).build()
        except Unreachable:
            continue
    raise RuntimeError(f"procedural data: sequence {index} of seed {seed}: no reachable scene in 100 draws")


def generate(body_npz: str, toho: str, sequences: int, seed: int, fps: float = DEFAULT_FPS,
             first: int = 0) -> Dict[str, np.ndarray]:
    """Sequences first .. first + sequences - 1 of `seed`, each 2 segments of SEGMENT_SECONDS at
    `fps` (the same motion at any fps: every builder works in τ)."""
    arrays = BodyArrays(body_npz)
    T = segment_frames(fps)
    names, table = object_table(toho)
    names, table = list(names), list(table)
    poses, trans, obj_t, obj_aa, contacts = [], [], [], [], []
    seq_start, seq_frames, touch, task, obj_index, betas = [], [], [], [], [], []
    frame = 0
    for i in range(first, first + sequences):
        scene, obj, body, local, transl, R_o, t_o = build_sequence(arrays, table, seed, i, T)
        markers = body.vertices(local, transl, arrays.markers[6:14])
        F = local.shape[0]
        poses.append(matrix_to_axis_angle(local).reshape(F, 165))
        trans.append(transl)
        obj_t.append(t_o)
        obj_aa.append(matrix_to_axis_angle(R_o))
        contacts.append(foot_contacts(markers, fps))
        seq_start.append(frame)
        seq_frames.append(F)
        touch.append(T - 1)
        task.append(TASKS.index(scene.task))
        obj_index.append(obj)
        betas.append(scene.betas)
        frame += F
    f32 = lambda parts: np.concatenate(parts).astype(np.float32)
    return {
        "format": np.array("toho-sequences"), "version": np.array(1, dtype=np.int64),
        "source": np.array(f"toho_train.procedural seed {seed}, sequences {first}..{first + sequences - 1}, "
                           f"{fps:g} fps, body {os.path.basename(body_npz)}"),
        "fps": np.array(float(fps)), "tasks": np.array(TASKS), "objects": np.array(names),
        "object_points": np.stack(table).astype(np.float32),
        "seq_start": np.array(seq_start, dtype=np.int64), "seq_frames": np.array(seq_frames, dtype=np.int64),
        "touch_frame": np.array(touch, dtype=np.int64), "task": np.array(task, dtype=np.int64),
        "object": np.array(obj_index, dtype=np.int64), "betas": np.stack(betas).astype(np.float32),
        "poses": f32(poses), "trans": f32(trans), "object_transl": f32(obj_t), "object_orient": f32(obj_aa),
        "contacts": np.concatenate(contacts),
        "envelope": np.array(json.dumps(envelope(table))),
    }
