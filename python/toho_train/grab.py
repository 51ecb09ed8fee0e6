"""GRAB (Taheri et al., ECCV 2020, https://github.com/otaheri/GRAB) -> the sequence data set of
docs/TRAINING.md ("The sequence data set"; the "GRAB" section says what is assumed and why).

GRAB files are pickles: every top-level value of a sequence .npz is a 0-d object array holding
a dict, so reading one needs np.load(allow_pickle=True), and unpickling can run code. Read only
GRAB files from a trusted source (the official download). The project's own formats never need
pickle; the data set written here is read with allow_pickle=False.

Reading a sequence needs numpy only; converting needs torch too (the foot contacts use the
body's LBS from toho_train.body)."""
from __future__ import annotations

import os
import pickle
import sys
import zipfile
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from toho_ref.manifest import DEFAULT_TASKS

from . import dataset_io
from .dataset_io import write_sequences

TARGET_FPS = 30
# -90 degrees about x: GRAB's z-up world to the project's y-up world, (x, y, z) -> (x, z, -y).
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
# GRAB's contact['object'] holds, per object vertex, the id of the body part touching it (0 none);
# ids from GRAB tools/utils.py contact_ids: 22 R_Hand, 41..55 R_Index1 .. R_Thumb3.
RIGHT_HAND_PARTS = np.array([22] + list(range(41, 56)))
TOUCH_MOVE = 0.005        # m: fallback touch, the object has left its start pose
BETAS = 10

Log = Callable[[str], None]


def _stderr(message: str) -> None:
    print(message, file=sys.stderr)


# --- reading ---------------------------------------------------------------------------------

def _lookup(path, tree: dict, key: str):
    node = tree
    for part in key.split("."):
        if isinstance(node, np.ndarray) and node.dtype == object and node.shape == ():
            node = node.item()
        if not isinstance(node, dict) or part not in node:
            raise ValueError(f"{path}: key '{key}' is missing")
        node = node[part]
    if isinstance(node, np.ndarray) and node.shape == () and node.dtype.kind in "OUS":
        node = node.item()
    return node


def _string(path, tree, key) -> str:
    value = _lookup(path, tree, key)
    if isinstance(value, bytes):
        value = value.decode()
    if not isinstance(value, str):
        raise ValueError(f"{path}: key '{key}' must be a string, got {type(value).__name__}")
    return value


def _number(path, tree, key) -> float:
    value = np.asarray(_lookup(path, tree, key))
    if value.shape != () or value.dtype.kind not in "iuf" or not np.isfinite(value) or value <= 0:
        raise ValueError(f"{path}: key '{key}' must be a positive number, got {value!r}")
    return float(value)


def _frames(path, tree, key, columns: Optional[int], frames: Optional[int]) -> np.ndarray:
    a = np.asarray(_lookup(path, tree, key))
    want = f"(N, {columns})" if columns else "(N, V)"
    if a.dtype.kind not in "iubf" or a.ndim != 2 or a.shape[0] < 1 or a.shape[1] < 1 or \
            (columns is not None and a.shape[1] != columns):
        raise ValueError(f"{path}: key '{key}' has shape {a.shape} and dtype {a.dtype}, expected {want} numbers")
    if frames is not None and a.shape[0] != frames:
        raise ValueError(f"{path}: key '{key}' has {a.shape[0]} frames, 'body.params.fullpose' has {frames}")
    if not np.isfinite(a).all():
        raise ValueError(f"{path}: key '{key}' is not finite")
    return a


def load_grab_sequence(path) -> Dict:
    """Reads and checks one GRAB sequence (.npz, e.g. grab/s1/mug_drink_1.npz).

    SECURITY: GRAB files are pickles (np.load(allow_pickle=True)); only read trusted files.

    Returns a dict: 'path'; strings 'gender', 'sbj_id', 'obj_name', 'motion_intent', 'vtemp'
    (body.vtemp) and 'object_mesh' (object.object_mesh), both relative to the GRAB root;
    'framerate' (float), 'n_frames' (int); float64 arrays 'fullpose' (N, 165: SMPL-X local
    axis-angle, global orient first), 'transl' (N, 3), 'object_transl' (N, 3),
    'object_global_orient' (N, 3, as GRAB stores it: world = v @ R(go) + t, row vectors); int32
    'contact_object' (N, V: the body part id touching each object vertex, 0 none). Every missing
    or mis-shaped key raises ValueError naming the file and the key (dotted: 'body.params.fullpose')."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as f:
            magic = f.read(4)
    except OSError as e:
        raise ValueError(f"{path}: cannot read ({e})") from None
    # np.load(allow_pickle=True) unpickles any non-zip file whole: refuse those before it tries.
    if magic != b"PK\x03\x04":
        raise ValueError(f"{path}: not an .npz file (not a zip archive)")
    try:
        with np.load(path, allow_pickle=True) as npz:
            tree = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, pickle.UnpicklingError) as e:
        raise ValueError(f"{path}: not a readable .npz file ({e})") from None
    out = {"path": path}
    for key in ("gender", "sbj_id", "obj_name", "motion_intent"):
        out[key] = _string(path, tree, key)
    out["vtemp"] = _string(path, tree, "body.vtemp")
    out["object_mesh"] = _string(path, tree, "object.object_mesh")
    out["framerate"] = _number(path, tree, "framerate")
    pose = _frames(path, tree, "body.params.fullpose", 165, None)
    n = pose.shape[0]
    n_frames = _number(path, tree, "n_frames")
    if n_frames != n:
        raise ValueError(f"{path}: key 'n_frames' is {n_frames:g} but 'body.params.fullpose' has {n} frames")
    out["n_frames"] = n
    out["fullpose"] = pose.astype(np.float64)
    out["transl"] = _frames(path, tree, "body.params.transl", 3, n).astype(np.float64)
    out["object_transl"] = _frames(path, tree, "object.params.transl", 3, n).astype(np.float64)
    out["object_global_orient"] = _frames(path, tree, "object.params.global_orient", 3, n).astype(np.float64)
    out["contact_object"] = np.rint(_frames(path, tree, "contact.object", None, n)).astype(np.int32)
    return out


# --- conversion, one concept each ------------------------------------------------------------

def downsample_step(framerate: float, target: float = TARGET_FPS, where: str = "") -> int:
    """Frames to step to go from framerate to target (120 -> 30: 4); it must be an integer."""
    step = framerate / target
    if step < 1 or abs(step - round(step)) > 1e-6:
        raise ValueError(f"{where}framerate {framerate:g} is not an integer multiple of {target:g} fps")
    return int(round(step))


def body_to_y_up(fullpose: np.ndarray, transl: np.ndarray, pelvis_rest: np.ndarray):
    """SMPL-X rotates the body about its rest pelvis J0 and then adds transl, so rotating the
    world by A gives R0' = A R0 and t' = A (J0 + t) - J0; the other joints are local, unchanged."""
    from .body import axis_angle_to_matrix_np, matrix_to_axis_angle
    A = Z_UP_TO_Y_UP
    poses = fullpose.copy()
    poses[:, :3] = matrix_to_axis_angle(A @ axis_angle_to_matrix_np(fullpose[:, :3]))
    trans = (pelvis_rest + transl) @ A.T - pelvis_rest
    return poses, trans


def object_to_y_up(transl: np.ndarray, global_orient: np.ndarray):
    """GRAB's ObjectModel poses vertices as v @ R(go) + t (row vectors), so object-local to world
    is R(go)^T; the data set stores that rotation (column vectors), rotated with the world."""
    from .body import axis_angle_to_matrix_np, matrix_to_axis_angle
    A = Z_UP_TO_Y_UP
    local_to_world = np.swapaxes(axis_angle_to_matrix_np(global_orient), -1, -2)
    return transl @ A.T, matrix_to_axis_angle(A @ local_to_world)


def find_touch_frame(contact_object: np.ndarray, object_transl: np.ndarray) -> Tuple[Optional[int], str]:
    """First frame where a right-hand part touches the object (GRAB's contact labels); without
    any, the first frame the object origin is more than 5 mm from its start. (None, why) if neither."""
    right = np.isin(contact_object, RIGHT_HAND_PARTS).any(axis=1)
    if right.any():
        return int(np.argmax(right)), "right-hand contact"
    moved = np.linalg.norm(object_transl - object_transl[0], axis=1) > TOUCH_MOVE
    if moved.any():
        return int(np.argmax(moved)), "object moved 5 mm"
    return None, "no right-hand contact and the object never moves"


def foot_contacts(body, betas: np.ndarray, poses: np.ndarray, trans: np.ndarray, fps: float) -> np.ndarray:
    """(F, 8) uint8: the foot markers (body markers 6..13) posed by the body's LBS, labelled by
    dataset_io.foot_contacts with central differences."""
    import torch
    from .body import FOOT_MARKERS, axis_angle_to_matrix, marker_positions
    dtype = body.v_template.dtype
    f = poses.shape[0]
    rotations = axis_angle_to_matrix(torch.as_tensor(poses, dtype=torch.float64).reshape(f, 55, 3)).to(dtype)
    with torch.no_grad():
        markers = marker_positions(body, torch.as_tensor(betas, dtype=dtype).expand(f, -1), rotations,
                                   torch.as_tensor(trans, dtype=dtype))
    return dataset_io.foot_contacts(markers[:, FOOT_MARKERS].double().numpy(), fps, central=True)


def task_index(intent: str, tasks: Sequence[str] = DEFAULT_TASKS) -> Optional[int]:
    """GRAB's motion_intent names the task directly ('lift', 'drink', ...); None if not a task."""
    name = intent.strip().lower()
    return list(tasks).index(name) if name in tasks else None


def subject_betas(grab_root: str, vtemp: str) -> Tuple[np.ndarray, str]:
    """The subject's SMPL-X betas from tools/subject_meshes/<gender>/<sbj>_betas.npy (next to the
    personalized template, as GOAL reads them) when present, else zeros."""
    path = os.path.join(grab_root, os.path.splitext(vtemp)[0] + "_betas.npy")
    betas = np.zeros(BETAS)
    if not os.path.isfile(path):
        return betas, "zero (no " + os.path.relpath(path, grab_root) + ")"
    try:
        values = np.asarray(np.load(path, allow_pickle=False), dtype=np.float64).reshape(-1)
    except (OSError, ValueError) as e:
        raise ValueError(f"{path}: not a betas array ({e})") from None
    if values.size == 0 or not np.isfinite(values).all():
        raise ValueError(f"{path}: betas must be finite numbers")
    betas[:min(BETAS, values.size)] = values[:BETAS]
    return betas, os.path.relpath(path, grab_root)


def grab_root_of(sequence_path: str) -> str:
    """GRAB/grab/s1/x.npz -> GRAB: the paths inside the files (meshes) are relative to it."""
    return os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(sequence_path))))


def _mesh_path(root: str, seq: Dict) -> str:
    path = os.path.join(root, seq["object_mesh"])
    if os.path.isfile(path):
        return path
    fallback = os.path.join(root, "tools", "object_meshes", "contact_meshes", seq["obj_name"] + ".ply")
    if os.path.isfile(fallback):
        return fallback
    raise ValueError(f"{seq['path']}: object mesh '{seq['object_mesh']}' not found under {root}")


# --- the data set ----------------------------------------------------------------------------

def convert_grab(paths: Sequence[str], body_npz: str, toho_binary: str = "build/toho", out_npz: str = "grab.npz",
                 grab_root: Optional[str] = None, log: Log = _stderr) -> Dict:
    """Converts GRAB sequence files into one sequence data set (docs/TRAINING.md), written
    atomically to out_npz. grab_root: the folder holding grab/ and tools/ (default: found from
    each sequence's path). Sequences whose intent is not a task, or with no touch, are skipped
    with a message; anything else wrong raises ValueError. Returns {'sequences', 'frames',
    'skipped': [(path, why)], 'out'}."""
    from .body import load_body, rest_joints
    import torch

    body = load_body(body_npz, dtype=torch.float64)
    tasks = list(DEFAULT_TASKS)
    seqs: List[Dict] = []
    skipped: List[Tuple[str, str]] = []
    objects: Dict[str, np.ndarray] = {}
    betas_seen: Dict[str, str] = {}
    for path in paths:
        seq = load_grab_sequence(path)
        step = downsample_step(seq["framerate"], TARGET_FPS, f"{path}: ")
        task = task_index(seq["motion_intent"], tasks)
        if task is None:
            skipped.append((path, f"motion intent '{seq['motion_intent']}' is not a task {tasks}"))
            log(f"convert_grab: skipping {path}: {skipped[-1][1]}")
            continue
        keep = slice(0, None, step)
        contact = seq["contact_object"][keep]
        root = grab_root or grab_root_of(path)
        betas, betas_from = subject_betas(root, seq["vtemp"])
        betas_seen.setdefault(seq["sbj_id"], betas_from)
        pelvis = rest_joints(body, torch.as_tensor(betas)[None])[0, 0].numpy()
        poses, trans = body_to_y_up(seq["fullpose"][keep], seq["transl"][keep], pelvis)
        obj_transl, obj_orient = object_to_y_up(seq["object_transl"][keep], seq["object_global_orient"][keep])
        touch, why = find_touch_frame(contact, obj_transl)
        if touch is not None and not 1 <= touch < len(poses) - 1:
            # Both segments need a frame of their own (dataset_io.load_sequences checks it too).
            touch, why = None, f"touch frame {touch} ({why}) leaves no approach or no manipulation " \
                               f"in {len(poses)} frames"
        if touch is None:
            skipped.append((path, why))
            log(f"convert_grab: skipping {path}: {why}")
            continue
        name = f"grab:{seq['obj_name']}@1.00"
        if name not in objects:
            objects[name] = dataset_io.object_points(toho_binary, _mesh_path(root, seq))
        seqs.append({
            "id": os.path.join(os.path.basename(os.path.dirname(path)), os.path.splitext(os.path.basename(path))[0]),
            "task": task, "object": list(objects).index(name), "betas": betas, "touch": touch,
            # float32 now: the whole of GRAB at 30 fps is ~400k frames.
            "poses": poses.astype(np.float32), "trans": trans.astype(np.float32),
            "object_transl": obj_transl.astype(np.float32), "object_orient": obj_orient.astype(np.float32),
            "contacts": foot_contacts(body, betas, poses, trans, TARGET_FPS),
        })
    if not seqs:
        raise ValueError(f"convert_grab: no sequence converted ({len(skipped)} skipped)")
    for sbj, source in sorted(betas_seen.items()):
        log(f"convert_grab: {sbj}: betas {source}")

    frames = np.array([s["poses"].shape[0] for s in seqs], dtype=np.int64)
    cat = lambda key, dtype: np.concatenate([s[key] for s in seqs]).astype(dtype)
    data = {
        "format": np.array("toho-sequences"),
        "version": np.array(1, dtype=np.int64),
        "source": np.array("GRAB (python/toho_train/grab.py): " + ",".join(s["id"] for s in seqs)),
        "fps": np.array(float(TARGET_FPS)),
        "tasks": np.array(tasks),
        "objects": np.array(list(objects)),
        "object_points": np.stack(list(objects.values())).astype(np.float32),
        "seq_start": np.concatenate([[0], np.cumsum(frames)[:-1]]).astype(np.int64),
        "seq_frames": frames,
        "touch_frame": np.array([s["touch"] for s in seqs], dtype=np.int64),
        "task": np.array([s["task"] for s in seqs], dtype=np.int64),
        "object": np.array([s["object"] for s in seqs], dtype=np.int64),
        "betas": np.stack([s["betas"] for s in seqs]).astype(np.float32),
        "poses": cat("poses", np.float32),
        "trans": cat("trans", np.float32),
        "object_transl": cat("object_transl", np.float32),
        "object_orient": cat("object_orient", np.float32),
        "contacts": cat("contacts", np.uint8),
    }
    write_sequences(out_npz, data)
    return {"sequences": len(seqs), "frames": int(frames.sum()), "skipped": skipped, "out": out_npz}
