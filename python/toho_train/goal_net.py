"""Training objective of the goal net (paper section 3.3, GOAL's GNet losses, docs/MODEL.md, "Stage 2"):
a cVAE whose encoder sees the condition and the whole grasp, and whose decoder is the engine's
network.

  condition = [beta, t_o, bps(object at R_o), onehot(goal task)]            (canonical frame)
  encoder   = [condition, pose (55 x 6D), transl, head, rh2obj (99 x 3), vertices (414 x 3)]
  L = w_pose |R^ - R|_F^2 + w_transl |t^ - t|_1 + w_verts |LBS(R^, t^) - v|_1
      + w_rh2obj |d^ - d|_1 + w_head |h^ - h|_1 + w_KL(annealed) KL

The vertices are the body's 14 markers and 400 evenly spaced vertices (samples.goal_vertices),
skinned with the predicted pose (FK + LBS of the engine's body).

The pose term is the squared Frobenius distance of the rotation matrices per joint (mean over
joints), not GOAL's L1: L1 on rotation matrices has a local minimum at every 180-degree turn
about a coordinate axis (the off-diagonal |sin| terms vanish there), and a goal net trained with
it kept such flips (root, knee, foot: half the held-out grasps) that the vertex loss barely sees
(a joint's blob of vertices turned about its own axis) but that throw the inbetweener far out of
its input distribution. |R^ - R|_F^2 = 4 (1 - cos angle) has its only minimum at the target."""
from __future__ import annotations

from typing import Dict, Optional

import torch
from torch import nn

from toho_ref.modules import goal_net_input, rot6d_to_matrix

from .body import JOINTS, Body, vertex_positions
from .cvae import Encoder, kl_divergence, kl_weight, sample_latent, start_at_identity
from .rotation_checks import flipped_fraction

# GOAL's scale for the L1 terms. KL: GOAL's 5e-3 lets the decoder read the grasp from z (held-out
# vertex L1 3 cm with the posterior's z, 18 cm with z ~ N(0, I) on the procedural set); from 0.2
# on, z ~ N(0, I) does as well as the posterior.
WEIGHTS = {"pose": 10.0, "transl": 30.0, "verts": 30.0, "rh2obj": 30.0, "head": 5.0, "kl": 0.2}


class GoalNetObjective:
    name = "goal_net"

    def __init__(self, tm, samples: Dict, body: Body, weights: Optional[Dict[str, float]] = None):
        self.tm, self.data, self.body = tm, samples["goal_net"], body
        self.vertex_ids = samples["goal_vertices"]
        self.default_weights = WEIGHTS
        self.weights = dict(WEIGHTS, **(weights or {}))
        d = self.data
        n = len(d["seq"])
        # The encoder's whole input is fixed per sample: built once.
        self.condition = torch.cat([d["betas"], d["t_o"], d["bps"], d["onehot"]], -1)
        self.encoder_input = torch.cat([self.condition, d["pose"], d["transl"], d["head"],
                                        d["rh2obj"].reshape(n, -1), d["verts"].reshape(n, -1)], -1)
        m = tm.manifest
        self.encoder = Encoder(self.encoder_input.shape[1], m["goal_net"]["hidden"], m["goal_net"]["latent_dim"])
        start_at_identity(tm.goal_net.head_pose, 6 * JOINTS)
        self.trainable = nn.ModuleDict({"decoder": tm.goal_net, "encoder": self.encoder})

    def sample_ids(self, sequences: torch.Tensor) -> torch.Tensor:
        return torch.nonzero(torch.isin(self.data["seq"], sequences)).flatten()

    def loss(self, ids: torch.Tensor, progress: float, stochastic: bool = True, net=None):
        d = self.data
        mu, logvar = self.encoder(self.encoder_input[ids])
        z = sample_latent(mu, logvar, stochastic)
        decoder = net if net is not None else self.tm.goal_net
        betas = d["betas"][ids]
        out = decoder(goal_net_input(betas, d["t_o"][ids], d["bps"][ids], d["onehot"][ids], z))
        R = rot6d_to_matrix(out["pose"].reshape(-1, JOINTS, 6))
        verts = vertex_positions(self.body, betas, R, out["transl"], self.vertex_ids)
        parts_t = {
            "pose": ((R - d["R"][ids]) ** 2).sum((-1, -2)).mean(),
            "transl": (out["transl"] - d["transl"][ids]).abs().mean(),
            "verts": (verts - d["verts"][ids]).abs().mean(),
            "rh2obj": (out["rh2obj"] - d["rh2obj"][ids].reshape(len(ids), -1)).abs().mean(),
            "head": (out["head"] - d["head"][ids]).abs().mean(),
            "kl": kl_divergence(mu, logvar),
        }
        w = self.weights
        total = sum(w[k] * v for k, v in parts_t.items() if k != "kl") + kl_weight(w["kl"], progress) * parts_t["kl"]
        parts = {k: v.item() for k, v in parts_t.items()}
        if not stochastic:  # what inference sees: z ~ N(0, I) (a fixed draw), same L1 as "verts"
            z0 = torch.randn(z.shape, generator=torch.Generator().manual_seed(0), dtype=z.dtype)
            prior = decoder(goal_net_input(betas, d["t_o"][ids], d["bps"][ids], d["onehot"][ids], z0))
            R0 = rot6d_to_matrix(prior["pose"].reshape(-1, JOINTS, 6))
            v0 = vertex_positions(self.body, betas, R0, prior["transl"], self.vertex_ids)
            parts["prior_verts"] = (v0 - d["verts"][ids]).abs().mean().item()
            parts["prior_flips"] = flipped_fraction(R0, d["R"][ids])
        return total, parts
