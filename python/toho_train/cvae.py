"""The cVAE pieces that exist only in training: the encoder q(z | condition, target) (GOAL's
GNet encoder: input batch norm, ResBlock(in -> H), ResBlock(in + H -> H), linear heads for the
mean and log-variance of z), the reparameterised sample and the KL term. The decoders are
toho_ref.training.TrainCVAEDecoder, exported as the engine's networks; the encoder is dropped."""
from __future__ import annotations

import torch
from torch import nn

from toho_ref.training import TrainResBlock


class Encoder(nn.Module):
    def __init__(self, in_size: int, hidden: int, latent: int):
        super().__init__()
        self.norm = nn.BatchNorm1d(in_size)
        self.rb1 = TrainResBlock(in_size, hidden)
        self.rb2 = TrainResBlock(in_size + hidden, hidden)
        self.mu = nn.Linear(hidden, latent)
        self.logvar = nn.Linear(hidden, latent)

    def forward(self, x: torch.Tensor):
        x0 = self.norm(x)
        h = self.rb1(x0)
        h = self.rb2(torch.cat([x0, h], -1))
        # Bounded log-variance: exp() of an early outlier would blow up the KL and the sample.
        return self.mu(h), torch.clamp(self.logvar(h), -12.0, 6.0)


IDENTITY_6D = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0)


def start_at_identity(linear: nn.Linear, rows: int, scale: float = 0.1) -> None:
    """A 6D rotation head (its first `rows` outputs, 6 per joint) that starts near the identity:
    bias = identity 6D, weight scaled down. From a random start some joints begin more than 90
    degrees off, and there gradient descent can settle on the 180-degree flip (see goal_net.py)."""
    with torch.no_grad():
        linear.weight[:rows].mul_(scale)
        linear.bias[:rows] = torch.tensor(IDENTITY_6D).repeat(rows // 6)


def sample_latent(mu: torch.Tensor, logvar: torch.Tensor, stochastic: bool) -> torch.Tensor:
    """z = mu + sigma * eps while training; the posterior mean for held-out losses."""
    if not stochastic:
        return mu
    return mu + torch.exp(0.5 * logvar) * torch.randn_like(mu)


def kl_divergence(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(mu, sigma^2) || N(0, I)), summed over the latent, mean over the batch."""
    return (0.5 * (mu * mu + torch.exp(logvar) - 1.0 - logvar)).sum(-1).mean()


def kl_weight(weight: float, progress: float, warmup: float = 0.25) -> float:
    """Linear KL annealing: 0 at the start, `weight` from `warmup` of the network's budget on."""
    return weight * min(1.0, progress / warmup) if warmup > 0 else weight
