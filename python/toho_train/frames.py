"""The canonical frame and the segment frames (docs/MODEL.md, "Conventions" and "Stage 3"), as the engine builds
them (runtime/pipeline/generator.cpp `CanonicalFrame` and `prepare`, runtime/ops/request/cpu_request_ops.cpp
`cpu_segment_keyframes` / `cpu_segment_to_canonical`).

A frame is a yaw Y and a ground-plane origin o: x_frame = Y (x_world - o). Y turns the start
facing direction (the root rotation's third column R e_z, projected on the ground) to +z; o is
the start pelvis (J_0(beta) + transl) with y = 0. Because SMPL-X rotates the body about the
pelvis J_0, not about the origin, transl maps as t' = Y (J_0 + t - o) - J_0 (J_0 the rest pelvis
of the shaped body); local joint rotations other than the root do not change.

The same code makes both frames: the canonical frame of a request or a sequence (from its first
state) and each inbetween segment's frame (from its first keyframe). All functions take torch
tensors and broadcast the frame over leading dimensions: a frame of shape [...] applies to data
of shape [..., 3] (points), [..., 3, 3] (rotations) or [..., J, 3, 3] (poses)."""
from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass
class Frame:
    c: torch.Tensor       # [...] cos of the yaw
    s: torch.Tensor       # [...] sin of the yaw
    origin: torch.Tensor  # [..., 3], y = 0

    def __getitem__(self, index) -> "Frame":
        return Frame(self.c[index], self.s[index], self.origin[index])

    def packed(self) -> torch.Tensor:
        """[..., 4] = (c, s, o_x, o_z): the engine's per-segment `frames` tensor."""
        return torch.stack([self.c, self.s, self.origin[..., 0], self.origin[..., 2]], -1)

    @staticmethod
    def unpack(p: torch.Tensor) -> "Frame":
        zero = torch.zeros_like(p[..., 0])
        return Frame(p[..., 0], p[..., 1], torch.stack([p[..., 2], zero, p[..., 3]], -1))

    def expand(self, *shape) -> "Frame":
        """Adds trailing broadcast dimensions (e.g. frames of a window: Frame[B] -> [B, 1])."""
        idx = (Ellipsis,) + (None,) * len(shape)
        return Frame(self.c[idx], self.s[idx], self.origin[(Ellipsis,) + (None,) * len(shape) + (slice(None),)])


def frame_from_start(root: torch.Tensor, pelvis_rest: torch.Tensor, transl: torch.Tensor) -> Frame:
    """The frame of a start state: root rotation [..., 3, 3] (world), rest pelvis J_0 [..., 3],
    SMPL-X transl [..., 3]. Heading = R e_z on the ground; when it is vertical (|.| <= 1e-6) the
    yaw is 0, as in the engine."""
    fx, fz = root[..., 0, 2], root[..., 2, 2]
    length = torch.sqrt(fx * fx + fz * fz)
    ok = length > 1e-6
    safe = torch.where(ok, length, torch.ones_like(length))
    c = torch.where(ok, fz / safe, torch.ones_like(fz))
    s = torch.where(ok, fx / safe, torch.zeros_like(fx))
    pelvis = pelvis_rest + transl
    origin = torch.stack([pelvis[..., 0], torch.zeros_like(pelvis[..., 1]), pelvis[..., 2]], -1)
    return Frame(c, s, origin)


def yaw_matrix(f: Frame) -> torch.Tensor:
    """Y [..., 3, 3] = [[c, 0, -s], [0, 1, 0], [s, 0, c]] (world -> frame)."""
    one, zero = torch.ones_like(f.c), torch.zeros_like(f.c)
    return torch.stack([f.c, zero, -f.s, zero, one, zero, f.s, zero, f.c], -1).reshape(*f.c.shape, 3, 3)


def _apply(Y: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    return (Y @ v[..., None])[..., 0]


# --- points, rotations, poses ---------------------------------------------------------------------

def points_to_frame(f: Frame, x: torch.Tensor) -> torch.Tensor:
    """World points [..., 3] -> frame: Y (x - o)."""
    return _apply(yaw_matrix(f), x - f.origin)


def points_from_frame(f: Frame, x: torch.Tensor) -> torch.Tensor:
    return _apply(yaw_matrix(f).transpose(-1, -2), x) + f.origin


def directions_to_frame(f: Frame, d: torch.Tensor) -> torch.Tensor:
    """Free vectors (offsets, facing directions) [..., 3]: Y d."""
    return _apply(yaw_matrix(f), d)


def rotations_to_frame(f: Frame, R: torch.Tensor) -> torch.Tensor:
    """Global rotations [..., 3, 3] (the root, an object): Y R."""
    return yaw_matrix(f) @ R


def rotations_from_frame(f: Frame, R: torch.Tensor) -> torch.Tensor:
    return yaw_matrix(f).transpose(-1, -2) @ R


def pose_to_frame(f: Frame, pose: torch.Tensor) -> torch.Tensor:
    """Local joint rotations [..., J, 3, 3]: only the root (joint 0) turns."""
    root = rotations_to_frame(f, pose[..., 0, :, :])
    return torch.cat([root[..., None, :, :], pose[..., 1:, :, :]], -3)


def pose_from_frame(f: Frame, pose: torch.Tensor) -> torch.Tensor:
    root = rotations_from_frame(f, pose[..., 0, :, :])
    return torch.cat([root[..., None, :, :], pose[..., 1:, :, :]], -3)


def transl_to_frame(f: Frame, t: torch.Tensor, pelvis_rest: torch.Tensor) -> torch.Tensor:
    """SMPL-X transl [..., 3] -> frame: Y (J_0 + t - o) - J_0."""
    return points_to_frame(f, pelvis_rest + t) - pelvis_rest


def transl_from_frame(f: Frame, t: torch.Tensor, pelvis_rest: torch.Tensor) -> torch.Tensor:
    """Frame transl -> world: Y^T (t + J_0) + o - J_0 (generator.cpp collect_chunk)."""
    return points_from_frame(f, t + pelvis_rest) - pelvis_rest


def object_to_frame(f: Frame, R_o: torch.Tensor, t_o: torch.Tensor):
    """Object pose (object-local -> world) -> frame: (Y R_o, Y (t_o - o))."""
    return rotations_to_frame(f, R_o), points_to_frame(f, t_o)


def object_from_frame(f: Frame, R_o: torch.Tensor, t_o: torch.Tensor):
    return rotations_from_frame(f, R_o), points_from_frame(f, t_o)
