#!/usr/bin/python3
"""Writes the tiny-model test fixtures shared with the C++ engine (tests/fixtures/).

  make_fixtures.py [--out DIR]   write the fixtures to DIR (default tests/fixtures)
  make_fixtures.py --check DIR   regenerate in a temporary directory and compare with DIR
                                 (names, shapes, dtypes and metadata equal, values within 1e-6);
                                 exit 1 on a mismatch, 77 when torch or numpy is missing

Files (all F32 safetensors; fixture files carry __metadata__ "toho_fixture", a JSON description
of every tensor):
  tiny_model.safetensors          the tiny preset model (toho-weights, manifest in "toho")
  tiny_object_sampler.safetensors tiny_goal_net.safetensors tiny_hypernet.safetensors
  tiny_inr.safetensors tiny_postprocess.safetensors tiny_bps.safetensors

The model is init_model(tiny, MODEL_SEED) with its norm statistics and alphas replaced by random
values (so a fixture test notices a missing or swapped Norm), rounded to float32. References are
computed in float64 from the float32 weights and inputs, then rounded to float32.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile

try:
    import numpy as np
    import torch
except ImportError:  # pragma: no cover - depends on the machine
    print("SKIPPED: python3-torch/python3-numpy not installed")
    sys.exit(77)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from toho_ref import manifest as mf  # noqa: E402
from toho_ref import modules as M  # noqa: E402
from toho_ref.safetensors_io import read_safetensors, write_safetensors  # noqa: E402

MODEL_SEED = 7
INPUT_SEED = 1234
BATCH = 3
FRAMES = 16
TOLERANCE = 1e-6
FIXTURE_KEY = "toho_fixture"
MODEL_FILE = "tiny_model.safetensors"
DEFAULT_OUT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tests", "fixtures")


def f32(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64).astype(np.float32)


def t64(a: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.asarray(a, dtype=np.float32).astype(np.float64))


def out32(t: torch.Tensor) -> np.ndarray:
    return t.detach().cpu().numpy().astype(np.float32)


def random_rotations(rs: np.random.RandomState, count: int) -> np.ndarray:
    """Uniform random rotations [count, 3, 3] (float64) from normalised Gaussian quaternions."""
    q = rs.standard_normal((count, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return M.quaternion_to_matrix(torch.from_numpy(q)).numpy()


def rows6d(R: np.ndarray) -> np.ndarray:
    """[..., 3, 3] -> [..., 6] in docs/MODEL.md's rows convention."""
    return R[..., :2, :].reshape(*R.shape[:-2], 6)


def build_tiny_model() -> M.Model:
    manifest = mf.preset("tiny", provenance=(
        f"untrained: python/make_fixtures.py, init_model(tiny, seed {MODEL_SEED}) with random norm "
        "statistics and alphas"))
    model = M.init_model(manifest, MODEL_SEED)
    rs = np.random.RandomState(MODEL_SEED + 1)
    tensors = model.tensors()
    for name in sorted(tensors):
        shape = tensors[name].shape
        if name.endswith(".norm.mean"):
            tensors[name] = f32(rs.normal(0.0, 0.5, size=shape))
        elif name.endswith(".norm.std"):
            tensors[name] = f32(rs.uniform(0.5, 2.0, size=shape))
        elif name.endswith(".alpha"):
            tensors[name] = f32(rs.uniform(0.2, 0.6, size=shape))
    model.load_tensors(tensors)
    return model.eval()


def fixture_metadata(name: str, description: str, tensors: dict) -> dict:
    return {FIXTURE_KEY: json.dumps({
        "fixture": name,
        "model": MODEL_FILE,
        "description": description,
        "tolerance_note": "references computed in float64 from the stored float32 weights and inputs, rounded to float32",
        "tensors": tensors,
    }, indent=1, sort_keys=True)}


def generate(out_dir: str) -> list:
    os.makedirs(out_dir, exist_ok=True)
    model = build_tiny_model()
    m = model.manifest
    s = m.sizes()
    model.save(os.path.join(out_dir, MODEL_FILE), dtype="F32")
    # Compute from exactly what the file holds.
    model64 = M.Model.load(os.path.join(out_dir, MODEL_FILE)).double().eval()
    rs = np.random.RandomState(INPUT_SEED)
    written = [MODEL_FILE]
    B, T, J = BATCH, FRAMES, m.joints

    def write(file: str, tensors: dict, description: str, descriptions: dict):
        assert set(tensors) == set(descriptions), (file, set(tensors) ^ set(descriptions))
        shaped = {k: f"{list(tensors[k].shape)} {descriptions[k]}" for k in tensors}
        write_safetensors(os.path.join(out_dir, file), tensors,
                          fixture_metadata(file[:-len(".safetensors")], description, shaped))
        written.append(file)

    with torch.no_grad():
        # ---------------- object sampler ----------------
        n_tasks = len(m.tasks)
        z = rs.standard_normal((B, m["object_sampler"]["latent_dim"]))
        onehot = np.eye(n_tasks)[np.arange(B) % n_tasks]
        betas = rs.normal(0.0, 1.0, size=(B, m.betas))
        t_o_init = rs.uniform(-0.5, 0.5, size=(B, 3))
        r_o_init = rs.standard_normal((B, 6))  # unnormalised 6D: exercises the Gram-Schmidt decode
        x = f32(np.concatenate([z, onehot, betas, t_o_init, r_o_init], axis=1))
        assert x.shape[1] == s.in_os
        o = model64.sample_object(t64(x))
        write("tiny_object_sampler.safetensors", {
            "input": x, "t_off": out32(o["t_off"]), "r_off": out32(o["r_off"]),
            "t_o_init": x[:, -9:-6].copy(), "r_o_init": x[:, -6:].copy(),
            "t_o_final": out32(o["t_o_final"]), "R_final": out32(o["R_final"]),
        }, "object_sampler on B=3 raw inputs; t_o_final = t_o_init + t_off, R_final = R(r_off) @ R(r_o_init)", {
            "input": "raw input [z, onehot(task), betas, t_o_init, r_o_init] before the Norm",
            "t_off": "head_t_off output",
            "r_off": "head_r_off output (6D, rows convention)",
            "t_o_init": "input[:, -9:-6]",
            "r_o_init": "input[:, -6:] (6D, not normalised)",
            "t_o_final": "t_o_init + t_off",
            "R_final": "R(r_off) @ R(r_o_init), rotation matrices",
        })

        # ---------------- goal net ----------------
        n_goal = len(m.goal_tasks)
        betas = rs.normal(0.0, 1.0, size=(B, m.betas))
        t_o = rs.uniform(-0.5, 0.5, size=(B, 3))
        bps = rs.uniform(0.0, 0.3, size=(B, m["bps"]["points"]))
        onehot = np.eye(n_goal)[np.arange(B) % n_goal]
        z = rs.standard_normal((B, m["goal_net"]["latent_dim"]))
        x = f32(np.concatenate([betas, t_o, bps, onehot, z], axis=1))
        assert x.shape[1] == s.in_gn
        g = model64.goal(t64(x))
        write("tiny_goal_net.safetensors", {
            "input": x, "pose": out32(g["pose"]), "transl": out32(g["transl"]),
            "rh2obj": out32(g["rh2obj"]), "head": out32(g["head"]),
        }, "goal_net on B=3 raw inputs; outputs are the head Linears", {
            "input": "raw input [betas, t_o, bps, onehot(goal_task), z] before the Norm",
            "pose": "head_pose output, 6D per joint (rows convention)",
            "transl": "head_transl output",
            "rh2obj": "head_rh2obj output, flat (point-major: [p0x, p0y, p0z, p1x, ...])",
            "head": "head_head output",
        })

        # ---------------- hypernetwork + FMM ----------------
        Rk = random_rotations(rs, B * 2 * J).reshape(B, 2, J, 3, 3)
        d = rs.normal(0.0, 0.5, size=(B, 3))
        x_h = f32(np.concatenate([rows6d(Rk[:, 0]).reshape(B, -1), rows6d(Rk[:, 1]).reshape(B, -1), d], axis=1))
        assert x_h.shape[1] == s.in_h
        params = model64.inbetween.connector_params(t64(x_h))
        weights = model64.inbetween.synthesize(params)
        tensors = {"x_h": x_h, "params": out32(params)}
        descriptions = {
            "x_h": "raw hypernetwork input [theta_1, theta_T, t_T - t_1] before inbetween.norm",
            "params": "connector output, sliced per INR layer as [A (out x r), B (r x in), db (out)]",
        }
        for (name, o_size, i_size), (W, b) in zip(s.inr_layers, weights):
            tensors[f"{name}.weight"] = out32(W)
            tensors[f"{name}.bias"] = out32(b)
            descriptions[f"{name}.weight"] = f"synthesized W = W_shared * 2 sigmoid(A @ B) of INR layer {name} ({o_size} x {i_size})"
            descriptions[f"{name}.bias"] = f"synthesized b = b_shared + db of INR layer {name}"
        write("tiny_hypernet.safetensors", tensors,
              "inbetween hypernetwork and FMM synthesis on B=3 inputs (the same x_h as tiny_inr)", descriptions)

        # ---------------- INR ----------------
        tau = rs.uniform(0.0, 1.0, size=(B, T))
        for b in range(B):
            i0, i1 = rs.choice(T, size=2, replace=False)
            tau[b, i0], tau[b, i1] = 0.0, 1.0
        tau = f32(tau)
        y = model64.inbetween.inr.evaluate(weights, t64(tau))
        write("tiny_inr.safetensors", {"x_h": x_h, "tau": tau, "y": out32(y)},
              "INR with the per-sequence weights of tiny_hypernet (same x_h), B=3 sequences of T=16 tau", {
                  "x_h": "raw hypernetwork input (as tiny_hypernet)",
                  "tau": "sample times per sequence, in [0, 1], unordered, including 0 and 1",
                  "y": "raw INR output [theta_hat (6D per joint), t_off (3), contact logits]",
              })

        # ---------------- post-processing ----------------
        tb = m.blend_tau
        Rk = random_rotations(rs, B * 2 * J).reshape(B, 2, J, 3, 3)
        theta_1 = f32(rows6d(Rk[:, 0]).reshape(B, -1))
        theta_T = f32(rows6d(Rk[:, 1]).reshape(B, -1))
        t_1 = f32(rs.normal(0.0, 0.3, size=(B, 3)))
        t_T = f32(t_1 + rs.normal(0.0, 0.5, size=(B, 3)))
        tau = np.empty((B, T))
        for b in range(B):
            values = np.concatenate([
                [0.0, 1.0],
                rs.uniform(0.02, 0.98, size=3) * tb,              # start blend window
                1.0 - rs.uniform(0.02, 0.98, size=3) * tb,        # end blend window
                rs.uniform(tb * 1.02, 1.0 - tb * 1.02, size=T - 8),  # no blend
            ])
            tau[b] = values[rs.permutation(T)]
        tau = f32(tau)
        R, t, y = model64.inbetween_motion(t64(theta_1), t64(theta_T), t64(t_1), t64(t_T), t64(tau))
        write("tiny_postprocess.safetensors", {
            "theta_1": theta_1, "theta_T": theta_T, "t_1": t_1, "t_T": t_T, "tau": tau,
            "y": out32(y), "R": out32(R), "t": out32(t),
        }, "inbetweening post-processing: y = INR(x_h = [theta_1, theta_T, t_T - t_1], tau), then "
           "6D decode, trajectory t(tau) = (1-tau) t_1 + tau t_T + t_off and the endpoint blend "
           "(blend_tau of the manifest)", {
            "theta_1": "first keyframe pose, 6D per joint (rows convention)",
            "theta_T": "last keyframe pose, 6D per joint",
            "t_1": "first keyframe translation",
            "t_T": "last keyframe translation",
            "tau": "sample times: 0, 1, three in (0, blend_tau), three in (1 - blend_tau, 1), the rest between, shuffled",
            "y": "raw INR output for these keyframes and tau",
            "R": "joint rotation matrices per frame after the blend",
            "t": "translation per frame after the blend",
        })

        # ---------------- BPS ----------------
        points = f32(rs.uniform(-0.1, 0.1, size=(50, 3)))
        R_o = f32(random_rotations(rs, 1)[0])
        t_o = f32(rs.uniform(-0.5, 0.5, size=3))
        basis = model.bps.basis.numpy().astype(np.float32)
        bps = M.bps_encode(t64(points), t64(R_o), t64(basis))
        write("tiny_bps.safetensors", {"points": points, "R_o": R_o, "t_o": t_o, "basis": basis, "bps": out32(bps)},
              "BPS: bps[k] = min_j |R_o p_j - b_k| (the basis shifted by t_o and not rotated; t_o cancels)", {
                  "points": "object-local point cloud",
                  "R_o": "object rotation",
                  "t_o": "object translation (does not change bps)",
                  "basis": "bps.basis of tiny_model",
                  "bps": "the BPS feature",
              })
    return written


def compare(expected_dir: str, actual_dir: str) -> list:
    """Differences between two fixture directories (expected = freshly generated)."""
    problems = []
    want = sorted(f for f in os.listdir(expected_dir) if f.endswith(".safetensors"))
    have = sorted(f for f in os.listdir(actual_dir) if f.endswith(".safetensors")) if os.path.isdir(actual_dir) else []
    for f in sorted(set(want) - set(have)):
        problems.append(f"{f}: missing from {actual_dir}")
    for f in sorted(set(have) - set(want)):
        problems.append(f"{f}: not generated by make_fixtures.py")
    for f in want:
        if f not in have:
            continue
        try:
            a, meta_a, raw_a = read_safetensors(os.path.join(expected_dir, f))
            b, meta_b, raw_b = read_safetensors(os.path.join(actual_dir, f))
        except ValueError as e:
            problems.append(f"{f}: {e}")
            continue
        if meta_a != meta_b:
            keys = sorted(k for k in set(meta_a) | set(meta_b) if meta_a.get(k) != meta_b.get(k))
            problems.append(f"{f}: metadata differs in {keys}")
        for name in sorted(set(a) - set(b)):
            problems.append(f"{f}: tensor '{name}' missing")
        for name in sorted(set(b) - set(a)):
            problems.append(f"{f}: unexpected tensor '{name}'")
        for name in sorted(set(a) & set(b)):
            if raw_a[name][0] != raw_b[name][0]:
                problems.append(f"{f}: tensor '{name}' dtype {raw_b[name][0]}, expected {raw_a[name][0]}")
            if a[name].shape != b[name].shape:
                problems.append(f"{f}: tensor '{name}' shape {list(b[name].shape)}, expected {list(a[name].shape)}")
                continue
            if a[name].size == 0:
                continue
            with np.errstate(invalid="ignore"):
                diff = np.abs(a[name].astype(np.float64) - b[name].astype(np.float64))
            worst = float(np.nanmax(diff)) if not np.isnan(diff).all() else float("nan")
            if np.isnan(diff).any() or worst > TOLERANCE:
                problems.append(f"{f}: tensor '{name}' max abs diff {worst:.3g} > {TOLERANCE}")
    return problems


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--out", metavar="DIR", help=f"write the fixtures here (default {DEFAULT_OUT})")
    group.add_argument("--check", metavar="DIR", help="regenerate and compare with DIR")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    if args.check:
        with tempfile.TemporaryDirectory(prefix="toho-fixtures-") as tmp:
            generate(tmp)
            problems = compare(tmp, args.check)
        if problems:
            for p in problems:
                print(f"MISMATCH {p}")
            print(f"{len(problems)} difference(s) between {args.check} and a fresh make_fixtures.py run")
            return 1
        print(f"OK: {args.check} matches a fresh make_fixtures.py run (tolerance {TOLERANCE})")
        return 0
    out = args.out or DEFAULT_OUT
    files = generate(out)
    total = 0
    for f in files:
        size = os.path.getsize(os.path.join(out, f))
        total += size
        print(f"{size:8d}  {os.path.join(out, f)}")
    print(f"{total:8d}  total")
    return 0


if __name__ == "__main__":
    sys.exit(main())
