"""Held-out diagnostics of predicted rotations."""
from __future__ import annotations

import torch


def flipped_fraction(R: torch.Tensor, R_target: torch.Tensor) -> float:
    """Share of the rotations [..., 3, 3] more than 90 degrees from their target (trace < 1): a
    held-out diagnostic for joints stuck turned around (L1 on rotation matrices has false minima
    at half-turns; the losses use squared distances, and this watches for the failure)."""
    trace = (R * R_target).sum((-1, -2))
    return (trace < 1.0).double().mean().item()
