#!/usr/bin/python3
"""make_synthetic_grab.py OUT_DIR [--frames N] [--intent NAME] [--subject s1] [--no-hand-contact]
[--betas B1,B2,...]: write a tiny GRAB-layout sequence with known motion, so the GRAB converter
(python/toho_train/grab.py) is tested without the licensed data.

Layout written (as the GRAB release, paths relative to OUT_DIR):

    grab/<subject>/box_<intent>_1.npz           the sequence: every top-level value a 0-d array
                                                (dicts as object arrays: it is a pickle)
    tools/object_meshes/contact_meshes/box.ply  a 10 cm cube centred on its origin (ascii PLY)
    tools/subject_meshes/male/<subject>_betas.npy  only with --betas

The motion, z up, 120 fps, frame i of N (default 80):
  body    global_orient (pi/2, 0, 0) (the SMPL-X body upright in a z-up world); transl (x, 0, 1)
          with x = 0 for i < 40, then 2 m/s; the right elbow swings (body_pose), the hands hold
          0.1 rad on every axis; fullpose agrees with the parts
  object  transl (-0.6, -0.4, 0.85) for i < 40, then rising 0.5 m/s; global_orient (0, 0, a) with
          a = 0.3 rad, then turning 1 rad/s (GRAB convention: world = v @ R(go) + t)
  contact object vertex 7 touched by the left hand (id 21) from i = 10, vertices 0 and 1 by the
          right hand (22 R_Hand, 44 R_Middle1) from i = 30 (not with --no-hand-contact)
So at 30 fps: 20 frames, touch frame 8 (11 with --no-hand-contact: the object moves 5 mm)."""
import argparse
import os
import sys

import numpy as np

MOVE_FRAME = 40
LEFT_TOUCH_FRAME = 10
RIGHT_TOUCH_FRAME = 30
HALF = 0.05  # box half size, m


def box_ply(path):
    corners = [(x, y, z) for z in (-HALF, HALF) for y in (-HALF, HALF) for x in (-HALF, HALF)]
    # Outward winding; vertex index = x + 2 y + 4 z with each coordinate 0 or 1.
    faces = [(0, 2, 3), (0, 3, 1), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4),
             (2, 6, 7), (2, 7, 3), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5)]
    lines = ["ply", "format ascii 1.0", f"element vertex {len(corners)}", "property float x",
             "property float y", "property float z", f"element face {len(faces)}",
             "property list uchar int vertex_indices", "end_header"]
    lines += [" ".join(f"{c:.6f}" for c in v) for v in corners]
    lines += ["3 " + " ".join(map(str, f)) for f in faces]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def sequence(frames=80, intent="lift", subject="s1", hand_contact=True):
    """The GRAB dict layout (top-level key -> value), values as GRAB stores them."""
    i = np.arange(frames, dtype=np.float64)
    moving = np.maximum(i - MOVE_FRAME, 0.0) / 120.0  # seconds since the move began
    transl = np.stack([2.0 * moving, np.zeros(frames), np.ones(frames)], 1)
    global_orient = np.tile([np.pi / 2, 0.0, 0.0], (frames, 1))
    body_pose = np.zeros((frames, 63))
    body_pose[:, 18 * 3 + 1] = 0.5 * np.sin(2 * np.pi * i / frames)  # right elbow (joint 19) about y
    hand = np.full((frames, 45), 0.1)
    zero3 = np.zeros((frames, 3))
    fullpose = np.concatenate([global_orient, body_pose, zero3, zero3, zero3, hand, hand], 1)
    pca = np.zeros((frames, 24))
    obj_transl = np.stack([np.full(frames, -0.6), np.full(frames, -0.4), 0.85 + 0.5 * moving], 1)
    obj_orient = np.stack([np.zeros(frames), np.zeros(frames), 0.3 + 1.0 * moving], 1)
    contact_object = np.zeros((frames, 8), dtype=np.int8)
    contact_object[LEFT_TOUCH_FRAME:, 7] = 21
    if hand_contact:
        contact_object[RIGHT_TOUCH_FRAME:, 0] = 22
        contact_object[RIGHT_TOUCH_FRAME:, 1] = 44
    f32 = lambda a: np.asarray(a, dtype=np.float32)
    hand_params = {"global_orient": f32(zero3), "hand_pose": f32(pca), "transl": f32(zero3), "fullpose": f32(hand)}
    return {
        "gender": "male", "sbj_id": subject, "obj_name": "box", "motion_intent": intent,
        "framerate": 120.0, "n_frames": frames, "n_comps": 24,
        "body": {"params": {"transl": f32(transl), "global_orient": f32(global_orient), "body_pose": f32(body_pose),
                            "jaw_pose": f32(zero3), "leye_pose": f32(zero3), "reye_pose": f32(zero3),
                            "left_hand_pose": f32(pca), "right_hand_pose": f32(pca), "fullpose": f32(fullpose),
                            "expression": f32(np.zeros((frames, 10)))},
                 "vtemp": f"tools/subject_meshes/male/{subject}.ply"},
        "object": {"params": {"transl": f32(obj_transl), "global_orient": f32(obj_orient)},
                   "object_mesh": "tools/object_meshes/contact_meshes/box.ply"},
        "table": {"params": {"transl": f32(np.tile([-0.6, -0.4, 0.0], (frames, 1))), "global_orient": f32(zero3)},
                  "table_mesh": "tools/object_meshes/contact_meshes/table.ply"},
        "lhand": dict(params=hand_params, vtemp=f"tools/subject_meshes/male/{subject}_lhand.ply"),
        "rhand": dict(params=hand_params, vtemp=f"tools/subject_meshes/male/{subject}_rhand.ply"),
        "contact": {"body": np.zeros((frames, 10475), dtype=np.int8), "object": contact_object},
    }


def write_sequence(path, seq):
    """np.savez of the dict: dicts become 0-d object arrays, as in the GRAB files."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    np.savez(path, **{k: np.array(v, dtype=object) if isinstance(v, dict) else np.array(v) for k, v in seq.items()})


def main(argv) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out_dir")
    parser.add_argument("--frames", type=int, default=80)
    parser.add_argument("--intent", default="lift")
    parser.add_argument("--subject", default="s1")
    parser.add_argument("--no-hand-contact", action="store_true")
    parser.add_argument("--betas", default=None, help="comma-separated values for <subject>_betas.npy")
    args = parser.parse_args(argv)
    if args.frames < 1:
        parser.error("--frames must be >= 1")
    mesh_dir = os.path.join(args.out_dir, "tools", "object_meshes", "contact_meshes")
    os.makedirs(mesh_dir, exist_ok=True)
    box_ply(os.path.join(mesh_dir, "box.ply"))
    if args.betas is not None:
        subject_dir = os.path.join(args.out_dir, "tools", "subject_meshes", "male")
        os.makedirs(subject_dir, exist_ok=True)
        np.save(os.path.join(subject_dir, f"{args.subject}_betas.npy"),
                np.array([float(b) for b in args.betas.split(",")], dtype=np.float32))
    path = os.path.join(args.out_dir, "grab", args.subject, f"box_{args.intent}_1.npz")
    write_sequence(path, sequence(args.frames, args.intent, args.subject, not args.no_hand_contact))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
