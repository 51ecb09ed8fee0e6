import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

try:
    from . import _paths
except ImportError:
    import _paths

MAKE_FIXTURES = os.path.join(_paths.PYTHON_DIR, "make_fixtures.py")
FIXTURES = _paths.FIXTURES_DIR
FILES = ["tiny_model", "tiny_object_sampler", "tiny_goal_net", "tiny_hypernet", "tiny_inr", "tiny_postprocess",
         "tiny_bps"]

if _paths.HAVE_TORCH:
    import numpy as np
    import torch
    from toho_ref import modules as M
    from toho_ref.safetensors_io import read_safetensors, write_safetensors


def run(*args, code=None):
    cmd = [sys.executable, MAKE_FIXTURES, *args] if code is None else [sys.executable, "-c", code, *args]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=_paths.REPO_DIR, timeout=300)


class Skips(unittest.TestCase):
    def test_exit_77_without_torch(self):
        code = ("import runpy, sys; sys.modules['torch'] = None; sys.argv = ['make_fixtures.py'] + sys.argv[1:]; "
                f"runpy.run_path({MAKE_FIXTURES!r}, run_name='__main__')")
        p = run("--check", FIXTURES, code=code)
        self.assertEqual(p.returncode, 77, p.stdout + p.stderr)
        self.assertIn("SKIPPED: python3-torch/python3-numpy not installed", p.stdout)


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Fixtures(unittest.TestCase):
    def test_files_present_and_small(self):
        names = sorted(os.listdir(FIXTURES))
        self.assertEqual(names, sorted(f + ".safetensors" for f in FILES))
        total = sum(os.path.getsize(os.path.join(FIXTURES, f)) for f in names)
        self.assertLess(total, 1 << 20)

    def test_check_passes(self):
        p = run("--check", FIXTURES)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertIn("OK", p.stdout)

    def test_check_reports_differences(self):
        with tempfile.TemporaryDirectory() as d:
            copy = os.path.join(d, "fixtures")
            shutil.copytree(FIXTURES, copy)
            path = os.path.join(copy, "tiny_inr.safetensors")
            tensors, meta, _ = read_safetensors(path)
            tensors["y"][1, 2, 3] += 1e-5
            write_safetensors(path, tensors, meta)
            os.remove(os.path.join(copy, "tiny_bps.safetensors"))
            path = os.path.join(copy, "tiny_goal_net.safetensors")
            tensors, meta, _ = read_safetensors(path)
            tensors["head"] = tensors["head"].reshape(-1)
            tensors["extra"] = np.zeros(1, np.float32)
            write_safetensors(path, tensors, meta)
            p = run("--check", copy)
        self.assertEqual(p.returncode, 1, p.stdout + p.stderr)
        for words in ("tiny_inr.safetensors: tensor 'y' max abs diff", "tiny_bps.safetensors: missing",
                      "tiny_goal_net.safetensors: tensor 'head' shape", "unexpected tensor 'extra'"):
            self.assertIn(words, p.stdout)

    def test_metadata_describes_every_tensor(self):
        for f in FILES[1:]:
            tensors, meta, raw = read_safetensors(os.path.join(FIXTURES, f + ".safetensors"))
            info = json.loads(meta["toho_fixture"])
            self.assertEqual(info["fixture"], f)
            self.assertEqual(info["model"], "tiny_model.safetensors")
            self.assertEqual(sorted(info["tensors"]), sorted(tensors))
            self.assertEqual({v[0] for v in raw.values()}, {"F32"})
        _, meta, raw = read_safetensors(os.path.join(FIXTURES, "tiny_model.safetensors"))
        self.assertIn("toho", meta)
        self.assertEqual({v[0] for v in raw.values()}, {"F32"})

    def test_fixtures_agree_with_the_float32_reference(self):
        """An independent recomputation in float32 (the fixtures were made in float64)."""
        model = M.Model.load(os.path.join(FIXTURES, "tiny_model.safetensors"))
        m = model.manifest
        fx = {f: read_safetensors(os.path.join(FIXTURES, f + ".safetensors"))[0] for f in FILES[1:]}
        T = lambda a: torch.from_numpy(a)  # noqa: E731

        def close(got, want, tol=2e-5):
            np.testing.assert_allclose(got.detach().numpy(), want, atol=tol, rtol=0)

        with torch.no_grad():
            o = fx["tiny_object_sampler"]
            out = model.sample_object(T(o["input"]))
            for k in ("t_off", "r_off", "t_o_final", "R_final"):
                close(out[k], o[k])
            np.testing.assert_array_equal(o["t_o_init"], o["input"][:, -9:-6])
            np.testing.assert_array_equal(o["r_o_init"], o["input"][:, -6:])
            g = fx["tiny_goal_net"]
            out = model.goal(T(g["input"]))
            for k in ("pose", "transl", "rh2obj", "head"):
                close(out[k], g[k])
            h = fx["tiny_hypernet"]
            params = model.inbetween.connector_params(T(h["x_h"]))
            close(params, h["params"])
            weights = model.inbetween.synthesize(params)
            for (name, _, _), (W, b) in zip(m.sizes().inr_layers, weights):
                close(W, h[f"{name}.weight"])
                close(b, h[f"{name}.bias"])
            i = fx["tiny_inr"]
            np.testing.assert_array_equal(i["x_h"], h["x_h"])
            self.assertTrue(np.any(i["tau"] == 0) and np.any(i["tau"] == 1))
            close(model.inbetween(T(i["x_h"]), T(i["tau"])), i["y"])
            p = fx["tiny_postprocess"]
            R, t, y = model.inbetween_motion(T(p["theta_1"]), T(p["theta_T"]), T(p["t_1"]), T(p["t_T"]), T(p["tau"]))
            close(y, p["y"])
            close(R, p["R"], 5e-5)
            close(t, p["t"])
            # Exactly the keyframes where tau is 0 or 1.
            B, J = p["tau"].shape[0], m.joints
            for b in range(B):
                k0 = int(np.flatnonzero(p["tau"][b] == 0)[0])
                k1 = int(np.flatnonzero(p["tau"][b] == 1)[0])
                np.testing.assert_array_equal(p["t"][b, k0], p["t_1"][b])
                np.testing.assert_array_equal(p["t"][b, k1], p["t_T"][b])
                R1 = M.rot6d_to_matrix(torch.from_numpy(p["theta_1"][b].astype(np.float64)).reshape(J, 6))
                np.testing.assert_allclose(p["R"][b, k0], R1.numpy(), atol=1e-7, rtol=0)
            blend = m.blend_tau
            self.assertTrue(np.all(np.sum((p["tau"] > 0) & (p["tau"] < blend), axis=1) == 3))
            self.assertTrue(np.all(np.sum((p["tau"] < 1) & (p["tau"] > 1 - blend), axis=1) == 3))
            s = fx["tiny_bps"]
            np.testing.assert_array_equal(s["basis"], model.bps.basis.numpy())
            close(M.bps_encode(T(s["points"]), T(s["R_o"]), T(s["basis"])), s["bps"], 1e-6)


if __name__ == "__main__":
    unittest.main()
