"""Training forms of the decoders and the exporter that folds their batch norms
(docs/WEIGHTS.md, "Training form and export").

Training ResBlock (GOAL's ResBlock): h = LReLU(bn1(fc1(x))); h = bn2(fc2(h));
s = fc3 ? LReLU(fc3(x)) : x; y = LReLU(h + s). The decoder input is normalised by a
BatchNorm1d(affine=False). The inbetweener has no batch norm: its training form is the inference
module (``inbetween.norm`` holds fixed data statistics).
"""
from __future__ import annotations

from typing import Dict, Sequence, Tuple

import numpy as np
import torch
from torch import nn

from . import manifest as mf
from .modules import (BPS, OBJECT_SAMPLER_HEADS, Inbetweener, Model, goal_net_heads, lrelu,
                      init_model)


class TrainResBlock(nn.Module):
    def __init__(self, fin: int, fout: int):
        super().__init__()
        self.fc1 = nn.Linear(fin, fout)
        self.bn1 = nn.BatchNorm1d(fout)
        self.fc2 = nn.Linear(fout, fout)
        self.bn2 = nn.BatchNorm1d(fout)
        self.fc3 = nn.Linear(fin, fout) if fin != fout else None

    def forward(self, x):
        h = lrelu(self.bn1(self.fc1(x)))
        h = self.bn2(self.fc2(h))
        s = lrelu(self.fc3(x)) if self.fc3 is not None else x
        return lrelu(h + s)


class TrainCVAEDecoder(nn.Module):
    def __init__(self, in_size: int, hidden: int, heads: Sequence[Tuple[str, int]]):
        super().__init__()
        self.head_names = [name for name, _ in heads]
        self.norm = nn.BatchNorm1d(in_size, affine=False)
        self.rb1 = TrainResBlock(in_size, hidden)
        self.rb2 = TrainResBlock(in_size + hidden, hidden)
        self.rb3 = TrainResBlock(hidden, hidden)
        for name, k in heads:
            self.add_module(f"head_{name}", nn.Linear(hidden, k))

    def forward(self, x):
        x0 = self.norm(x)
        h = self.rb1(x0)
        h = self.rb2(torch.cat([x0, h], dim=-1))
        h = self.rb3(h)
        return {name: getattr(self, f"head_{name}")(h) for name in self.head_names}


class TrainingModel(nn.Module):
    def __init__(self, manifest: mf.Manifest, seed: int = 0):
        super().__init__()
        self.manifest = manifest
        s = manifest.sizes()
        self.object_sampler = TrainCVAEDecoder(s.in_os, manifest["object_sampler"]["hidden"], OBJECT_SAMPLER_HEADS)
        self.goal_net = TrainCVAEDecoder(s.in_gn, manifest["goal_net"]["hidden"], goal_net_heads(manifest))
        # The basis and the inbetweener start as init_model's (a fixed basis; Linear default init).
        base = init_model(manifest, seed)
        self.bps = BPS(manifest["bps"]["points"])
        self.bps.basis.copy_(base.bps.basis)
        self.inbetween = Inbetweener(manifest)
        self.inbetween.load_state_dict(base.inbetween.state_dict())


def _np(t: torch.Tensor) -> np.ndarray:
    return t.detach().cpu().to(torch.float64).numpy()


def _fold(linear: nn.Linear, bn: nn.BatchNorm1d) -> Tuple[np.ndarray, np.ndarray]:
    """w' = w * g / sqrt(var + eps) (row-wise), b' = (b - mean) * g / sqrt(var + eps) + beta."""
    scale = _np(bn.weight) / np.sqrt(_np(bn.running_var) + bn.eps)
    w = _np(linear.weight) * scale[:, None]
    b = (_np(linear.bias) - _np(bn.running_mean)) * scale + _np(bn.bias)
    return w, b


def _export_decoder(out: Dict[str, np.ndarray], prefix: str, dec: TrainCVAEDecoder) -> None:
    out[f"{prefix}.norm.mean"] = _np(dec.norm.running_mean)
    out[f"{prefix}.norm.std"] = np.sqrt(_np(dec.norm.running_var) + dec.norm.eps)
    for block in ("rb1", "rb2", "rb3"):
        rb = getattr(dec, block)
        out[f"{prefix}.{block}.fc1.weight"], out[f"{prefix}.{block}.fc1.bias"] = _fold(rb.fc1, rb.bn1)
        out[f"{prefix}.{block}.fc2.weight"], out[f"{prefix}.{block}.fc2.bias"] = _fold(rb.fc2, rb.bn2)
        if rb.fc3 is not None:
            out[f"{prefix}.{block}.fc3.weight"] = _np(rb.fc3.weight)
            out[f"{prefix}.{block}.fc3.bias"] = _np(rb.fc3.bias)
    for name in dec.head_names:
        head = getattr(dec, f"head_{name}")
        out[f"{prefix}.head_{name}.weight"] = _np(head.weight)
        out[f"{prefix}.head_{name}.bias"] = _np(head.bias)


def export_state_dict(tm: TrainingModel) -> Dict[str, np.ndarray]:
    """The toho-weights tensors (float32, schema names only) of a training model: batch norms
    folded (computed in float64, rounded once)."""
    if not tm.object_sampler.norm.track_running_stats:
        raise ValueError("the input BatchNorm must track running statistics")
    out: Dict[str, np.ndarray] = {}
    _export_decoder(out, "object_sampler", tm.object_sampler)
    _export_decoder(out, "goal_net", tm.goal_net)
    out["bps.basis"] = _np(tm.bps.basis)
    for name, value in tm.inbetween.state_dict().items():
        out[f"inbetween.{name}"] = _np(value)
    out = {k: v.astype(np.float32) for k, v in sorted(out.items())}
    mf.validate_tensors(tm.manifest, out)
    return out


def export_model(tm: TrainingModel) -> Model:
    model = Model(tm.manifest)
    model.load_tensors(export_state_dict(tm))
    return model.eval()
