#!/usr/bin/env python3
"""Writes the fuzz targets' seed corpora (tests/fuzz/corpus/<target>/), small valid and edge
inputs for each text parser. The binary parsers' seeds are the hostile corpora already committed
(tests/hostile/npz, tests/hostile/objects). Run from anywhere; rewrites the folders."""
import json
import pathlib
import shutil

ROOT = pathlib.Path(__file__).resolve().parent / "corpus"

TAU_SPECS = [
    "61", "uniform:61", "uniform:1", "uniform:2", "list:0,0.25,1", "list: 0 , 0.5 ,1", "list:1,0",
    "speed:2@61", "speed:0.5@95", "dense-start:40:1.1", "dense-end:40:0.9", "dense-start:5:1",
    "curve:0=1,0.5=2,1=1@61", "curve: 0 = 1 , 1 = 3 @ 10", "duration:2@30", "duration:3.15@29.97",
    "uniform:10000000", "uniform:10000001", "list:1e-310", "speed:1e-300@2", "curve:0=1e-300,1=1e300@3",
    "dense-start:3:1e300", "duration:1e300@1e-300", "", "uniform:-1", "list:nan", "list:0,", "uniform:61:",
]

REQUEST_LINES = [
    {},
    {"id": 7, "task": "pick", "object": "mug", "seed": 3},
    {"object": "box", "object_scale": 0.5, "object_translation": [0.1, 0.9, 1.5], "object_rotation": [0, 1.57, 0]},
    {"support": "none", "betas": [0.5, -1, 2], "start_pose": "rest", "start_up": "y"},
    {"start_translation": [0, 0, 0.2], "variations": 3, "variation": 2},
    {"fps": 60, "frames": [31, 45]},
    {"frames": 61},
    {"duration": [2, 3.5], "fps": 29.97},
    {"approach_tau": "speed:2@61", "manipulation_tau": "curve:0=1,0.5=2,1=1@61"},
    {"approach_tau": "duration:2@30", "approach_duration": 2.5, "manipulation_duration": 1},
    {"approach_tau": "list:0,0.5,1", "frames": 10},
    {"seed": 18446744073709551615, "id": 4294967295},
    {"start_pose": "missing.json"},
    {"start_pose": "missing.npz", "start_up": "z"},
    {"object_rotation": [1000, 0, 0]},
    {"frames": [10000000, 1]},
    {"fps": 10000, "duration": 1000},
]
REQUEST_TEXTS = ["[]", "{\"id\": 1, \"id\": 2}", "{\"unknown\": 1}", "{\"fps\": 1e400}", "{\"betas\": [1e39]}",
                 "{\"seed\": -1}", "{\"frames\": 1.5}", "{\"task\": \"\\u0000\"}", "{" * 70, "{\"id\": 1} x"]

rng_state = 12345


def rand():
    global rng_state
    rng_state = (rng_state * 6364136223846793005 + 1442695040888963407) % (1 << 64)
    return (rng_state >> 11) / float(1 << 53)


def start_poses():
    out = {
        "axis_angle_zero.json": {"pose_axis_angle": [0.0] * 165},
        "axis_angle_translation.json": {"pose_axis_angle": [round(rand() - 0.5, 3) for _ in range(165)],
                                        "translation": [0.1, 0.9, -0.2]},
        "pose_6d.json": {"pose_6d": [1, 0, 0, 0, 1, 0] * 55, "translation": [0, 0, 0]},
        "both.json": {"pose_6d": [1, 0, 0, 0, 1, 0] * 55, "pose_axis_angle": [0] * 165},
        "short.json": {"pose_axis_angle": [0] * 164},
        "translation_only.json": {"translation": [1, 2, 3]},
        "big_angle.json": {"pose_axis_angle": [1e30] + [0] * 164},
        "float_overflow.json": {"pose_6d": [1e300] * 330},
        "strings.json": {"pose_axis_angle": ["0"] * 165},
    }
    texts = {name: json.dumps(value) for name, value in out.items()}
    texts["not_object.json"] = "[1, 2, 3]"
    texts["nan.json"] = '{"pose_axis_angle": [NaN]}'
    texts["empty.json"] = ""
    texts["deep.json"] = "[" * 100 + "]" * 100
    return texts


def write(target, files):
    folder = ROOT / target
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    for name, text in files.items():
        (folder / name).write_text(text, encoding="utf-8")


def main():
    write("tau_spec", {f"spec_{i:02d}": text for i, text in enumerate(TAU_SPECS)})
    lines = [json.dumps(line) for line in REQUEST_LINES] + REQUEST_TEXTS
    write("request_line", {f"line_{i:02d}.json": text for i, text in enumerate(lines)})
    write("start_pose_json", start_poses())


if __name__ == "__main__":
    main()
