"""Export of a trained TrainingModel to a toho-weights file: the batch norms folded
(toho_ref.training.export_state_dict), the manifest's provenance saying what it was trained on,
written with Model.save and checked with python/tools/check_model.py."""
from __future__ import annotations

import contextlib
import io
import os
import sys

import torch

from toho_ref.modules import Model
from toho_ref.training import TrainingModel, export_model

_TOOLS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tools")


def neutralise_constant_inputs(tm: TrainingModel) -> int:
    """An input feature that never varied in training (a task never seen, a fixed beta) has a
    running variance of 0, so its exported std would be sqrt(eps) = 3e-3 and any other value at
    inference would hit the network 300x amplified. Its std can be anything on the training data
    ((x - mean) = 0 there): make it 1. Returns how many features were changed."""
    changed = 0
    for dec in (tm.object_sampler, tm.goal_net):
        var = dec.norm.running_var
        constant = var < 1e-8
        var[constant] = 1.0 - dec.norm.eps
        changed += int(constant.sum())
    return changed


def check_model(path) -> str:
    """python/tools/check_model.py on `path`: its one-line report; RuntimeError when it fails."""
    sys.path.insert(0, _TOOLS)
    try:
        import check_model as tool
    finally:
        sys.path.remove(_TOOLS)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = tool.main([str(path)])
    line = out.getvalue().strip()
    if rc != 0:
        raise RuntimeError(line)
    return line


def export(tm: TrainingModel, path, provenance: str, dtype: str = "F16") -> Model:
    """Writes `path` and returns the model read back from it."""
    tm.manifest = tm.manifest.replace(provenance=provenance)
    with torch.no_grad():
        neutralise_constant_inputs(tm)
    model = export_model(tm)
    model.save(path, dtype=dtype)
    return Model.load(path)
