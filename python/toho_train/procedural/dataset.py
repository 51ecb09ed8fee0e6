"""The procedural data set: scenes drawn from a seeded generator, each built into a sequence,
all written in the sequence data set format of docs/TRAINING.md."""
from __future__ import annotations

import os
from typing import Dict, List

import numpy as np

from ..body import matrix_to_axis_angle
from ..dataset_io import foot_contacts, object_points
from .rig import BodyArrays, PosedBody
from .sequence import Scene, SequenceBuilder

TASKS = ["lift", "pass", "offhand", "drink", "pour", "inspect"]
OBJECTS = ["mug", "bottle", "box", "bowl"]
SCALES = [0.8, 0.9, 1.0, 1.1, 1.2]
FPS = 20.0          # an approach of 64 frames lasts 3.15 s: four unhurried steps and a reach
SEGMENT_FRAMES = 64


def draw_scene(rng: np.random.Generator, object_table: List[np.ndarray]) -> tuple:
    betas = np.concatenate([[rng.uniform(-2.0, 2.0)], np.clip(rng.normal(0.0, 0.7, 9), -2.0, 2.0)])
    obj = int(rng.integers(len(object_table)))
    scene = Scene(betas=betas, task=TASKS[int(rng.integers(len(TASKS)))],
                  object_points=object_table[obj].astype(np.float64),
                  table_height=rng.uniform(0.82, 0.95), object_distance=rng.uniform(1.1, 2.1),
                  object_bearing=rng.uniform(-0.5, 0.5), object_yaw=rng.uniform(-np.pi, np.pi),
                  side=rng.uniform(0.15, 0.25), front=rng.uniform(0.28, 0.36), grasp_turn=rng.uniform(0.45, 0.75))
    return scene, obj


def generate(body_npz: str, toho: str, sequences: int, seed: int) -> Dict[str, np.ndarray]:
    arrays = BodyArrays(body_npz)
    names, table = [], []
    for name in OBJECTS:
        for scale in SCALES:
            names.append(f"{name}@{scale:.2f}")
            table.append(object_points(toho, name, scale))
    poses, trans, obj_t, obj_aa, contacts = [], [], [], [], []
    seq_start, seq_frames, touch, task, obj_index, betas = [], [], [], [], [], []
    frame = 0
    for i in range(sequences):
        rng = np.random.default_rng([seed, i])
        scene, obj = draw_scene(rng, table)
        body = PosedBody(arrays, scene.betas)
        local, transl, R_o, t_o = SequenceBuilder(body, scene, SEGMENT_FRAMES, rng).build()
        markers = body.vertices(local, transl, arrays.markers[6:14])
        F = local.shape[0]
        poses.append(matrix_to_axis_angle(local).reshape(F, 165))
        trans.append(transl)
        obj_t.append(t_o)
        obj_aa.append(matrix_to_axis_angle(R_o))
        contacts.append(foot_contacts(markers, FPS))
        seq_start.append(frame)
        seq_frames.append(F)
        touch.append(SEGMENT_FRAMES - 1)
        task.append(TASKS.index(scene.task))
        obj_index.append(obj)
        betas.append(scene.betas)
        frame += F
    f32 = lambda parts: np.concatenate(parts).astype(np.float32)
    return {
        "format": np.array("toho-sequences"), "version": np.array(1, dtype=np.int64),
        "source": np.array(f"toho_train.procedural seed {seed}, {sequences} sequences, body {os.path.basename(body_npz)}"),
        "fps": np.array(FPS), "tasks": np.array(TASKS), "objects": np.array(names),
        "object_points": np.stack(table).astype(np.float32),
        "seq_start": np.array(seq_start, dtype=np.int64), "seq_frames": np.array(seq_frames, dtype=np.int64),
        "touch_frame": np.array(touch, dtype=np.int64), "task": np.array(task, dtype=np.int64),
        "object": np.array(obj_index, dtype=np.int64), "betas": np.stack(betas).astype(np.float32),
        "poses": f32(poses), "trans": f32(trans), "object_transl": f32(obj_t), "object_orient": f32(obj_aa),
        "contacts": np.concatenate(contacts),
    }
