#!/usr/bin/python3
"""check_model.py FILE: validate a toho-weights file (manifest and tensor schema), build the
PyTorch reference model and run one forward of every network on random inputs.
Prints a one-line summary; exit 0 when everything passes, 1 otherwise."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main(argv) -> int:
    if len(argv) != 1:
        print("usage: check_model.py FILE", file=sys.stderr)
        return 2
    path = argv[0]
    try:
        import numpy as np  # noqa: F401
        import torch
        from toho_ref import modules as M
        from toho_ref.safetensors_io import read_safetensors
    except ImportError as e:
        print(f"FAIL {path}: cannot import the reference ({e}); needs python3-torch and python3-numpy")
        return 1
    try:
        _, _, raw = read_safetensors(path)
        dtypes = sorted({v[0] for v in raw.values()})
        model = M.Model.load(path)
        m, s = model.manifest, model.sizes
        g = torch.Generator().manual_seed(0)
        B, T = 2, 9
        with torch.no_grad():
            onehot = torch.zeros(B, len(m.tasks))
            onehot[:, 0] = 1
            x = M.object_sampler_input(torch.randn(B, m["object_sampler"]["latent_dim"], generator=g), onehot,
                                       torch.randn(B, m.betas, generator=g), torch.randn(B, 3, generator=g),
                                       torch.randn(B, 6, generator=g))
            obj = model.sample_object(x)
            points = torch.rand(200, 3, generator=g) * 0.2 - 0.1
            bps = torch.stack([model.bps(points, obj["R_final"][b]) for b in range(B)])
            gonehot = torch.zeros(B, len(m.goal_tasks))
            gonehot[:, 1] = 1
            goal = model.goal(M.goal_net_input(torch.randn(B, m.betas, generator=g), obj["t_o_final"], bps, gonehot,
                                               torch.randn(B, m["goal_net"]["latent_dim"], generator=g)))
            theta_1 = M.matrix_to_rot6d(M.rot6d_to_matrix(torch.randn(B, m.joints, 6, generator=g))).reshape(B, -1)
            theta_T = goal["pose"]
            t_1, t_T = torch.zeros(B, 3), goal["transl"]
            tau = torch.linspace(0, 1, T).expand(B, T).contiguous()
            R, t, y = model.inbetween_motion(theta_1, theta_T, t_1, t_T, tau)
        outputs = {"object_sampler": obj, "goal_net": goal, "inbetween": {"R": R, "t": t, "y": y}, "bps": {"bps": bps}}
        for net, values in outputs.items():
            for k, v in values.items():
                if not bool(torch.all(torch.isfinite(v))):
                    raise ValueError(f"{net} output {k} is not finite")
        if not torch.equal(R[:, 0], M.rot6d_to_matrix(theta_1.reshape(B, m.joints, 6))) or not torch.equal(t[:, 0], t_1):
            raise ValueError("inbetween at tau = 0 does not return the first keyframe")
        params = sum(math.prod(v[1]) for v in raw.values())
        print(f"OK {path}: {len(raw)} tensors, {params} parameters ({'/'.join(dtypes)}), tasks {m.tasks}, "
              f"object_sampler in {s.in_os} goal_net in {s.in_gn} inbetween in {s.in_h} -> connector {s.Pc} -> "
              f"INR {len(s.inr_layers) - 1}x{m['inbetween']['width']} out {s.out_o}; forward of every network finite")
        return 0
    except Exception as e:  # noqa: BLE001 - any failure is a failed check
        text = str(e) if isinstance(e, (ValueError, OSError)) else f"{type(e).__name__}: {e}"
        print(f"FAIL {text}" if text.startswith(path) else f"FAIL {path}: {text}")
        return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
