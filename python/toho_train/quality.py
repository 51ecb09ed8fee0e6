"""The motion quality gate (docs/TRAINING.md, "Quality gate"): the metric functions and the one
table of thresholds that `python/tools/evaluate.py --gate` and the tests share.

Everything here is numpy on arrays the caller has already made (joint and marker positions in
the world frame, metres, y up, the ground at y = 0; times in seconds), so the metrics can be
tested on synthetic curves without the engine, the body or torch.

The gate looks at motion sampled at τ the model was not trained on (the default model saw only
τ = i/63): a network that is smooth between its training τ passes, one that jitters there fails
the acceleration, native-grid and path rows long before a viewer would call it broken.
"""
from __future__ import annotations

import fnmatch

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import numpy as np

# ----------------------------------------------------------------------------------------------
# the thresholds: the only place they are written down
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Threshold:
    value: float
    op: str           # "<=" or ">="; the row's value passes when `value OP threshold`
    unit: str
    what: str


THRESHOLDS: Dict[str, Threshold] = {
    # A. off-grid smoothness
    "accel_ratio": Threshold(1.5, "<=", "x ground truth",
                             "mean joint acceleration (55 joints, second differences over time) / the ground truth's "
                             "on the same requests"),
    "native_deviation_cm": Threshold(1.0, "<=", "cm",
                                     "max over frames and joints of the distance to the Catmull-Rom interpolation "
                                     "(uniform in τ) of the same request sampled at uniform:64"),
    "path_error": Threshold(0.05, "<=", "relative",
                            "|approach pelvis path length - the ground truth's| / the ground truth's (horizontal "
                            "pelvis displacement summed over the approach)"),
    "path_floor_cm": Threshold(2.0, "<=", "cm",
                               "the path rows pass anyway when the absolute path error is at most this (walks "
                               "shorter than 40 cm)"),
    # B. held-out requests
    "palm_touch_mean_cm": Threshold(2.0, "<=", "cm", "palm marker to the object's surface at the touch frame, mean"),
    "palm_touch_p95_cm": Threshold(5.0, "<=", "cm", "palm marker to the object's surface at the touch frame, 95th "
                                                    "percentile"),
    "penetration_mean_cm": Threshold(0.5, "<=", "cm",
                                     "depth of the 6 right-hand markers inside the object (0 outside), mean over the "
                                     "manipulation frames and markers"),
    "skating_ratio": Threshold(1.2, "<=", "x ground truth",
                               "foot-skating ratio (evaluate.py's) / the ground truth's at the same frame rates"),
    "lowest_foot_cm": Threshold(-1.0, ">=", "cm", "lowest foot point (sole vertices and foot markers) over all frames"),
    "object_still_mm": Threshold(1.0, "<=", "mm",
                                 "largest displacement of any object surface point before the touch frame"),
    "airborne_frames": Threshold(0.0, "<=", "frames",
                                 "manipulation frames with both feet more than AIRBORNE_HEIGHT_M above the floor"),
    # C. named scenarios
    "scenario_palm_touch_cm": Threshold(5.0, "<=", "cm", "palm marker to the object's surface at the touch frame"),
}

AIRBORNE_HEIGHT_M = 0.03     # a foot whose every marker is higher than this is off the floor
FOOT_HEIGHT_M = 0.05         # foot skating: a foot marker this close to the ground counts as on it
FOOT_STEP_M_AT_30 = 0.0025   # ... and skates when it moves more than this per frame at 30 fps (7.5 cm/s)
MARKERS_HAND = slice(0, 6)   # right palm, 5 right fingertips (body npz marker order)
MARKERS_FOOT = slice(6, 14)  # L/R heel, L/R big toe, L/R small toe, L/R ball
LEFT_FOOT, RIGHT_FOOT = [6, 8, 10, 12], [7, 9, 11, 13]
NATIVE_FRAMES = 64           # the uniform τ grid the native-grid curve is sampled on


def check(value: Optional[float], key: str, scale: float = 1.0) -> Optional[bool]:
    """Whether `value` passes THRESHOLDS[key] (its value times `scale`); None when value is None."""
    if value is None or not np.isfinite(value):
        return None
    t = THRESHOLDS[key]
    limit = t.value * scale
    return bool(value <= limit) if t.op == "<=" else bool(value >= limit)


# ----------------------------------------------------------------------------------------------
# A. smoothness
# ----------------------------------------------------------------------------------------------

def second_derivative(x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """x [N, ...] sampled at increasing times t [N] -> d²x/dt² at the N - 2 interior samples, the
    three-point formula for uneven steps (exact for quadratics; for an even step h it is
    (x[i+1] - 2 x[i] + x[i-1]) / h²)."""
    x = np.asarray(x, np.float64)
    t = np.asarray(t, np.float64)
    if x.shape[0] < 3:
        return np.zeros((0,) + x.shape[1:])
    h = np.diff(t)
    if np.any(h <= 0):
        raise ValueError("second_derivative: times must increase strictly")
    shape = (-1,) + (1,) * (x.ndim - 1)
    v = np.diff(x, axis=0) / h.reshape(shape)
    return 2.0 * (v[1:] - v[:-1]) / (h[1:] + h[:-1]).reshape(shape)


def joint_accelerations(joints: np.ndarray, time: np.ndarray) -> np.ndarray:
    """joints [N, J, 3], time [N] -> |acceleration| [N - 2, J], m/s²."""
    return np.linalg.norm(second_derivative(joints, time), axis=-1)


def mean_joint_acceleration(joints: np.ndarray, time: np.ndarray) -> float:
    a = joint_accelerations(joints, time)
    return float(a.mean()) if a.size else 0.0


def catmull_rom(grid: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Uniform Catmull-Rom through samples grid [M, ...] at τ_k = k / (M - 1), evaluated at tau [Q]
    -> [Q, ...]. Each interval [τ_k, τ_k+1] is the cubic Hermite curve with the tangents
    (P_k+1 - P_k-1) / 2; the phantom points beyond the ends continue the parabola through the
    three end samples (P_-1 = 3 P_0 - 3 P_1 + P_2), so quadratics are reproduced exactly, ends
    included. M >= 3."""
    P = np.asarray(grid, np.float64)
    M = P.shape[0]
    if M < 3:
        raise ValueError("catmull_rom: needs at least 3 samples")
    ext = np.concatenate([(3 * P[0] - 3 * P[1] + P[2])[None], P, (3 * P[-1] - 3 * P[-2] + P[-3])[None]])
    u = np.clip(np.asarray(tau, np.float64), 0.0, 1.0) * (M - 1)
    k = np.clip(np.floor(u).astype(np.int64), 0, M - 2)
    s = (u - k).reshape((-1,) + (1,) * (P.ndim - 1))
    p0, p1, p2, p3 = ext[k], ext[k + 1], ext[k + 2], ext[k + 3]
    return 0.5 * (2 * p1 + (p2 - p0) * s + (2 * p0 - 5 * p1 + 4 * p2 - p3) * s ** 2
                  + (3 * p1 - p0 - 3 * p2 + p3) * s ** 3)


def native_grid_deviation(native_joints: np.ndarray, native_segment: np.ndarray, joints: np.ndarray,
                          tau: np.ndarray, segment: np.ndarray) -> np.ndarray:
    """Distance [N, J] of each frame's joints from the native-grid curve: the same request sampled
    at NATIVE_FRAMES uniform τ per segment (native_joints [2 M - 1, J, 3] in output order: the
    approach's M frames, then the manipulation's M - 1, the touch frame shared), Catmull-Rom
    interpolated per segment at the frame's τ."""
    native_joints = np.asarray(native_joints, np.float64)
    native_segment = np.asarray(native_segment)
    approach = native_joints[native_segment == 0]
    manipulation = np.concatenate([approach[-1:], native_joints[native_segment == 1]])
    out = np.zeros(joints.shape[:2])
    for s, grid in ((0, approach), (1, manipulation)):
        rows = np.asarray(segment) == s
        if rows.any():
            ref = catmull_rom(grid, np.asarray(tau, np.float64)[rows])
            out[rows] = np.linalg.norm(np.asarray(joints, np.float64)[rows] - ref, axis=-1)
    return out


def pelvis_path_length(pelvis: np.ndarray, segment: np.ndarray) -> float:
    """Sum of the horizontal (x, z) displacements of the pelvis [N, 3] over the approach frames
    (segment 0, the touch frame included), metres."""
    p = np.asarray(pelvis, np.float64)[np.asarray(segment) == 0][:, [0, 2]]
    return float(np.linalg.norm(np.diff(p, axis=0), axis=-1).sum())


def pelvis_chord(pelvis: np.ndarray, segment: np.ndarray) -> float:
    """The straight walk: horizontal distance from the first to the last approach frame's pelvis."""
    p = np.asarray(pelvis, np.float64)[np.asarray(segment) == 0][:, [0, 2]]
    return float(np.linalg.norm(p[-1] - p[0]))


def path_error(path: float, reference: float) -> Dict[str, float]:
    """The path row's figures: relative and absolute error, and whether it passes (relative
    within THRESHOLDS['path_error'], or absolute within 'path_floor_cm')."""
    err = abs(path - reference)
    rel = err / max(reference, 1e-9)
    ok = rel <= THRESHOLDS["path_error"].value or 100.0 * err <= THRESHOLDS["path_floor_cm"].value
    return {"relative": rel, "absolute_cm": 100.0 * err, "path_m": path, "reference_m": reference, "pass": bool(ok)}


def smoothness(m: Dict[str, np.ndarray], native: Dict[str, np.ndarray], gt: Optional[Dict[str, np.ndarray]] = None,
               gt_native: Optional[Dict[str, np.ndarray]] = None) -> Dict[str, object]:
    """The A figures of one motion. Each argument is a dict of `joints` [N, 55, 3], `time` [N],
    `tau` [N] and `segment` [N] (0 approach, 1 manipulation, the touch frame once, in segment 0):
    m the motion at the schedule under test, native the same request at NATIVE_FRAMES uniform τ per
    segment, gt the ground truth at the schedule (or a uniform one as dense), gt_native the ground
    truth at NATIVE_FRAMES per segment (its own native-grid deviation is subtracted, per joint)."""
    a = joint_accelerations(m["joints"], m["time"])
    dev = native_grid_deviation(native["joints"], native["segment"], m["joints"], m["tau"], m["segment"])
    pelvis = np.asarray(m["joints"], np.float64)[:, 0]
    out: Dict[str, object] = {
        "frames": int(len(m["time"])), "accel": float(a.mean()) if a.size else 0.0, "accel_sum": float(a.sum()),
        "accel_count": int(a.size), "native_max_cm": 100 * float(dev.max()), "native_mean_cm": 100 * float(dev.mean()),
        "path_m": pelvis_path_length(pelvis, m["segment"]), "chord_m": pelvis_chord(pelvis, m["segment"]),
        "max_pelvis_step_cm": 100 * float(np.linalg.norm(np.diff(pelvis[:, [0, 2]], axis=0), axis=-1).max()),
    }
    allowance = np.zeros(dev.shape[1])
    if gt is not None:
        ag = joint_accelerations(gt["joints"], gt["time"])
        out.update(gt_accel=float(ag.mean()), gt_accel_sum=float(ag.sum()), gt_accel_count=int(ag.size),
                   gt_path_m=pelvis_path_length(np.asarray(gt["joints"])[:, 0], gt["segment"]))
        if gt_native is not None:
            gdev = native_grid_deviation(gt_native["joints"], gt_native["segment"], gt["joints"], gt["tau"], gt["segment"])
            allowance = gdev.max(axis=0)
            out["gt_native_max_cm"] = 100 * float(gdev.max())
    excess = dev.max(axis=0) - allowance
    j = int(np.argmax(excess))
    out.update(native_excess_cm=100 * float(excess[j]), native_excess_joint=j)
    return out


def smoothness_rows(gate: "Gate", prefix: str, figures: Sequence[tuple], straight: bool = False,
                    fallback_gt_accel: Optional[float] = None) -> None:
    """The three A rows of one schedule for (name, smoothness figures) pairs: the acceleration
    ratio pooled over their frames, the worst native-grid excess and the worst path error (against
    the ground truth's path, or with `straight` the straight walk: the approach's chord)."""
    if not figures:
        gate.add(f"{prefix}.accel_ratio", None, "accel_ratio", note="no output")
        return
    gen = sum(f["accel_sum"] for _, f in figures) / max(1, sum(f["accel_count"] for _, f in figures))
    with_gt = [f for _, f in figures if "gt_accel_sum" in f]
    gt = (sum(f["gt_accel_sum"] for f in with_gt) / max(1, sum(f["gt_accel_count"] for f in with_gt))
          if with_gt else fallback_gt_accel)
    source = (figures[0][1].get("gt_source", "ground truth") if len(figures) == 1 and with_gt else
              f"{len(with_gt)} ground-truth sequences" if with_gt else "fallback: the held-out ground truth pooled")
    gate.add(f"{prefix}.accel_ratio", gen / gt if gt else None, "accel_ratio",
             note=f"{gen:.3g} vs {gt if gt is None else format(gt, '.3g')} m/s² ({source})")
    name, f = max(figures, key=lambda x: x[1]["native_excess_cm"])
    gate.add(f"{prefix}.native_excess_cm", f["native_excess_cm"], "native_deviation_cm",
             note=(f"{name}: " if len(figures) > 1 else "") + f"joint {f['native_excess_joint']}, max {f['native_max_cm']:.3g}"
                  f" cm, mean {f['native_mean_cm']:.2g} cm; the ground truth's own max "
                  + (f"{f['gt_native_max_cm']:.3g} cm" if "gt_native_max_cm" in f else "- (none subtracted)"))
    paths = []
    for name, f in figures:
        ref = f["chord_m"] if straight else f.get("gt_path_m")
        if ref is not None:
            paths.append((name, path_error(f["path_m"], ref), f))
    if not paths:
        gate.skip(f"{prefix}.path_error", "path_error", "no ground-truth path")
        return
    name, p, f = max(paths, key=lambda x: (not x[1]["pass"], x[1]["relative"]))
    gate.add(f"{prefix}.path_error", p["relative"], "path_error", passed=all(q["pass"] for _, q, _ in paths),
             note=(f"{name}: " if len(paths) > 1 else "") + f"path {p['path_m']:.3f} m vs "
                  + ("straight " if straight else "ground truth ") + f"{p['reference_m']:.3f} m; max pelvis step "
                  f"{f['max_pelvis_step_cm']:.3g} cm")


def stratified_tau(rng: np.random.Generator, frames: int, jitter: float = 0.4) -> np.ndarray:
    """A random τ vector of `frames` values, sorted, 0 and 1 included: the interior values are
    (i + δ_i) / (frames - 1) with δ_i uniform in [-jitter, jitter] (jitter < 0.5 keeps them in
    order and at least (1 - 2 jitter) / (frames - 1) apart, so second differences stay above
    float32 rounding). Rounded to float32 and back, as the engine parses them."""
    i = np.arange(1, frames - 1, dtype=np.float64)
    tau = np.concatenate([[0.0], (i + rng.uniform(-jitter, jitter, i.size)) / (frames - 1), [1.0]])
    return tau.astype(np.float32).astype(np.float64)


# ----------------------------------------------------------------------------------------------
# B / C. contact, feet, object
# ----------------------------------------------------------------------------------------------

def foot_skating(markers: np.ndarray, fps: float, ground: float = 0.0):
    """markers [N, 14, 3] -> (skating transitions, transitions, mean lowest foot height m): a
    transition n-1 -> n skates when a foot marker is within FOOT_HEIGHT_M of the ground at both
    frames and moves more than FOOT_STEP_M_AT_30 * 30 / fps horizontally."""
    feet = markers[:, MARKERS_FOOT]
    h = feet[..., 1] - ground
    low = (h[1:] < FOOT_HEIGHT_M) & (h[:-1] < FOOT_HEIGHT_M)
    step = np.linalg.norm(feet[1:, :, [0, 2]] - feet[:-1, :, [0, 2]], axis=-1)
    skate = low & (step > FOOT_STEP_M_AT_30 * 30.0 / fps)
    return int(skate.any(axis=1).sum()), int(len(feet) - 1), float(h.min(axis=1).mean())


def airborne_frames(markers: np.ndarray, segment: np.ndarray, height: float = AIRBORNE_HEIGHT_M,
                    ground: float = 0.0) -> int:
    """Manipulation frames (segment 1) in which every marker of the left foot and every marker of
    the right foot is more than `height` above the ground."""
    m = np.asarray(markers)[np.asarray(segment) == 1]
    left = m[:, LEFT_FOOT, 1].min(axis=1) - ground
    right = m[:, RIGHT_FOOT, 1].min(axis=1) - ground
    return int(((left > height) & (right > height)).sum())


def object_motion_before_touch(obj_R: np.ndarray, obj_t: np.ndarray, segment: np.ndarray,
                               points: np.ndarray) -> float:
    """Largest displacement (m) of any object point from its frame-0 place over the approach
    frames before the touch frame (segment 0 but its last frame)."""
    rows = np.where(np.asarray(segment) == 0)[0][:-1]
    if rows.size == 0:
        return 0.0
    p = np.asarray(points, np.float64)
    R, t = np.asarray(obj_R, np.float64)[rows], np.asarray(obj_t, np.float64)[rows]
    world = p[None] @ R.transpose(0, 2, 1) + t[:, None]
    return float(np.linalg.norm(world - world[:1], axis=-1).max())


def _closest_on_triangles(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Squared distance from points p [P, 1, 3] to triangles (a, b, c) [1, T, 3] -> [P, T]
    (Ericson, Real-Time Collision Detection 5.1.5, vectorized over the regions)."""
    ab, ac = b - a, c - a
    ap = p - a
    d1, d2 = (ab * ap).sum(-1), (ac * ap).sum(-1)
    bp = p - b
    d3, d4 = (ab * bp).sum(-1), (ac * bp).sum(-1)
    cp = p - c
    d5, d6 = (ab * cp).sum(-1), (ac * cp).sum(-1)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    denom = va + vb + vc
    denom = np.where(np.abs(denom) < 1e-30, 1e-30, denom)
    v = vb / denom
    w = vc / denom
    q = a + ab * v[..., None] + ac * w[..., None]  # inside the face
    # Edges and vertices: Ericson's early returns in reverse order, so the first test that holds wins.
    t_bc = np.clip((d4 - d3) / np.where(np.abs((d4 - d3) + (d5 - d6)) < 1e-30, 1e-30, (d4 - d3) + (d5 - d6)), 0, 1)
    on_bc = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
    q = np.where(on_bc[..., None], b + (c - b) * t_bc[..., None], q)
    t_ac = np.clip(d2 / np.where(np.abs(d2 - d6) < 1e-30, 1e-30, d2 - d6), 0, 1)
    on_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
    q = np.where(on_ac[..., None], a + ac * t_ac[..., None], q)
    q = np.where(((d6 >= 0) & (d5 <= d6))[..., None], np.broadcast_to(c, q.shape), q)
    t_ab = np.clip(d1 / np.where(np.abs(d1 - d3) < 1e-30, 1e-30, d1 - d3), 0, 1)
    on_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
    q = np.where(on_ab[..., None], a + ab * t_ab[..., None], q)
    q = np.where(((d3 >= 0) & (d4 <= d3))[..., None], np.broadcast_to(b, q.shape), q)
    q = np.where(((d1 <= 0) & (d2 <= 0))[..., None], np.broadcast_to(a, q.shape), q)
    return ((p - q) ** 2).sum(-1)


def signed_distance(points: np.ndarray, vertices: np.ndarray, triangles: np.ndarray, chunk: int = 400_000) -> np.ndarray:
    """Signed distance (m) from points [P, 3] to a closed, outward-oriented triangle mesh (the
    built-in objects: `toho object NAME --npz` vertices and triangles), negative inside: the exact
    distance to the nearest triangle, and inside where the generalized winding number (the sum of
    the triangles' signed solid angles over 4π) exceeds 1/2."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    V = np.asarray(vertices, np.float64)
    F = np.asarray(triangles, np.int64)
    a, b, c = V[F[:, 0]][None], V[F[:, 1]][None], V[F[:, 2]][None]
    out = np.empty(len(p))
    step = max(1, chunk // max(1, len(F)))
    for i in range(0, len(p), step):
        q = p[i:i + step, None, :]
        d2 = _closest_on_triangles(q, a, b, c).min(axis=1)
        x, y, z = a - q, b - q, c - q
        lx, ly, lz = (np.linalg.norm(v, axis=-1) for v in (x, y, z))
        num = (x * np.cross(y, z)).sum(-1)
        den = lx * ly * lz + (x * y).sum(-1) * lz + (y * z).sum(-1) * lx + (z * x).sum(-1) * ly
        winding = (2.0 * np.arctan2(num, den)).sum(axis=1) / (4.0 * np.pi)
        out[i:i + step] = np.where(winding > 0.5, -1.0, 1.0) * np.sqrt(d2)
    return out


def penetration_depth(points: np.ndarray, vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """How deep (m) each point [P, 3] is inside the closed mesh, 0 outside: signed_distance, computed
    only for the points inside the mesh's bounding box (the others are outside)."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    V = np.asarray(vertices, np.float64)
    inside_box = np.all((p >= V.min(0)) & (p <= V.max(0)), axis=1)
    out = np.zeros(len(p))
    if inside_box.any():
        out[inside_box] = np.maximum(-signed_distance(p[inside_box], V, triangles), 0.0)
    return out


def to_object_frame(x: np.ndarray, obj_R: np.ndarray, obj_t: np.ndarray) -> np.ndarray:
    """World points x [N, M, 3] into the object-local frame of each frame's pose (R [N, 3, 3], t [N, 3])."""
    return np.einsum("nmi,nij->nmj", np.asarray(x, np.float64) - np.asarray(obj_t, np.float64)[:, None],
                     np.asarray(obj_R, np.float64))


# ----------------------------------------------------------------------------------------------
# the report
# ----------------------------------------------------------------------------------------------

@dataclass
class Row:
    name: str
    value: Optional[float]
    threshold: Optional[float]
    op: str
    unit: str
    status: str            # "pass", "FAIL", "skip" (not applicable) or "note" (reported, not gated)
    note: str = ""

    def as_dict(self):
        return dict(self.__dict__)


@dataclass
class Gate:
    rows: List[Row] = field(default_factory=list)

    def add(self, name: str, value: Optional[float], key: str, scale: float = 1.0, note: str = "",
            passed: Optional[bool] = None, display_scale: float = 1.0) -> Row:
        """A gated row: `value` against THRESHOLDS[key] (times `scale`); `passed` overrides the
        comparison (rows with a compound rule); a missing value fails."""
        t = THRESHOLDS[key]
        ok = check(value, key, scale) if passed is None else passed
        row = Row(name, None if value is None else float(value) * display_scale, t.value * scale * display_scale,
                  t.op, t.unit, "pass" if ok else "FAIL", note)
        self.rows.append(row)
        return row

    def flag(self, name: str, ok: bool, note: str = "") -> Row:
        row = Row(name, 1.0 if ok else 0.0, 1.0, "==", "yes", "pass" if ok else "FAIL", note)
        self.rows.append(row)
        return row

    def note(self, name: str, text: str, value: Optional[float] = None, unit: str = "") -> Row:
        row = Row(name, value, None, "", unit, "note", text)
        self.rows.append(row)
        return row

    def skip(self, name: str, key: str, why: str) -> Row:
        t = THRESHOLDS[key]
        row = Row(name, None, t.value, t.op, t.unit, "skip", why)
        self.rows.append(row)
        return row

    def only(self, patterns: Sequence[str]) -> None:
        """Gates only the rows whose names match one of the shell `patterns` (fnmatch); the others
        become notes (reported with their value and threshold, not counted)."""
        for r in self.rows:
            if r.status in ("pass", "FAIL") and not any(fnmatch.fnmatchcase(r.name, p) for p in patterns):
                r.note = f"not gated here ({r.status}): {r.note}" if r.note else f"not gated here ({r.status})"
                r.status = "note"

    @property
    def failed(self) -> List[Row]:
        return [r for r in self.rows if r.status == "FAIL"]

    @property
    def passed(self) -> bool:
        return not self.failed

    def table(self) -> str:
        def num(v):
            if v is None:
                return "-"
            return f"{v:.4g}" if abs(v) < 1e5 else f"{v:.3e}"
        w = max([len(r.name) for r in self.rows] + [4])
        lines = [f"{'row':{w}s}  {'value':>10s}  {'threshold':>12s}  {'unit':14s}  status  note"]
        for r in self.rows:
            thr = "" if r.threshold is None else f"{r.op} {num(r.threshold)}"
            lines.append(f"{r.name:{w}s}  {num(r.value):>10s}  {thr:>12s}  {r.unit:14s}  {r.status:6s}  {r.note}")
        n_fail = len(self.failed)
        gated = sum(r.status in ("pass", "FAIL") for r in self.rows)
        names = [r.name for r in self.failed]
        shown = ", ".join(names[:8]) + (f", ... ({len(names) - 8} more)" if len(names) > 8 else "")
        lines.append(f"gate: {'PASSED' if not n_fail else 'FAILED'} ({gated - n_fail} of {gated} gated rows pass"
                     + (f"; failing: {shown}" if n_fail else "") + ")")
        return "\n".join(lines)


def summary(values: Sequence[float]) -> Dict[str, Optional[float]]:
    v = np.asarray(list(values), np.float64)
    if v.size == 0:
        return {"mean": None, "max": None, "p95": None, "n": 0}
    return {"mean": float(v.mean()), "max": float(v.max()), "p95": float(np.percentile(v, 95)), "n": int(v.size)}
