#!/usr/bin/python3
"""ctest's export.amass_exact: `toho generate --format amass` writes what AMASS's SMPL-X files
hold, and SMPL-X's own forward pass on those arrays puts every joint where toho put it.

    /usr/bin/python3 tests/export/check_amass_exact.py TOHO SMPLX_MODEL.npz WORK_DIR

SMPLX_MODEL.npz is a model with the SMPL-X release schema (python/tools/make_synthetic_smplx.py:
its rest pelvis, J_regressor · v_template, is well off the origin, as a real model's is). The
LBS below is written from SMPL-X's algorithm (the smplx package's lbs(): shape blend, joints
regressed from the shaped mesh, Rodrigues, forward kinematics, + transl), not from toho's code.
Checks:
  1. the .amass.npz has exactly AMASS's SMPL-X keys, float64, betas (16,), z up, and the
     forward pass on it gives toho's joints (the y-up .npz's `joints`, turned to z up) within
     1e-5 m; the same forward pass on the y-up .npz's arrays gives them unturned;
  2. --start-pose reads the z-up file back (its up axis found from frame 0) to the same start
     as the y-up file (its up_axis key): translation and root within 1e-5;
  3. a file lying flat with no up_axis key is refused, naming --start-up; told, it runs; a
     y-up file told z is refused.
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np

# z-up from y-up: +90° about x (+y -> +z, +z -> -y), as Blender's glTF importer.
C = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
AMASS_KEYS = {"gender", "surface_model_type", "mocap_frame_rate", "mocap_time_length", "trans", "poses", "betas",
              "num_betas", "root_orient", "pose_body", "pose_hand", "pose_jaw", "pose_eye"}
BETAS = [1.2, -0.8, 0.5, 0.3, -0.2]


def rodrigues(aa):
    """(..., 3) axis-angle -> (..., 3, 3) rotation matrices."""
    angle = np.linalg.norm(aa, axis=-1, keepdims=True)
    axis = aa / np.maximum(angle, 1e-300)
    x, y, z = axis[..., 0], axis[..., 1], axis[..., 2]
    zero = np.zeros_like(x)
    k = np.stack([zero, -z, y, z, zero, -x, -y, x, zero], axis=-1).reshape(aa.shape[:-1] + (3, 3))
    s, c = np.sin(angle)[..., None], np.cos(angle)[..., None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def smplx_joints(model, poses, trans, betas):
    """The 55 posed joints of SMPL-X (no pose correctives needed for joints), in float64."""
    shapedirs = np.asarray(model["shapedirs"], np.float64)
    # SMPL-X files with fewer than 300 shape directions hold 10 shape + the expression ones.
    shape_space = 10 if shapedirs.shape[-1] < 300 else 300
    k = min(len(betas), shape_space)
    v_shaped = model["v_template"] + shapedirs[:, :, :k] @ np.asarray(betas[:k], np.float64)
    rest = np.asarray(model["J_regressor"], np.float64) @ v_shaped  # (55, 3)
    parents = model["kintree_table"][0].astype(np.int64)
    parents[0] = -1
    n = poses.shape[0]
    rot = rodrigues(np.asarray(poses, np.float64).reshape(n, 55, 3))
    world_r = np.zeros((n, 55, 3, 3))
    world_t = np.zeros((n, 55, 3))
    for j in range(55):
        p = parents[j]
        if p < 0:
            world_r[:, j], world_t[:, j] = rot[:, j], np.broadcast_to(rest[j], (n, 3))
        else:
            world_r[:, j] = world_r[:, p] @ rot[:, j]
            world_t[:, j] = world_t[:, p] + np.einsum("nik,k->ni", world_r[:, p], rest[j] - rest[p])
    return world_t + np.asarray(trans, np.float64)[:, None, :]


def run(args, expect=0):
    r = subprocess.run(args, capture_output=True, text=True)
    if r.returncode != expect:
        sys.exit(f"{' '.join(args)}: exit {r.returncode}, expected {expect}\n{r.stdout}{r.stderr}")
    return r


def main():
    toho, model_path, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    model = dict(np.load(model_path, allow_pickle=True))
    pelvis = (model["J_regressor"] @ model["v_template"])[0]
    assert np.linalg.norm(pelvis) > 0.05, f"the model's rest pelvis {pelvis} is too near the origin to test"
    betas = ",".join(str(b) for b in BETAS)
    common = [toho, "generate", "--backend", "cpu", "--body", model_path, "--gender", "female", "--betas", betas,
              "--quiet"]
    run(common + ["--frames", "6,5", "--fps", "24", "--format", "npz,amass", "--out", f"{work}/gen"])

    # 1. The keys, dtypes and conventions, and the forward pass.
    exact = np.load(f"{work}/gen/request_0.amass.npz", allow_pickle=False)
    yup = np.load(f"{work}/gen/request_0.npz", allow_pickle=False)
    n = 10  # 6 + 5 frames, the touch frame once
    problems = []
    if set(exact.files) != AMASS_KEYS:
        problems.append(f"keys {sorted(exact.files)}, expected {sorted(AMASS_KEYS)}")
    shapes = {"trans": (n, 3), "poses": (n, 165), "betas": (16,), "root_orient": (n, 3), "pose_body": (n, 63),
              "pose_hand": (n, 90), "pose_jaw": (n, 3), "pose_eye": (n, 6), "mocap_frame_rate": (),
              "mocap_time_length": ()}
    for key, shape in shapes.items():
        if exact[key].dtype != np.float64 or exact[key].shape != shape:
            problems.append(f"{key}: {exact[key].dtype} {exact[key].shape}, expected float64 {shape}")
    if int(exact["num_betas"]) != 16 or exact["num_betas"].dtype.kind != "i":
        problems.append(f"num_betas is {exact['num_betas']!r}")
    if str(exact["gender"]) != "female" or str(exact["surface_model_type"]) != "smplx":
        problems.append(f"gender {exact['gender']}, surface_model_type {exact['surface_model_type']}")
    if float(exact["mocap_frame_rate"]) != 24 or abs(float(exact["mocap_time_length"]) - n / 24) > 1e-12:
        problems.append(f"mocap_frame_rate {exact['mocap_frame_rate']}, mocap_time_length {exact['mocap_time_length']}")
    if not np.allclose(exact["betas"][:5], BETAS, atol=1e-7) or np.any(exact["betas"][5:] != 0):
        problems.append(f"betas {exact['betas']}")
    poses = exact["poses"]
    for key, (a, b) in {"root_orient": (0, 3), "pose_body": (3, 66), "pose_jaw": (66, 69), "pose_eye": (69, 75),
                        "pose_hand": (75, 165)}.items():
        if not np.array_equal(exact[key], poses[:, a:b]):
            problems.append(f"{key} is not poses[:, {a}:{b}]")
    if str(yup["up_axis"]) != "y":
        problems.append(f"the y-up file's up_axis is {yup['up_axis']!r}")
    toho_joints = yup["joints"].astype(np.float64)  # (n, 55, 3), y up
    got = smplx_joints(model, poses, exact["trans"], exact["betas"])
    error = np.abs(got - toho_joints @ C.T).max()
    if not error < 1e-5:
        problems.append(f"SMPL-X's forward pass on the .amass.npz is {error:.3g} m from toho's joints (z up)")
    error_y = np.abs(smplx_joints(model, yup["poses"], yup["trans"], yup["betas"]) - toho_joints).max()
    if not error_y < 1e-5:
        problems.append(f"SMPL-X's forward pass on the y-up .npz is {error_y:.3g} m from its joints")
    up = got[0, 15] - got[0, 0]  # pelvis to head
    if not up[2] > abs(up[1]):
        problems.append(f"the .amass.npz's body is not z up (pelvis to head {up})")
    print(f"forward pass vs toho: {error:.2e} m (z up), {error_y:.2e} m (y up); pelvis offset {pelvis}")

    # 2. Both files as start poses give the same start.
    starts = {}
    for name in ("request_0.npz", "request_0.amass.npz"):
        out = f"{work}/start_{name.split('.')[1]}"
        run(common + ["--start-pose", f"{work}/gen/{name}", "--frames", "3", "--refine", "off", "--format", "json",
                      "--out", out])
        d = json.load(open(f"{out}/request_0.json"))
        starts[name] = (np.array(d["request"]["start_translation"]), np.array(d["frames_data"]["axis_angle"][0][0]))
    (ty, ry), (tz, rz) = starts["request_0.npz"], starts["request_0.amass.npz"]
    if not (np.abs(ty - tz).max() < 1e-5 and np.abs(ry - rz).max() < 1e-5):
        problems.append(f"start from the y-up file {ty} {ry}, from the z-up file {tz} {rz}")
    if np.abs(ty - yup["trans"][0]).max() > 1e-6:
        problems.append(f"the y-up file's start translation {ty} is not its trans[0] {yup['trans'][0]}")

    # 3. A file it cannot place, and a told axis against the file's key.
    flat = {k: exact[k] for k in exact.files}
    flat["poses"] = np.zeros_like(poses)
    flat["poses"][:, 0:3] = [0, 0, np.pi / 2]  # the body's up along -x
    np.savez(f"{work}/flat.npz", **flat)
    r = run(common + ["--start-pose", f"{work}/flat.npz", "--frames", "3", "--format", "json", "--out", f"{work}/f"],
            expect=1)
    if "--start-up" not in r.stderr or "flat.npz" not in r.stderr:
        problems.append(f"the flat file's refusal does not name the file and --start-up: {r.stderr.strip()}")
    if os.path.exists(f"{work}/f/request_0.json"):
        problems.append("the refused run wrote a file")
    run(common + ["--start-pose", f"{work}/flat.npz", "--start-up", "z", "--frames", "3", "--format", "json",
                  "--out", f"{work}/f"])
    r = run(common + ["--start-pose", f"{work}/gen/request_0.npz", "--start-up", "z", "--frames", "3", "--format",
                      "json", "--out", f"{work}/g"], expect=1)
    if "'up_axis' says the file is y up, --start-up says z" not in r.stderr:
        problems.append(f"a y-up file told z: {r.stderr.strip()}")

    for p in problems:
        print(p)
    if not problems:
        print("amass exact checks passed")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
