#!/usr/bin/python3
"""Checks an AMASS-style .npz written by toho::write_amass_npz against docs/EXPORTS.md.

    /usr/bin/python3 tests/export/check_amass_npz.py FILE FRAMES FRAME_RATE [--contacts K] [--object NAME] [--source]

numpy loads it without allow_pickle; every key has the documented dtype and shape, every
number is finite, and the split pose keys are columns of `poses`. Exit 0 when it all holds.
"""
import argparse
import sys

import numpy as np


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("file")
    parser.add_argument("frames", type=int)
    parser.add_argument("frame_rate", type=float)
    parser.add_argument("--contacts", type=int, default=0)
    parser.add_argument("--object", default=None)
    parser.add_argument("--source", action="store_true", help="the file has toho upsample's source_* keys")
    args = parser.parse_args()
    n = args.frames

    expected = {
        "poses": ("<f4", (n, 165)),
        "trans": ("<f4", (n, 3)),
        "betas": ("<f4", (10,)),
        "num_betas": ("<i8", ()),
        "gender": ("<U", ()),
        "surface_model_type": ("<U", ()),
        "mocap_frame_rate": ("<f8", ()),
        "mocap_time_length": ("<f8", ()),
        "root_orient": ("<f4", (n, 3)),
        "pose_body": ("<f4", (n, 63)),
        "pose_jaw": ("<f4", (n, 3)),
        "pose_eye": ("<f4", (n, 6)),
        "pose_hand": ("<f4", (n, 90)),
        "up_axis": ("<U", ()),
        "object_transl": ("<f4", (n, 3)),
        "object_orient": ("<f4", (n, 3)),
        "time": ("<f4", (n,)),
        "tau": ("<f4", (n,)),
        "segment": ("<i4", (n,)),
        "joints": ("<f4", (n, 55, 3)),
    }
    if args.contacts:
        expected["contacts"] = ("<f4", (n, args.contacts))
    if args.object is not None:
        expected["object_name"] = ("<U", ())

    if args.source:
        expected.update({
            "source_version": ("<i4", ()), "source_model": ("<U", ()), "source_model_fingerprint": ("<U", ()),
            "source_body": ("<U", ()), "source_task": ("<U", ()), "source_start_pose": ("<f4", (55, 6)),
            "source_start_translation": ("<f4", (3,)), "source_object_rotation": ("<f4", (3, 3)),
            "source_object_translation": ("<f4", (3,)), "source_durations": ("<f8", (2,)),
            "source_sampler_output": ("<f4", (9,)), "source_request": ("<U", ()), "source_refined": ("<i4", ()),
        })

    problems = []
    with np.load(args.file, allow_pickle=False) as data:
        keys = set(data.files)
        if args.source and "source_goal_output" in keys:
            # (2, the goal net's outputs): pose (6D) and transl of the touch and task keyframes.
            expected["source_goal_output"] = ("<f4", (2, data["source_goal_output"].shape[-1]))
        if keys != set(expected):
            problems.append(f"keys {sorted(keys)}, expected {sorted(expected)}")
        arrays = {k: data[k] for k in keys & set(expected)}
    for key, (dtype, shape) in expected.items():
        if key not in arrays:
            continue
        a = arrays[key]
        spelled = a.dtype.str if dtype != "<U" else a.dtype.str[:2]
        if spelled != dtype or a.shape != shape:
            problems.append(f"{key}: {a.dtype.str} {a.shape}, expected {dtype} {shape}")
        if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            problems.append(f"{key}: non-finite values")

    def value(key):
        return arrays.get(key)

    if not problems:
        if str(value("surface_model_type")) != "smplx":
            problems.append(f"surface_model_type is {value('surface_model_type')!r}")
        if str(value("up_axis")) != "y":
            problems.append(f"up_axis is {value('up_axis')!r}, not 'y'")
        if str(value("gender")) not in ("neutral", "male", "female"):
            problems.append(f"gender is {value('gender')!r}")
        if args.object is not None and str(value("object_name")) != args.object:
            problems.append(f"object_name is {value('object_name')!r}")
        if float(value("mocap_frame_rate")) != args.frame_rate:
            problems.append(f"mocap_frame_rate is {value('mocap_frame_rate')}")
        # The Blender SMPL-X add-on reads the rate with int() and the gender with str().
        int(value("mocap_frame_rate"))
        poses = value("poses")
        split = np.concatenate([value(k) for k in ("root_orient", "pose_body", "pose_jaw", "pose_eye", "pose_hand")], axis=1)
        if not np.array_equal(split, poses):
            problems.append("root_orient|pose_body|pose_jaw|pose_eye|pose_hand is not poses")
        if np.any(np.linalg.norm(poses.reshape(n, 55, 3), axis=2) > np.pi + 1e-4):
            problems.append("an axis-angle is longer than pi")
        if np.any(np.linalg.norm(value("object_orient"), axis=1) > np.pi + 1e-4):
            problems.append("an object axis-angle is longer than pi")
        if np.any(np.diff(value("time")) < 0):
            problems.append("time goes back")
        if not set(np.unique(value("segment"))) <= {0, 1}:
            problems.append("segment holds values other than 0 and 1")
        if args.source and len(str(value("source_model_fingerprint"))) != 16:
            problems.append(f"source_model_fingerprint is {value('source_model_fingerprint')!r}, not 16 hex digits")
        if abs(float(value("mocap_time_length")) - (float(value("time")[-1]) - float(value("time")[0]))) > 1e-6:
            problems.append("mocap_time_length is not the time span")

    for p in problems:
        print(f"{args.file}: {p}")
    if not problems:
        print(f"{args.file}: {len(expected)} keys as documented, {n} frames")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
