#!/usr/bin/env python3
"""Writes a valid toho-weights file that `toho generate` cannot run: the tiny preset with a
54-joint body (the engine's stages are written for SMPL-X's 55). `toho info` must say so.

    make_unrunnable_model.py OUT.safetensors
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))

from toho_ref import manifest as mf  # noqa: E402
from toho_ref.modules import init_model  # noqa: E402

d = mf.preset("tiny", "untrained: tests/cli/make_unrunnable_model.py, a 54-joint body").to_dict()
d["body"]["joints"] = 54
init_model(mf.Manifest.from_dict(d), seed=3).save(sys.argv[1])
