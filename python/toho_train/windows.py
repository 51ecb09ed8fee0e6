"""Training windows over a sequence: the paper's preprocessing cuts every sequence into
64-frame windows (30 fps) taken every 16 frames."""
from __future__ import annotations

from typing import List, Tuple


def windows(frames: int, length: int = 64, stride: int = 16) -> List[Tuple[int, int]]:
    """(start, end) of every full window, end exclusive: starts 0, stride, 2 stride, ... while
    start + length <= frames. A sequence shorter than one window gives none (no padding)."""
    if length < 1 or stride < 1:
        raise ValueError(f"windows: length ({length}) and stride ({stride}) must be >= 1")
    return [(s, s + length) for s in range(0, int(frames) - length + 1, stride)]
