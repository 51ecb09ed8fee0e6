"""The toho-weights manifest (docs/WEIGHTS.md, "Manifest"), its presets, derived sizes and the
tensor schema ("Tensors")."""
from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from typing import Dict, List, Mapping, Tuple

from .bounded_json import check_json_text

FORMAT = "toho-weights"
VERSION = 1
METADATA_KEY = "toho"  # __metadata__ key holding the manifest JSON string

DEFAULT_TASKS = ["lift", "pass", "offhand", "drink", "pour", "inspect"]

# Key layout of every section: name -> kind ("int" positive integer, "real" positive finite
# number, "bool").
_SECTIONS: Dict[str, Dict[str, str]] = {
    "body": {"joints": "int", "betas": "int"},
    "object_sampler": {"latent_dim": "int", "hidden": "int"},
    "goal_net": {"latent_dim": "int", "hidden": "int", "rh2obj_points": "int"},
    "bps": {"points": "int", "radius": "real"},
    "inbetween": {
        "hyper_hidden": "int", "hyper_res_blocks": "int", "layers": "int", "width": "int",
        "rank": "int", "time_frequencies": "int", "contact_head": "bool",
        "contact_markers": "int", "blend_tau": "real",
    },
}
# Top-level keys in the order to_json writes them; the optional ones may be absent.
_OPTIONAL_TOP_KEYS = ("envelope",)
_TOP_KEYS = ["format", "version", "provenance", "tasks", "goal_tasks"] + list(_SECTIONS) + list(_OPTIONAL_TOP_KEYS)

# The envelope's keys (docs/WEIGHTS.md, "The envelope"), each optional: a [min, max] range of
# what the training data covered, in the request's canonical frame.
ENVELOPE_KEYS = ("object_distance", "object_azimuth", "object_height", "object_size", "betas")


def _fail(what: str):
    raise ValueError(f"manifest: {what}")


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


@dataclass
class Manifest:
    """A validated manifest. ``data`` is the manifest as a plain dict (JSON layout)."""
    data: dict

    # --- construction -------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping) -> "Manifest":
        validate_manifest(data)
        return cls(copy.deepcopy(dict(data)))

    @classmethod
    def from_json(cls, text: str) -> "Manifest":
        try:
            check_json_text(text)
            data = json.loads(text)
        except ValueError as e:
            _fail(f"not valid JSON: {e}")
        return cls.from_dict(data)

    def to_dict(self) -> dict:
        return copy.deepcopy(self.data)

    def to_json(self) -> str:
        out = {k: self.data[k] for k in _TOP_KEYS if k in self.data}
        return json.dumps(out, separators=(",", ":"))

    def replace(self, **sections) -> "Manifest":
        """A copy with top-level keys replaced, or section keys updated when given a dict."""
        data = self.to_dict()
        for key, value in sections.items():
            if key in _SECTIONS and isinstance(value, Mapping):
                data[key].update(value)
            else:
                data[key] = value
        return Manifest.from_dict(data)

    # --- access -------------------------------------------------------------------------------
    def __getitem__(self, key):
        return self.data[key]

    @property
    def tasks(self) -> List[str]:
        return list(self.data["tasks"])

    @property
    def goal_tasks(self) -> List[str]:
        return list(self.data["goal_tasks"])

    @property
    def joints(self) -> int:
        return self.data["body"]["joints"]

    @property
    def betas(self) -> int:
        return self.data["body"]["betas"]

    @property
    def envelope(self) -> dict | None:
        """The envelope's ranges by key, or None for a model without one."""
        value = self.data.get("envelope")
        return copy.deepcopy(dict(value)) if value is not None else None

    @property
    def blend_tau(self) -> float:
        return float(self.data["inbetween"]["blend_tau"])

    def sizes(self) -> "Sizes":
        return derived_sizes(self)


def validate_manifest(data) -> None:
    """Raises ValueError naming the first key that is missing or wrong (docs/WEIGHTS.md)."""
    if not isinstance(data, Mapping):
        _fail("not a JSON object")
    def require(key):
        if key not in data:
            _fail(f"{key} is missing")
        return data[key]

    fmt = require("format")
    if not isinstance(fmt, str) or fmt != FORMAT:
        _fail(f'format must be "{FORMAT}", found {json.dumps(fmt)}')
    version = require("version")
    if not _is_int(version) or version != VERSION:
        _fail(f"version {json.dumps(version)} is not supported (this reader reads version {VERSION})")
    if not isinstance(require("provenance"), str):
        _fail("provenance must be a string")
    for key in _TOP_KEYS:
        if key not in _OPTIONAL_TOP_KEYS:
            require(key)
    for key in ("tasks", "goal_tasks"):
        names = data[key]
        if not isinstance(names, list) or not names:
            _fail(f"{key} must be a non-empty array of names")
        for name in names:
            if not isinstance(name, str) or not name:
                _fail(f"{key} entry {json.dumps(name)} is not a non-empty string")
    tasks = data["tasks"]
    if len(set(tasks)) != len(tasks):
        _fail("tasks has a name twice")
    if "touch" in tasks:
        _fail('tasks must not contain "touch" (it is the first goal task)')
    if data["goal_tasks"] != ["touch"] + tasks:
        _fail(f'goal_tasks must be ["touch"] followed by tasks, found {json.dumps(data["goal_tasks"])}')
    for section, keys in _SECTIONS.items():
        value = data[section]
        if not isinstance(value, Mapping):
            _fail(f"{section} must be an object")
        for key, kind in keys.items():
            path = f"{section}.{key}"
            if key not in value:
                _fail(f"{path} is missing")
            v = value[key]
            if kind == "int":
                if not _is_int(v) or v <= 0:
                    _fail(f"{path} must be a positive integer, found {json.dumps(v)}")
            elif kind == "bool":
                if not isinstance(v, bool):
                    _fail(f"{path} must be true or false, found {json.dumps(v)}")
            else:
                if not _is_number(v) or not math.isfinite(v) or not v > 0:
                    _fail(f"{path} must be a positive finite number, found {json.dumps(v)}")
    # Not spelled out in docs/WEIGHTS.md, needed for the endpoint blend to be defined (the two
    # blend windows must not overlap); the C++ reader has the same bound.
    if data["inbetween"]["blend_tau"] > 0.5:
        _fail(f"inbetween.blend_tau must be in (0, 0.5], found {json.dumps(data['inbetween']['blend_tau'])}")
    if data["inbetween"]["blend_tau"] < 1e-4:  # as weights_format/manifest.cpp: float32 divides by it
        _fail(f"inbetween.blend_tau must be at least 0.0001, found {json.dumps(data['inbetween']['blend_tau'])}")
    if "envelope" in data:
        validate_envelope(data["envelope"])


def validate_envelope(envelope) -> None:
    """Every key optional and one of ENVELOPE_KEYS; each value [min, max], two finite numbers
    with min <= max. Raises ValueError naming the key (the C++ reader's wording)."""
    if not isinstance(envelope, Mapping):
        _fail(f"envelope must be an object, found {json.dumps(envelope)}")
    for key, value in envelope.items():
        if key not in ENVELOPE_KEYS:
            _fail(f"envelope.{key} is not an envelope key ({', '.join(ENVELOPE_KEYS)})")
        ok = (isinstance(value, (list, tuple)) and len(value) == 2 and all(_is_number(v) and math.isfinite(v) for v in value)
              and value[0] <= value[1])
        if not ok:
            _fail(f"envelope.{key} must be [min, max], two finite numbers with min <= max, found {json.dumps(value)}")


# ----------------------------------------------------------------------------------------------
# presets
# ----------------------------------------------------------------------------------------------

def _paper_dict(provenance: str) -> dict:
    return {
        "format": FORMAT,
        "version": VERSION,
        "provenance": provenance,
        "tasks": list(DEFAULT_TASKS),
        "goal_tasks": ["touch"] + DEFAULT_TASKS,
        "body": {"joints": 55, "betas": 10},
        "object_sampler": {"latent_dim": 16, "hidden": 256},
        "goal_net": {"latent_dim": 16, "hidden": 256, "rh2obj_points": 99},
        "bps": {"points": 1024, "radius": 0.15},
        "inbetween": {
            "hyper_hidden": 512, "hyper_res_blocks": 2,
            "layers": 4, "width": 256, "rank": 8, "time_frequencies": 8,
            "contact_head": False, "contact_markers": 8,
            "blend_tau": 5.0 / 63.0,
        },
    }


PRESETS = ("paper", "demo", "tiny")


def preset(name: str, provenance: str | None = None) -> Manifest:
    """``paper`` (docs/MODEL.md defaults), ``demo`` (docs/WEIGHTS.md) or ``tiny`` (test fixtures)."""
    if provenance is None:
        provenance = f"untrained: toho_ref preset {name}"
    d = _paper_dict(provenance)
    if name == "paper":
        pass
    elif name == "demo":
        d["object_sampler"]["hidden"] = 64
        d["goal_net"]["hidden"] = 64
        d["inbetween"].update(hyper_hidden=128, width=64, layers=3, rank=4)
    elif name == "tiny":
        d["tasks"] = ["lift", "pass"]
        d["goal_tasks"] = ["touch", "lift", "pass"]
        d["object_sampler"] = {"latent_dim": 4, "hidden": 16}
        d["goal_net"] = {"latent_dim": 4, "hidden": 16, "rh2obj_points": 99}
        d["bps"] = {"points": 64, "radius": 0.15}
        d["inbetween"] = {
            "hyper_hidden": 16, "hyper_res_blocks": 2,
            "layers": 2, "width": 16, "rank": 2, "time_frequencies": 4,
            "contact_head": True, "contact_markers": 8,
            "blend_tau": 5.0 / 63.0,
        }
    else:
        raise ValueError(f"unknown preset '{name}' (presets: {', '.join(PRESETS)})")
    return Manifest.from_dict(d)


# ----------------------------------------------------------------------------------------------
# derived sizes and the schema
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Sizes:
    P6: int          # 6 * joints
    in_os: int       # object sampler input
    in_gn: int       # goal net input
    in_h: int        # inbetweener input, 2 * P6 + 3
    G: int           # time embedding, 1 + 2 * time_frequencies
    out_o: int       # INR output, P6 + 3 (+ contact_markers)
    Pc: int          # connector output
    inr_layers: Tuple[Tuple[str, int, int], ...]  # (name, out, in) for l1..lL, out


def derived_sizes(m: Manifest) -> Sizes:
    d = m.data
    joints, betas = d["body"]["joints"], d["body"]["betas"]
    P6 = 6 * joints
    os_, gn, bps, ib = d["object_sampler"], d["goal_net"], d["bps"], d["inbetween"]
    in_os = os_["latent_dim"] + len(d["tasks"]) + betas + 3 + 6
    in_gn = betas + 3 + bps["points"] + len(d["goal_tasks"]) + gn["latent_dim"]
    in_h = 2 * P6 + 3
    G = 1 + 2 * ib["time_frequencies"]
    out_o = P6 + 3 + (ib["contact_markers"] if ib["contact_head"] else 0)
    W, L, r = ib["width"], ib["layers"], ib["rank"]
    layers = []
    for i in range(1, L + 1):
        layers.append((f"l{i}", W, G if i == 1 else W + G))
    layers.append(("out", out_o, W + G))
    Pc = sum(r * (o + i) + o for _, o, i in layers)
    return Sizes(P6, in_os, in_gn, in_h, G, out_o, Pc, tuple(layers))


def _linear(out: dict, name: str, fan_in: int, fan_out: int):
    out[f"{name}.weight"] = (fan_out, fan_in)
    out[f"{name}.bias"] = (fan_out,)


def _decoder(out: dict, prefix: str, I: int, H: int):
    out[f"{prefix}.norm.mean"] = (I,)
    out[f"{prefix}.norm.std"] = (I,)
    for block, fin in (("rb1", I), ("rb2", I + H), ("rb3", H)):
        _linear(out, f"{prefix}.{block}.fc1", fin, H)
        _linear(out, f"{prefix}.{block}.fc2", H, H)
        if fin != H:
            _linear(out, f"{prefix}.{block}.fc3", fin, H)


def expected_tensors(m: Manifest) -> Dict[str, Tuple[int, ...]]:
    """Every tensor name -> shape the manifest implies, in name order."""
    s = derived_sizes(m)
    d = m.data
    out: Dict[str, Tuple[int, ...]] = {}
    Hos = d["object_sampler"]["hidden"]
    _decoder(out, "object_sampler", s.in_os, Hos)
    _linear(out, "object_sampler.head_t_off", Hos, 3)
    _linear(out, "object_sampler.head_r_off", Hos, 6)
    Hgn = d["goal_net"]["hidden"]
    _decoder(out, "goal_net", s.in_gn, Hgn)
    _linear(out, "goal_net.head_pose", Hgn, s.P6)
    _linear(out, "goal_net.head_transl", Hgn, 3)
    _linear(out, "goal_net.head_rh2obj", Hgn, 3 * d["goal_net"]["rh2obj_points"])
    _linear(out, "goal_net.head_head", Hgn, 3)
    out["bps.basis"] = (d["bps"]["points"], 3)
    ib = d["inbetween"]
    Hh = ib["hyper_hidden"]
    out["inbetween.norm.mean"] = (s.in_h,)
    out["inbetween.norm.std"] = (s.in_h,)
    _linear(out, "inbetween.hyper.fc0", s.in_h, Hh)
    for i in range(1, ib["hyper_res_blocks"] + 1):
        _linear(out, f"inbetween.hyper.res{i}", Hh, Hh)
        out[f"inbetween.hyper.res{i}.alpha"] = (1,)
    _linear(out, "inbetween.hyper.connector", Hh, s.Pc)
    for name, o, i in s.inr_layers:
        out[f"inbetween.inr.{name}.weight_shared"] = (o, i)
        out[f"inbetween.inr.{name}.bias_shared"] = (o,)
    return dict(sorted(out.items()))


def validate_tensors(m: Manifest, tensors: Mapping) -> None:
    """Raises ValueError naming every missing, unexpected, wrong-shape or non-finite tensor.
    ``tensors`` maps names to arrays (numpy or torch)."""
    import numpy as np

    expected = expected_tensors(m)
    problems = []
    for name in expected:
        if name not in tensors:
            problems.append(f"missing tensor '{name}' (shape {list(expected[name])})")
    for name in sorted(tensors):
        if name not in expected:
            problems.append(f"unexpected tensor '{name}'")
    for name, shape in expected.items():
        if name not in tensors:
            continue
        value = tensors[name]
        got = tuple(int(d) for d in value.shape)
        if got != shape:
            problems.append(f"tensor '{name}' has shape {list(got)}, the manifest needs {list(shape)}")
            continue
        array = value.detach().cpu().numpy() if hasattr(value, "detach") else np.asarray(value)
        if not np.all(np.isfinite(array)):
            bad = int(np.size(array) - np.count_nonzero(np.isfinite(array)))
            problems.append(f"tensor '{name}' has {bad} non-finite values")
    if problems:
        more = f" (and {len(problems) - 20} more)" if len(problems) > 20 else ""
        raise ValueError("schema: " + "; ".join(problems[:20]) + more)
