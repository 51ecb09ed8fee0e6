"""PyTorch reference of the TOHO networks in inference form (docs/MODEL.md, "Building blocks" to "Stage 3",
docs/WEIGHTS.md "The computation").

Module attribute names follow the tensor schema, so ``Model.state_dict()`` keys are exactly the
toho-weights tensor names. Everything runs in the dtype of the parameters (float32 unless
``.double()`` is called).
"""
from __future__ import annotations

import math
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import torch
from torch import nn
import torch.nn.functional as F

from . import manifest as mf
from .safetensors_io import read_safetensors, write_safetensors

LRELU_SLOPE = 0.2


def lrelu(x: torch.Tensor) -> torch.Tensor:
    return F.leaky_relu(x, LRELU_SLOPE)


# ----------------------------------------------------------------------------------------------
# building blocks
# ----------------------------------------------------------------------------------------------

class Norm(nn.Module):
    """y = (x - mean) / std, per feature."""

    def __init__(self, size: int):
        super().__init__()
        self.register_buffer("mean", torch.zeros(size))
        self.register_buffer("std", torch.ones(size))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std


class ResBlock(nn.Module):
    """h = LReLU(fc1(x)); h = fc2(h); s = fc3 ? LReLU(fc3(x)) : x; y = LReLU(h + s)."""

    def __init__(self, fin: int, fout: int):
        super().__init__()
        self.fin, self.fout = fin, fout
        self.fc1 = nn.Linear(fin, fout)
        self.fc2 = nn.Linear(fout, fout)
        if fin != fout:
            self.fc3 = nn.Linear(fin, fout)
        else:
            self.fc3 = None

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = lrelu(self.fc1(x))
        h = self.fc2(h)
        s = lrelu(self.fc3(x)) if self.fc3 is not None else x
        return lrelu(h + s)


OBJECT_SAMPLER_HEADS = (("t_off", 3), ("r_off", 6))


def goal_net_heads(m: mf.Manifest) -> Tuple[Tuple[str, int], ...]:
    s = m.sizes()
    return (("pose", s.P6), ("transl", 3), ("rh2obj", 3 * m["goal_net"]["rh2obj_points"]), ("head", 3))


class CVAEDecoder(nn.Module):
    """x0 = Norm(input); x = rb1(x0); x = rb2(concat[x0, x]); x = rb3(x); heads are Linears on x."""

    def __init__(self, in_size: int, hidden: int, heads: Sequence[Tuple[str, int]]):
        super().__init__()
        self.in_size, self.hidden = in_size, hidden
        self.head_names = [name for name, _ in heads]
        self.norm = Norm(in_size)
        self.rb1 = ResBlock(in_size, hidden)
        self.rb2 = ResBlock(in_size + hidden, hidden)
        self.rb3 = ResBlock(hidden, hidden)
        for name, k in heads:
            self.add_module(f"head_{name}", nn.Linear(hidden, k))

    def trunk(self, x: torch.Tensor) -> torch.Tensor:
        x0 = self.norm(x)
        x = self.rb1(x0)
        x = self.rb2(torch.cat([x0, x], dim=-1))
        return self.rb3(x)

    def forward(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        h = self.trunk(x)
        return {name: getattr(self, f"head_{name}")(h) for name in self.head_names}


class HyperRes(nn.Module):
    """h + alpha * ReLU(W h + b), alpha a learned scalar."""

    def __init__(self, size: int):
        super().__init__()
        self.weight = nn.Parameter(torch.empty(size, size))
        self.bias = nn.Parameter(torch.empty(size))
        self.alpha = nn.Parameter(torch.full((1,), 0.1))

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return h + self.alpha * F.relu(F.linear(h, self.weight, self.bias))


class HyperNetwork(nn.Module):
    """h = ReLU(fc0(x)); h = h + alpha_i ReLU(res_i(h)); p = connector(h). (The input Norm is
    ``inbetween.norm``, applied by Inbetweener.)"""

    def __init__(self, in_size: int, hidden: int, res_blocks: int, out_size: int):
        super().__init__()
        self.res_blocks = res_blocks
        self.fc0 = nn.Linear(in_size, hidden)
        for i in range(1, res_blocks + 1):
            self.add_module(f"res{i}", HyperRes(hidden))
        self.connector = nn.Linear(hidden, out_size)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = F.relu(self.fc0(x))
        for i in range(1, self.res_blocks + 1):
            h = getattr(self, f"res{i}")(h)
        return self.connector(h)


class FMMLayer(nn.Module):
    """The shared weight and bias of one INR layer."""

    def __init__(self, out_size: int, in_size: int):
        super().__init__()
        self.out_size, self.in_size = out_size, in_size
        self.weight_shared = nn.Parameter(torch.empty(out_size, in_size))
        self.bias_shared = nn.Parameter(torch.empty(out_size))


def time_embedding(tau: torch.Tensor, frequencies: int) -> torch.Tensor:
    """gamma(tau): [..., 1 + 2K]; index 0 is tau, 1 + 2k sin(2^k pi tau), 2 + 2k cos(2^k pi tau)."""
    parts = [tau]
    for k in range(frequencies):
        a = tau * ((2.0 ** k) * math.pi)
        parts.append(torch.sin(a))
        parts.append(torch.cos(a))
    return torch.stack(parts, dim=-1)


class INR(nn.Module):
    """Layers l1..lL and out, evaluated with per-sequence synthesized weights."""

    def __init__(self, layers: Sequence[Tuple[str, int, int]], frequencies: int):
        super().__init__()
        self.layer_names = [name for name, _, _ in layers]
        self.frequencies = frequencies
        for name, o, i in layers:
            self.add_module(name, FMMLayer(o, i))

    def layers(self) -> List[FMMLayer]:
        return [getattr(self, name) for name in self.layer_names]

    def synthesize(self, params: torch.Tensor, rank: int) -> List[Tuple[torch.Tensor, torch.Tensor]]:
        """FMM: params [B, Pc] -> per layer (W [B, out, in], b [B, out]) with
        W = W_shared * 2 sigmoid(A @ B), b = b_shared + db; params sliced per layer as
        [A (out x r), B (r x in), db (out)] in layer order."""
        need = sum(rank * (l.out_size + l.in_size) + l.out_size for l in self.layers())
        if params.dim() != 2 or params.shape[1] != need:
            raise ValueError(f"connector output has shape {list(params.shape)}, the INR needs [B, {need}]")
        batch = params.shape[0]
        out = []
        offset = 0
        for layer in self.layers():
            o, i = layer.out_size, layer.in_size
            A = params[:, offset:offset + o * rank].reshape(batch, o, rank)
            offset += o * rank
            Bm = params[:, offset:offset + rank * i].reshape(batch, rank, i)
            offset += rank * i
            db = params[:, offset:offset + o]
            offset += o
            W = layer.weight_shared * (2.0 * torch.sigmoid(torch.bmm(A, Bm)))
            b = layer.bias_shared + db
            out.append((W, b))
        return out

    def evaluate(self, weights: Sequence[Tuple[torch.Tensor, torch.Tensor]], tau: torch.Tensor) -> torch.Tensor:
        """weights from synthesize (batch B), tau [B, T] -> y [B, T, out_o]."""
        if tau.dim() != 2 or tau.shape[0] != weights[0][0].shape[0]:
            raise ValueError(f"tau must be [B, T] with B = {weights[0][0].shape[0]}, got {list(tau.shape)}")
        g = time_embedding(tau, self.frequencies)  # [B, T, G]
        x = None
        for index, (W, b) in enumerate(weights):
            u = g if x is None else torch.cat([x, g], dim=-1)
            y = torch.einsum("boi,bti->bto", W, u) + b[:, None, :]
            if index == len(weights) - 1:
                return y
            x = F.relu(y)
        raise AssertionError("unreachable")


class Inbetweener(nn.Module):
    """x_h = Norm([theta_1, theta_T, t_T - t_1]) -> hypernetwork -> FMM weights -> INR(tau)."""

    def __init__(self, m: mf.Manifest):
        super().__init__()
        s = m.sizes()
        ib = m["inbetween"]
        self.rank = ib["rank"]
        self.norm = Norm(s.in_h)
        self.hyper = HyperNetwork(s.in_h, ib["hyper_hidden"], ib["hyper_res_blocks"], s.Pc)
        self.inr = INR(s.inr_layers, ib["time_frequencies"])

    def connector_params(self, x_h_raw: torch.Tensor) -> torch.Tensor:
        return self.hyper(self.norm(x_h_raw))

    def synthesize(self, params: torch.Tensor):
        return self.inr.synthesize(params, self.rank)

    def forward(self, x_h_raw: torch.Tensor, tau: torch.Tensor) -> torch.Tensor:
        return self.inr.evaluate(self.synthesize(self.connector_params(x_h_raw)), tau)


class BPS(nn.Module):
    def __init__(self, points: int):
        super().__init__()
        self.register_buffer("basis", torch.zeros(points, 3))

    def forward(self, points: torch.Tensor, R_o: torch.Tensor) -> torch.Tensor:
        return bps_encode(points, R_o, self.basis)


# ----------------------------------------------------------------------------------------------
# rotations and post-processing
# ----------------------------------------------------------------------------------------------

def rot6d_to_matrix(r6: torch.Tensor) -> torch.Tensor:
    """docs/MODEL.md "rows" convention: r6 = first two ROWS of R. [..., 6] -> [..., 3, 3]."""
    a1, a2 = r6[..., 0:3], r6[..., 3:6]
    b1 = a1 / torch.linalg.norm(a1, dim=-1, keepdim=True)
    b2 = a2 - (b1 * a2).sum(-1, keepdim=True) * b1
    b2 = b2 / torch.linalg.norm(b2, dim=-1, keepdim=True)
    b3 = torch.cross(b1, b2, dim=-1)
    return torch.stack([b1, b2, b3], dim=-2)


def matrix_to_rot6d(R: torch.Tensor) -> torch.Tensor:
    """[..., 3, 3] -> [..., 6]: the first two rows."""
    return R[..., :2, :].reshape(*R.shape[:-2], 6)


_TINY = 1e-24


def quaternion_to_matrix(q: torch.Tensor) -> torch.Tensor:
    """(w, x, y, z) unit quaternions [..., 4] -> rotation matrices [..., 3, 3]."""
    w, x, y, z = q.unbind(-1)
    two = 2.0
    m = [
        1 - two * (y * y + z * z), two * (x * y - w * z), two * (x * z + w * y),
        two * (x * y + w * z), 1 - two * (x * x + z * z), two * (y * z - w * x),
        two * (x * z - w * y), two * (y * z + w * x), 1 - two * (x * x + y * y),
    ]
    return torch.stack(m, dim=-1).reshape(*q.shape[:-1], 3, 3)


def matrix_to_quaternion(R: torch.Tensor) -> torch.Tensor:
    """Rotation matrices [..., 3, 3] -> unit quaternions (w, x, y, z) with w >= 0 (Shepperd)."""
    m00, m01, m02 = R[..., 0, 0], R[..., 0, 1], R[..., 0, 2]
    m10, m11, m12 = R[..., 1, 0], R[..., 1, 1], R[..., 1, 2]
    m20, m21, m22 = R[..., 2, 0], R[..., 2, 1], R[..., 2, 2]
    # + _TINY: the square root's gradient at 0 is infinite, and 0 * inf in a discarded branch is
    # NaN (training differentiates through this); 1e-24 changes no value at float32 resolution.
    q_abs = torch.sqrt(torch.clamp(torch.stack([
        1.0 + m00 + m11 + m22,
        1.0 + m00 - m11 - m22,
        1.0 - m00 + m11 - m22,
        1.0 - m00 - m11 + m22,
    ], dim=-1), min=0.0) + _TINY)
    candidates = torch.stack([
        torch.stack([q_abs[..., 0] ** 2, m21 - m12, m02 - m20, m10 - m01], dim=-1),
        torch.stack([m21 - m12, q_abs[..., 1] ** 2, m10 + m01, m02 + m20], dim=-1),
        torch.stack([m02 - m20, m10 + m01, q_abs[..., 2] ** 2, m12 + m21], dim=-1),
        torch.stack([m10 - m01, m20 + m02, m21 + m12, q_abs[..., 3] ** 2], dim=-1),
    ], dim=-2)
    candidates = candidates / (2.0 * torch.clamp(q_abs[..., None], min=0.1))
    best = q_abs.argmax(dim=-1)
    q = torch.gather(candidates, -2, best[..., None, None].expand(*best.shape, 1, 4)).squeeze(-2)
    q = q / torch.linalg.norm(q, dim=-1, keepdim=True)
    return torch.where(q[..., :1] < 0, -q, q)


def slerp_rotation(R0: torch.Tensor, R1: torch.Tensor, s: torch.Tensor) -> torch.Tensor:
    """Quaternion slerp from R0 (s = 0) to R1 (s = 1) along the shorter arc, as matrices.

    Computed as R0 @ (R0^T R1)^s, which is slerp(q0, q1, s) and returns R0 bit-exactly at s = 0.
    R0, R1 [..., 3, 3], s broadcastable to R0.shape[:-2]."""
    q = matrix_to_quaternion(R0.transpose(-1, -2) @ R1)  # w >= 0: the shorter arc
    w, v = q[..., 0], q[..., 1:]
    sin_half = torch.sqrt((v * v).sum(-1) + _TINY)  # |v| with a finite gradient at 0
    half = torch.atan2(sin_half, w)
    s = torch.broadcast_to(s, half.shape)
    ratio = torch.where(sin_half > 1e-12, torch.sin(s * half) / torch.clamp(sin_half, min=1e-12), s)
    qs = torch.cat([torch.cos(s * half)[..., None], v * ratio[..., None]], dim=-1)
    return R0 @ quaternion_to_matrix(qs)


def smoothstep(x: torch.Tensor) -> torch.Tensor:
    return x * x * (3.0 - 2.0 * x)


def check_tau(tau: torch.Tensor) -> None:
    if not bool(torch.all(torch.isfinite(tau))) or bool(torch.any(tau < 0)) or bool(torch.any(tau > 1)):
        raise ValueError("tau must be finite and in [0, 1]")


def postprocess(y: torch.Tensor, theta_1: torch.Tensor, theta_T: torch.Tensor, t_1: torch.Tensor,
                t_T: torch.Tensor, tau: torch.Tensor, joints: int, blend_tau: float):
    """INR output -> per-frame joint rotations and translation.

    y [B, T, out_o] (theta_hat 6D [P6], t_off [3], contact logits), keyframes theta_1/theta_T
    [B, P6] (6D), t_1/t_T [B, 3], tau [B, T]. Returns (R [B, T, J, 3, 3], t [B, T, 3]).

    t(tau) = (1 - tau) t_1 + tau t_T + t_off(tau); for tau < tau_b, s = smoothstep(tau / tau_b),
    pose = slerp(theta_1, theta_hat, s), t = lerp(t_1, t(tau), s); for tau > 1 - tau_b the same
    with theta_T, t_T and x = (1 - tau) / tau_b. tau = 0 and tau = 1 give the keyframes exactly."""
    check_tau(tau)
    if not 0 < blend_tau <= 0.5:
        raise ValueError(f"blend_tau must be in (0, 0.5], got {blend_tau}")
    P6 = 6 * joints
    batch, frames = tau.shape
    R_hat = rot6d_to_matrix(y[..., :P6].reshape(batch, frames, joints, 6))
    tt = tau[..., None]
    t_1b, t_Tb = t_1[:, None, :], t_T[:, None, :]
    traj = (1.0 - tt) * t_1b + tt * t_Tb + y[..., P6:P6 + 3]
    start, end = tau < blend_tau, tau > 1.0 - blend_tau
    s_start = smoothstep(torch.clamp(tau / blend_tau, 0.0, 1.0))
    s_end = smoothstep(torch.clamp((1.0 - tau) / blend_tau, 0.0, 1.0))
    t = torch.where(start[..., None], t_1b + s_start[..., None] * (traj - t_1b),
                    torch.where(end[..., None], t_Tb + s_end[..., None] * (traj - t_Tb), traj))
    # One slerp per blending frame, toward its own row's keyframe: every other frame (most of a
    # long schedule, and of drawn training tau, whose blend frames are spread over the columns)
    # keeps R_hat untouched.
    rows, frames_b = torch.nonzero(start | end, as_tuple=True)
    if rows.numel() == 0:
        return R_hat, t
    at_start = start[rows, frames_b]
    key_6d = torch.where(at_start[:, None], theta_1[rows], theta_T[rows])
    key = rot6d_to_matrix(key_6d.reshape(-1, joints, 6))
    s = torch.where(at_start, s_start[rows, frames_b], s_end[rows, frames_b])
    blended = slerp_rotation(key, R_hat[rows, frames_b], s[:, None])
    return R_hat.index_put((rows, frames_b), blended), t


def bps_encode(points: torch.Tensor, R_o: torch.Tensor, basis: torch.Tensor) -> torch.Tensor:
    """bps[k] = min_j |R_o p_j - b_k| for object-local points p [N, 3] (or [B, N, 3] with R_o
    [B, 3, 3]) and basis [K, 3] -> [K] (or [B, K])."""
    rotated = points @ R_o.transpose(-1, -2)
    diff = basis[..., :, None, :] - rotated[..., None, :, :]
    return torch.sqrt((diff * diff).sum(-1)).min(dim=-1).values


# ----------------------------------------------------------------------------------------------
# input assembly and stage outputs
# ----------------------------------------------------------------------------------------------

def object_sampler_input(z, task_onehot, betas, t_o_init, r_o_init) -> torch.Tensor:
    return torch.cat([z, task_onehot, betas, t_o_init, r_o_init], dim=-1)


def goal_net_input(betas, t_o, bps, goal_onehot, z) -> torch.Tensor:
    return torch.cat([betas, t_o, bps, goal_onehot, z], dim=-1)


def inbetween_input(theta_1, theta_T, t_1, t_T) -> torch.Tensor:
    return torch.cat([theta_1, theta_T, t_T - t_1], dim=-1)


def assemble_object(x: torch.Tensor, t_off: torch.Tensor, r_off: torch.Tensor):
    """From the raw object-sampler input (ending with t_o_init (3), r_o_init (6)) and its heads:
    t_o_final = t_o_init + t_off, R_final = R(r_off) @ R(r_o_init)."""
    t_o_init, r_o_init = x[..., -9:-6], x[..., -6:]
    return t_o_init + t_off, rot6d_to_matrix(r_off) @ rot6d_to_matrix(r_o_init)


# ----------------------------------------------------------------------------------------------
# the whole model
# ----------------------------------------------------------------------------------------------

class Model(nn.Module):
    """All networks of a manifest; state_dict() names are the toho-weights tensor names."""

    def __init__(self, manifest: mf.Manifest):
        super().__init__()
        self.manifest = manifest
        s = manifest.sizes()
        self.sizes = s
        self.object_sampler = CVAEDecoder(s.in_os, manifest["object_sampler"]["hidden"], OBJECT_SAMPLER_HEADS)
        self.goal_net = CVAEDecoder(s.in_gn, manifest["goal_net"]["hidden"], goal_net_heads(manifest))
        self.bps = BPS(manifest["bps"]["points"])
        self.inbetween = Inbetweener(manifest)

    # --- tensors ------------------------------------------------------------------------------
    def tensors(self) -> Dict[str, np.ndarray]:
        """Schema name -> float32 array."""
        return {k: v.detach().cpu().to(torch.float32).numpy().copy() for k, v in sorted(self.state_dict().items())}

    def load_tensors(self, tensors: Mapping[str, np.ndarray]) -> None:
        mf.validate_tensors(self.manifest, tensors)
        own = self.state_dict()
        state = {k: torch.as_tensor(np.asarray(v)).to(own[k].dtype) for k, v in tensors.items()}
        self.load_state_dict(state, strict=True)

    @classmethod
    def load(cls, path) -> "Model":
        tensors, metadata, _ = read_safetensors(path)
        if mf.METADATA_KEY not in metadata:
            raise ValueError(f"{path}: __metadata__ has no '{mf.METADATA_KEY}' key (not a toho-weights file)")
        try:
            manifest = mf.Manifest.from_json(metadata[mf.METADATA_KEY])
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from None
        model = cls(manifest)
        try:
            model.load_tensors(tensors)
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from None
        return model.eval()

    def save(self, path, dtype: str = "F32", dtypes: Optional[Mapping[str, str]] = None) -> None:
        tensors = self.tensors()
        mf.validate_tensors(self.manifest, tensors)
        all_dtypes = {name: dtype for name in tensors}
        all_dtypes.update(dtypes or {})
        write_safetensors(path, tensors, {mf.METADATA_KEY: self.manifest.to_json()}, all_dtypes)

    # --- stages -------------------------------------------------------------------------------
    def sample_object(self, x: torch.Tensor):
        """Raw object-sampler input [B, in_os] -> dict t_off, r_off, t_o_final, R_final."""
        out = self.object_sampler(x)
        out["t_o_final"], out["R_final"] = assemble_object(x, out["t_off"], out["r_off"])
        return out

    def goal(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        return self.goal_net(x)

    def inbetween_motion(self, theta_1, theta_T, t_1, t_T, tau):
        """Keyframes (segment frame) and tau [B, T] -> (R [B, T, J, 3, 3], t [B, T, 3], y)."""
        y = self.inbetween(inbetween_input(theta_1, theta_T, t_1, t_T), tau)
        R, t = postprocess(y, theta_1, theta_T, t_1, t_T, tau, self.manifest.joints, self.manifest.blend_tau)
        return R, t, y


def _uniform(rs: np.random.RandomState, shape, bound: float) -> torch.Tensor:
    return torch.from_numpy(rs.uniform(-bound, bound, size=shape).astype(np.float32))


def init_model(manifest: mf.Manifest, seed: int) -> Model:
    """Untrained weights: PyTorch's default Linear init (weight and bias U(-1/sqrt(in), 1/sqrt(in)),
    also for the INR shared weights), norms mean 0 / std 1, alpha 0.1, bps basis uniform in the
    ball of radius bps.radius. Deterministic in seed (numpy's legacy RandomState stream, which
    does not change between numpy versions)."""
    model = Model(manifest)
    rs = np.random.RandomState(seed)
    state = {}
    expected = mf.expected_tensors(manifest)
    for name, shape in expected.items():
        if name.endswith(".norm.mean"):
            state[name] = torch.zeros(shape)
        elif name.endswith(".norm.std"):
            state[name] = torch.ones(shape)
        elif name.endswith(".alpha"):
            state[name] = torch.full(shape, 0.1)
        elif name == "bps.basis":
            state[name] = torch.from_numpy(uniform_ball(rs, shape[0], manifest["bps"]["radius"]))
        elif name.endswith(".weight") or name.endswith(".weight_shared"):
            state[name] = _uniform(rs, shape, 1.0 / math.sqrt(shape[1]))
        elif name.endswith(".bias") or name.endswith(".bias_shared"):
            weight = name.rsplit(".", 1)[0] + (".weight" if name.endswith(".bias") else ".weight_shared")
            fan_in = expected[weight][1]
            state[name] = _uniform(rs, shape, 1.0 / math.sqrt(fan_in))
        else:
            raise AssertionError(f"no init rule for {name}")
    model.load_tensors({k: v.numpy() for k, v in state.items()})
    return model.eval()


def uniform_ball(rs: np.random.RandomState, count: int, radius: float) -> np.ndarray:
    """count points uniform in the ball of the given radius, float32 [count, 3]."""
    direction = rs.standard_normal((count, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    r = radius * np.cbrt(rs.uniform(0.0, 1.0, size=(count, 1)))
    return (direction * r).astype(np.float32)
