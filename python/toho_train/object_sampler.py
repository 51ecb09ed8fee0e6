"""Training objective of the object parameters sampler (paper eq. 2, docs/MODEL.md, "Stage 1"): a cVAE
whose encoder sees [condition, target] and whose decoder is the engine's network.

  condition = [onehot(task), beta, t_o_init, r_o_init (6D)]       (canonical frame)
  target    = t_off = t_final - t_init, r_off = 6D(R_final R_init^T)
  L_s = w_t |t_off^ - t_off|^2 + w_r |R(r_off^) - R_off|_F^2 + w_KL(annealed) KL

The rotation term compares rotation matrices (after the engine's Gram-Schmidt of the 6D head),
so the unnormalised 6D output is free in the directions the engine ignores."""
from __future__ import annotations

from typing import Dict, Optional

import torch
from torch import nn

from toho_ref.modules import object_sampler_input, rot6d_to_matrix

from .cvae import Encoder, kl_divergence, kl_weight, sample_latent, start_at_identity

# KL 5e-3 keeps the sampler diverse: on the procedural set (final positions +-4 cm of noise) the
# held-out error with z ~ N(0, I) is about sqrt(2) x that of the deterministic fit (a larger
# weight collapses z), as for draws from the data's own spread.
WEIGHTS = {"t": 10.0, "r": 1.0, "kl": 5e-3}


class ObjectSamplerObjective:
    name = "object_sampler"

    def __init__(self, tm, samples: Dict, weights: Optional[Dict[str, float]] = None):
        self.tm, self.data = tm, samples["object_sampler"]
        self.default_weights = WEIGHTS
        self.weights = dict(WEIGHTS, **(weights or {}))
        self.tasks = len(samples["tasks"])
        m = tm.manifest
        self.encoder = Encoder(self.data["cond"].shape[1] + 9, m["object_sampler"]["hidden"],
                               m["object_sampler"]["latent_dim"])
        start_at_identity(tm.object_sampler.head_r_off, 6)
        self.trainable = nn.ModuleDict({"decoder": tm.object_sampler, "encoder": self.encoder})

    def sample_ids(self, sequences: torch.Tensor) -> torch.Tensor:
        return torch.nonzero(torch.isin(self.data["seq"], sequences)).flatten()

    def loss(self, ids: torch.Tensor, progress: float, stochastic: bool = True, net=None):
        d, K = self.data, self.tasks
        cond, t_off, R_off = d["cond"][ids], d["t_off"][ids], d["R_off"][ids]
        mu, logvar = self.encoder(torch.cat([cond, t_off, d["r_off"][ids]], -1))
        z = sample_latent(mu, logvar, stochastic)
        decoder = net if net is not None else self.tm.object_sampler
        split = lambda c: (c[:, :K], c[:, K:K + 10], c[:, K + 10:K + 13], c[:, K + 13:])
        out = decoder(object_sampler_input(z, *split(cond)))
        l_t = ((out["t_off"] - t_off) ** 2).sum(-1).mean()
        l_r = ((rot6d_to_matrix(out["r_off"]) - R_off) ** 2).sum((-1, -2)).mean()
        kl = kl_divergence(mu, logvar)
        w = self.weights
        total = w["t"] * l_t + w["r"] * l_r + kl_weight(w["kl"], progress) * kl
        parts = {"t": l_t.item(), "r": l_r.item(), "kl": kl.item()}
        if not stochastic:  # the error in metres with z = the posterior mean, and what inference sees: z ~ N(0, I)
            parts["t_m"] = torch.linalg.norm(out["t_off"] - t_off, dim=-1).mean().item()
            z0 = torch.randn(z.shape, generator=torch.Generator().manual_seed(0), dtype=z.dtype)
            prior = decoder(object_sampler_input(z0, *split(cond)))
            parts["prior_t_m"] = torch.linalg.norm(prior["t_off"] - t_off, dim=-1).mean().item()
        return total, parts
