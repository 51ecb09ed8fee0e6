"""Training objective of the motion inbetweener (paper eq. 5, docs/MODEL.md, "Stage 3"), trained
directly (no batch norm; its input Norm holds the training windows' statistics of x_h).

Continuous tau (docs/TRAINING.md, "Continuous τ"): every training step draws fresh tau per
window (`draw_tau`: T sorted values in [0, 1] with 0 and 1, from a mix of schedules), and the
ground truth is interpolated there between the data set's frames (samples.inbetween_targets).
Held-out losses use one fixed off-grid tau set per window (`held_out_tau`), so the kept "best"
state is chosen on tau the training grid never had.

The predicted frames go through the engine's post-processing (toho_ref.modules.postprocess:
trajectory and endpoint blend), then
  L_M = w_pose |R^ - R|_F^2 + w_transl |t^ - t|_1 + w_markers |v^ - v|_1 + w_contact BCE(c^, c)
        + w_floor relu(-y_foot) + w_accel |a^ - a|_1
per frame, with v the body's markers (FK + LBS of the predicted frames, all frames of the batch
at once), the contact term only when the manifest has `contact_head`, y_foot the heights of the 8
foot markers (the ground is y = 0 in the segment frame too), and a the markers' acceleration by
second differences one data frame apart (only when w_accel > 0, on ACCEL_FRAMES extra tau per
window)."""
from __future__ import annotations

import math
from typing import Dict, Optional

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from toho_ref.modules import inbetween_input, postprocess

from .body import FOOT_MARKERS, JOINTS, Body, vertex_positions
from .rotation_checks import flipped_fraction
from .samples import WINDOW, inbetween_targets

WEIGHTS = {"pose": 1.0, "transl": 5.0, "markers": 5.0, "contact": 0.1, "floor": 20.0, "accel": 0.0}
STD_FLOOR = 1e-2  # a feature that barely varies in training must not be amplified at inference

# --- tau draws -------------------------------------------------------------------------------------
# The mix of schedules a training window's tau comes from (probabilities): uniform random values;
# a uniform grid of a random length (other frame rates and durations) with jitter; the engine's
# velocity schedules (dense start / end, piecewise speed curves); the old grid i/63, jittered.
TAU_MIX = {"uniform": 0.25, "grid": 0.30, "dense_start": 0.10, "dense_end": 0.10, "curve": 0.15, "native": 0.10}
GRID_FRAMES = (8, 240)        # length of a drawn grid or velocity schedule
GRID_JITTER = 0.25            # a grid's interior points move by up to this many steps (a random share of it)
DENSE_RATIO = (1.01, 1.08)    # tau_dense_start / tau_dense_end ratio q
DENSE_SPREAD = 200.0          # q^(n-1) at most (the last interval 200x the first): n shrinks for large q
CURVE_SPEED = (1.0 / 3.0, 3.0)  # speed-curve knots, log-uniform
NATIVE = 64                   # the grid the first model was trained on: i / 63
HELD_OUT_TAU_SEED = 20240     # the held-out tau are the same for every run and seed
ACCEL_FRAMES = 8              # stencils (3 tau each) per window for the acceleration term


# The draws run in numpy (a few microseconds an operation, against torch's ten or more on these
# small vectors); its generator is seeded from the caller's torch generator, so a run stays a
# pure function of its seed.

def _rng(gen: Optional[torch.Generator]) -> np.random.Generator:
    return np.random.default_rng(int(torch.randint(0, 2 ** 62, (1,), generator=gen)))


def tau_grid(n: int, rng=None, jitter: float = 0.0) -> np.ndarray:
    """i / (n - 1), interior points moved by up to `jitter` steps (uniform; below half a step
    keeps the order)."""
    tau = np.linspace(0.0, 1.0, n)
    if jitter > 0 and n > 2:
        tau[1:-1] += rng.uniform(-1.0, 1.0, n - 2) * (jitter / (n - 1))
    return tau


def tau_dense_start(n: int, q: float) -> np.ndarray:
    """The engine's tau_dense_start (runtime/pipeline/tau_schedule.cpp): tau_i = (q^i - 1) / (q^(n-1) - 1),
    intervals growing by q (q > 1: small steps at the start)."""
    i = np.arange(n, dtype=np.float64)
    if n == 1 or q == 1.0:
        return i / max(1, n - 1)
    lq = math.log(q)
    return np.expm1(i * lq) / math.expm1((n - 1) * lq)


def tau_dense_end(n: int, q: float) -> np.ndarray:
    """The mirror image (the engine's tau_dense_end): small steps at the end."""
    return (1.0 - tau_dense_start(n, q))[::-1].copy()


def tau_speed_curve(knots: np.ndarray, speeds: np.ndarray, n: int) -> np.ndarray:
    """The engine's tau_speed_curve: n tau equally spaced in time, where the time to reach tau is
    the integral of 1 / v, v piecewise linear through (knots, speeds) (knots from 0 to 1, speeds
    > 0). In closed form per piece, as the engine: time (x - a) / v_a log1p(u) / u, u = slope
    (x - a) / v_a, and its inverse."""
    knots, speeds = np.asarray(knots, np.float64), np.asarray(speeds, np.float64)
    width = np.diff(knots)
    slope = np.diff(speeds) / width
    u = slope * width / speeds[:-1]
    ratio = np.where(np.abs(u) > 1e-12, np.log1p(u) / np.where(u == 0, 1.0, u), 1.0)
    piece_time = width / speeds[:-1] * ratio
    start = np.concatenate([[0.0], np.cumsum(piece_time)])
    t = np.linspace(0.0, start[-1], n)
    k = np.clip(np.searchsorted(start, t, side="right") - 1, 0, len(width) - 1)
    dt = t - start[k]
    w = slope[k] * dt
    factor = np.where(np.abs(w) > 1e-12, np.expm1(w) / np.where(w == 0, 1.0, w), 1.0)
    x = knots[k] + speeds[k] * dt * factor
    x = np.clip(x, knots[k], knots[k + 1])
    x[0], x[-1] = 0.0, 1.0
    return x


def fit_length(tau: np.ndarray, T: int, rng) -> np.ndarray:
    """A schedule of n values (its first 0, its last 1) as exactly T sorted values: the two ends and
    T - 2 of the interior values picked at random when n > T; all of them plus T - n uniform
    values when n < T."""
    n = len(tau)
    if n > T:
        pick = rng.choice(n - 2, T - 2, replace=False) + 1
        tau = np.concatenate([tau[:1], tau[pick], tau[-1:]])
    elif n < T:
        tau = np.concatenate([tau, rng.uniform(0.0, 1.0, T - n)])
    return np.sort(tau)


def draw_schedule(kind: str, T: int, rng) -> np.ndarray:
    """One window's tau (float64, T sorted values in [0, 1], 0 and 1 at the ends) of one kind of
    TAU_MIX."""
    if kind == "uniform":
        tau = np.concatenate([[0.0], rng.uniform(0.0, 1.0, T - 2), [1.0]])
    elif kind == "grid":
        tau = tau_grid(int(rng.integers(GRID_FRAMES[0], GRID_FRAMES[1] + 1)), rng, GRID_JITTER * rng.uniform())
    elif kind in ("dense_start", "dense_end"):
        q = rng.uniform(*DENSE_RATIO)
        top = min(GRID_FRAMES[1], 1 + int(math.log(DENSE_SPREAD) / math.log(q)))
        n = int(rng.integers(GRID_FRAMES[0], top + 1))
        tau = (tau_dense_start if kind == "dense_start" else tau_dense_end)(n, q)
    elif kind == "curve":
        knots = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 1.0, int(rng.integers(1, 4)))), [1.0]])
        speeds = np.exp(rng.uniform(math.log(CURVE_SPEED[0]), math.log(CURVE_SPEED[1]), len(knots)))
        tau = tau_speed_curve(knots, speeds, int(rng.integers(GRID_FRAMES[0], GRID_FRAMES[1] + 1)))
    elif kind == "native":
        tau = tau_grid(NATIVE, rng, GRID_JITTER * rng.uniform())
    else:
        raise ValueError(f"unknown tau schedule '{kind}' (one of {sorted(TAU_MIX)})")
    tau = fit_length(np.clip(tau, 0.0, 1.0), T, rng)
    tau[0], tau[-1] = 0.0, 1.0
    return tau


def draw_tau(batch: int, T: int = WINDOW, gen: Optional[torch.Generator] = None, mix: Optional[Dict] = None) -> torch.Tensor:
    """Fresh tau for `batch` windows: [batch, T] float32, each row sorted in [0, 1] with tau 0 and
    1 at its ends, its schedule drawn from `mix` (default TAU_MIX)."""
    if T < 2:
        raise ValueError(f"a window needs at least 2 tau (0 and 1), got {T}")
    rng = _rng(gen)
    mix = mix or TAU_MIX
    kinds = list(mix)
    p = np.asarray([float(mix[k]) for k in kinds])
    choice = rng.choice(len(kinds), batch, p=p / p.sum())
    rows = np.stack([draw_schedule(kinds[c], T, rng) for c in choice])
    return torch.from_numpy(rows.astype(np.float32))


def held_out_tau(count: int, T: int = WINDOW, seed: int = HELD_OUT_TAU_SEED) -> torch.Tensor:
    """The held-out tau of `count` windows: per window (row k for window k), 0, 1 and T - 2
    uniform random values from a fixed seed, sorted: off the i/63 grid, the same in every run."""
    g = torch.Generator().manual_seed(seed)
    inner = torch.rand(count, T - 2, generator=g, dtype=torch.float64).sort(1).values
    return torch.cat([torch.zeros(count, 1, dtype=torch.float64), inner, torch.ones(count, 1, dtype=torch.float64)],
                     1).to(torch.float32)


# --- the objective ---------------------------------------------------------------------------------

class InbetweenObjective:
    name = "inbetween"

    def __init__(self, tm, samples: Dict, body: Body, weights: Optional[Dict[str, float]] = None, seed: int = 0,
                 tau_mix: Optional[Dict[str, float]] = None):
        self.tm, self.samples, self.data, self.body = tm, samples, samples["inbetween"], body
        self.default_weights = WEIGHTS
        self.weights = dict(WEIGHTS, **(weights or {}))
        m = tm.manifest
        self.contacts = m["inbetween"]["contact_markers"] if m["inbetween"]["contact_head"] else 0
        d = self.data
        self.x_h = inbetween_input(d["theta_1"], d["theta_T"], d["t_1"], d["t_T"])
        self.gen = torch.Generator().manual_seed(seed)  # the training tau and stencils
        self.tau_mix = dict(tau_mix or TAU_MIX)
        unknown = set(self.tau_mix) - set(TAU_MIX)
        if unknown:
            raise ValueError(f"unknown tau schedules {sorted(unknown)} (known: {', '.join(TAU_MIX)})")
        self._held_out_tau = self._held_out_centres = None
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

    def tau(self, ids: torch.Tensor, stochastic: bool) -> torch.Tensor:
        """Fresh draws for training, the fixed held-out set (row = window id) otherwise."""
        if stochastic:
            return draw_tau(len(ids), WINDOW, self.gen, self.tau_mix)
        if self._held_out_tau is None:
            self._held_out_tau = held_out_tau(len(self.data["seq"]))
        return self._held_out_tau[ids]

    def frame_step(self, ids: torch.Tensor) -> torch.Tensor:
        """One data frame in tau per window [B, 1] (at most 1/3, for windows of 2 or 3 frames)."""
        d = self.data
        return torch.clamp(1.0 / (d["last"][ids] - d["first"][ids]).to(torch.float32), max=1.0 / 3.0)[:, None]

    def accel_tau(self, ids: torch.Tensor, stochastic: bool):
        """Stencils c - h, c, c + h [B, 3K] (h one data frame) at K centres c in [h, 1 - h]:
        fresh for training, fixed (from the held-out tau's seed) otherwise."""
        h = self.frame_step(ids)
        if stochastic:
            u = torch.rand(len(ids), ACCEL_FRAMES, generator=self.gen)
        else:
            if self._held_out_centres is None:
                self._held_out_centres = held_out_tau(len(self.data["seq"]), ACCEL_FRAMES + 2, HELD_OUT_TAU_SEED + 1)
            u = self._held_out_centres[ids, 1:-1]
        c = h + (1.0 - 2.0 * h) * u
        return torch.cat([c - h, c, c + h], 1).clamp(0.0, 1.0), h

    def predict(self, ids: torch.Tensor, tau: torch.Tensor, net=None):
        """The post-processed prediction at tau [B, T]: (y, R, t, markers)."""
        d, m = self.data, self.tm.manifest
        net = net if net is not None else self.tm.inbetween
        th1, thT, t1, tT = d["theta_1"][ids], d["theta_T"][ids], d["t_1"][ids], d["t_T"][ids]
        y = net(self.x_h[ids], tau)
        R, t = postprocess(y, th1, thT, t1, tT, tau, m.joints, m.blend_tau)
        B, T = tau.shape
        betas = self.samples["betas"][d["seq"][ids]][:, None, :].expand(B, T, -1).reshape(B * T, -1)
        markers = vertex_positions(self.body, betas, R.reshape(B * T, JOINTS, 3, 3), t.reshape(B * T, 3),
                                   self.body.marker_vertices).reshape(B, T, -1, 3)
        return y, R, t, markers

    def loss(self, ids: torch.Tensor, progress: float, stochastic: bool = True, net=None):
        m = self.tm.manifest
        tau = self.tau(ids, stochastic)
        target = inbetween_targets(self.samples, ids, tau)
        T = tau.shape[1]
        accel = self.weights.get("accel", 0.0) > 0
        if accel:  # one network call for both tau sets: the hypernetwork runs once
            stencil, h = self.accel_tau(ids, stochastic)
            y, R, t, markers = self.predict(ids, torch.cat([tau, stencil], 1), net)
            y, R, t, m_stencil, markers = y[:, :T], R[:, :T], t[:, :T], markers[:, T:], markers[:, :T]
        else:
            y, R, t, markers = self.predict(ids, tau, net)
        parts_t = {
            "pose": ((R - target["R"]) ** 2).sum((-1, -2)).mean(),
            "transl": (t - target["t"]).abs().mean(),
            "markers": (markers - target["markers"]).abs().mean(),
            "floor": torch.relu(-markers[:, :, FOOT_MARKERS, 1]).mean(),
        }
        if self.contacts:
            P = 6 * m.joints + 3
            parts_t["contact"] = F.binary_cross_entropy_with_logits(y[..., P:P + self.contacts],
                                                                    target["contacts"][..., :self.contacts])
        if accel:
            gt = inbetween_targets(self.samples, ids, stencil, keys=("markers",))["markers"]
            K = stencil.shape[1] // 3
            fps = float(self.samples["fps"])
            second = lambda x: (x[:, :K] - 2.0 * x[:, K:2 * K] + x[:, 2 * K:]) * fps ** 2  # m/s^2
            # h is one data frame (1 / fps) except in windows of 2 or 3 frames
            scale = (1.0 / (h * (self.data["last"][ids] - self.data["first"][ids])[:, None])) ** 2
            parts_t["accel"] = ((second(m_stencil) - second(gt)) * scale[..., None, None]).abs().mean()
        total = sum(self.weights[k] * v for k, v in parts_t.items())
        parts = {k: v.item() for k, v in parts_t.items()}
        if not stochastic:
            parts["flips"] = flipped_fraction(R, target["R"])
        return total, parts

    def smoothness(self, ids: torch.Tensor, fps: float = 30.0, chunk: int = 32, net=None) -> Dict[str, float]:
        """The motion of windows `ids` played at `fps` (uniform tau, round(seconds * fps) + 1
        frames, the windows grouped by length): mean |acceleration| of the markers (m/s^2, second
        differences, interior frames) and the largest pelvis step between frames (m), predicted
        and ground truth (interpolated at the same tau), the mean lowest foot marker (m) and the
        marker error (mean L2, m)."""
        d = self.data
        data_fps = float(self.samples["fps"])
        n = torch.round((d["last"][ids] - d["first"][ids]).double() * fps / data_fps).long() + 1
        n = torch.clamp(n, min=3)
        sums = {"accel": 0.0, "accel_gt": 0.0, "pelvis_step_max": 0.0, "pelvis_step_max_gt": 0.0,
                "foot_min": 0.0, "foot_min_gt": 0.0, "marker_error": 0.0}
        frames = 0
        windows = 0
        with torch.no_grad():
            for length in torch.unique(n).tolist():
                group = ids[n == length]
                for a in range(0, len(group), chunk):
                    part = group[a:a + chunk]
                    tau = torch.linspace(0.0, 1.0, length).expand(len(part), length).contiguous()
                    _, _, t, markers = self.predict(part, tau, net)
                    target = inbetween_targets(self.samples, part, tau, keys=("t", "markers"))
                    for suffix, (mk, tr) in {"": (markers, t), "_gt": (target["markers"], target["t"])}.items():
                        acc = (mk[:, 2:] - 2 * mk[:, 1:-1] + mk[:, :-2]).norm(dim=-1) * fps ** 2
                        sums["accel" + suffix] += acc.mean((1, 2)).sum().item() * (length - 2)
                        step = (tr[:, 1:] - tr[:, :-1]).norm(dim=-1).max(1).values
                        sums["pelvis_step_max" + suffix] = max(sums["pelvis_step_max" + suffix], step.max().item())
                        sums["foot_min" + suffix] += mk[:, :, FOOT_MARKERS, 1].amin((1, 2)).sum().item()
                    sums["marker_error"] += (markers - target["markers"]).norm(dim=-1).mean((1, 2)).sum().item() * length
                    frames += len(part) * length
                    windows += len(part)
        interior = max(1, frames - 2 * windows)
        return {"fps": fps, "windows": windows,
                "accel": sums["accel"] / interior, "accel_gt": sums["accel_gt"] / interior,
                "pelvis_step_max": sums["pelvis_step_max"], "pelvis_step_max_gt": sums["pelvis_step_max_gt"],
                "foot_min": sums["foot_min"] / max(1, windows), "foot_min_gt": sums["foot_min_gt"] / max(1, windows),
                "marker_error": sums["marker_error"] / max(1, frames)}
