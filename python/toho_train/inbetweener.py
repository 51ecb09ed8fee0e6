"""Training objective of the motion inbetweener (paper eq. 5, MODEL-SPEC section 5), trained
directly (no batch norm; its input Norm holds the training windows' statistics of x_h).

The predicted frames go through the engine's post-processing (toho_ref.modules.postprocess:
trajectory and endpoint blend), then
  L_M = w_pose |R^ - R|_F^2 + w_transl |t^ - t|_1 + w_markers |v^ - v|_1 + w_contact BCE(c^, c)
per frame, with v the body's markers (FK + LBS of the predicted frames, all frames of the batch
at once) and the contact term only when the manifest has `contact_head`."""
from __future__ import annotations

from typing import Dict, Optional

import torch
import torch.nn.functional as F
from torch import nn

from toho_ref.modules import inbetween_input, postprocess

from .body import JOINTS, Body, vertex_positions
from .rotation_checks import flipped_fraction
from .samples import inbetween_targets

WEIGHTS = {"pose": 1.0, "transl": 5.0, "markers": 5.0, "contact": 0.1}
STD_FLOOR = 1e-2  # a feature that barely varies in training must not be amplified at inference


class InbetweenObjective:
    name = "inbetween"

    def __init__(self, tm, samples: Dict, body: Body, weights: Optional[Dict[str, float]] = None):
        self.tm, self.samples, self.data, self.body = tm, samples, samples["inbetween"], body
        self.default_weights = WEIGHTS
        self.weights = dict(WEIGHTS, **(weights or {}))
        m = tm.manifest
        self.contacts = m["inbetween"]["contact_markers"] if m["inbetween"]["contact_head"] else 0
        d = self.data
        self.x_h = inbetween_input(d["theta_1"], d["theta_T"], d["t_1"], d["t_T"])
        self.start_near_identity()
        self.trainable = nn.ModuleDict({"inbetween": tm.inbetween})

    def start_near_identity(self, scale: float = 0.1) -> None:
        """The INR output starts near the identity pose and zero offset (bias; shared weight
        scaled down), as the decoders' rotation heads (cvae.start_at_identity)."""
        P6 = 6 * self.tm.manifest.joints
        out = self.tm.inbetween.inr.out
        with torch.no_grad():
            out.weight_shared[:P6 + 3].mul_(scale)
            out.bias_shared[:P6] = torch.tensor([1.0, 0, 0, 0, 1, 0]).repeat(P6 // 6)
            out.bias_shared[P6:P6 + 3] = 0

    def set_norm(self, ids: torch.Tensor) -> None:
        """inbetween.norm = mean / std of x_h over the training windows; a constant feature gets
        std 1 (any value gives the same training outputs), the others at least STD_FLOOR."""
        x = self.x_h[ids].double()
        mean, std = x.mean(0), x.std(0, unbiased=False)
        std = torch.where(std < 1e-6, torch.ones_like(std), torch.clamp(std, min=STD_FLOOR))
        self.tm.inbetween.norm.mean.copy_(mean.float())
        self.tm.inbetween.norm.std.copy_(std.float())

    def sample_ids(self, sequences: torch.Tensor) -> torch.Tensor:
        return torch.nonzero(torch.isin(self.data["seq"], sequences)).flatten()

    def loss(self, ids: torch.Tensor, progress: float, stochastic: bool = True, net=None):
        d, m = self.data, self.tm.manifest
        net = net if net is not None else self.tm.inbetween
        target = inbetween_targets(self.samples, ids)
        th1, thT, t1, tT, tau = d["theta_1"][ids], d["theta_T"][ids], d["t_1"][ids], d["t_T"][ids], d["tau"][ids]
        y = net(self.x_h[ids], tau)
        R, t = postprocess(y, th1, thT, t1, tT, tau, m.joints, m.blend_tau)
        B, T = tau.shape
        betas = self.samples["betas"][d["seq"][ids]][:, None, :].expand(B, T, -1).reshape(B * T, -1)
        markers = vertex_positions(self.body, betas, R.reshape(B * T, JOINTS, 3, 3), t.reshape(B * T, 3),
                                   self.body.marker_vertices).reshape(B, T, -1, 3)
        parts_t = {
            "pose": ((R - target["R"]) ** 2).sum((-1, -2)).mean(),
            "transl": (t - target["t"]).abs().mean(),
            "markers": (markers - target["markers"]).abs().mean(),
        }
        if self.contacts:
            P = 6 * m.joints + 3
            parts_t["contact"] = F.binary_cross_entropy_with_logits(y[..., P:P + self.contacts],
                                                                    target["contacts"][..., :self.contacts])
        total = sum(self.weights[k] * v for k, v in parts_t.items())
        parts = {k: v.item() for k, v in parts_t.items()}
        if not stochastic:
            parts["flips"] = flipped_fraction(R, target["R"])
        return total, parts
