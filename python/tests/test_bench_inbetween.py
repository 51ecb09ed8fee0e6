import json
import os
import subprocess
import sys
import unittest

try:
    from . import _paths
except ImportError:
    import _paths

SCRIPT = os.path.join(_paths.PYTHON_DIR, "bench_inbetween.py")
MODEL = os.path.join(_paths.FIXTURES_DIR, "tiny_model.safetensors")

if _paths.HAVE_TORCH:
    import torch
    import bench_inbetween as BI
    from toho_ref import modules as M


def bench(*args, prelude=""):
    code = (f"import runpy, sys; {prelude}sys.argv = {[SCRIPT, *args]!r}; "
            f"runpy.run_path({SCRIPT!r}, run_name='__main__')")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)


class Skip(unittest.TestCase):
    def test_without_torch_prints_skipped_and_exits_77(self):
        r = bench("--model", MODEL, prelude="sys.modules['torch'] = None; ")
        self.assertEqual(r.returncode, 77, r.stderr)
        self.assertEqual(json.loads(r.stdout), {"skipped": "python3-torch not installed"})


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Bench(unittest.TestCase):
    def test_json(self):
        r = bench("--model", MODEL, "--batches", "1,3", "--frames", "5,9", "--repeats", "1", "--threads", "1",
                  "--chunk", "2")
        self.assertEqual(r.returncode, 0, r.stderr)
        d = json.loads(r.stdout)
        self.assertEqual(d["threads"], 1)
        self.assertEqual(d["torch_version"], torch.__version__)
        self.assertIsInstance(d["blas"], str)
        model = M.Model.load(MODEL)
        ib = model.manifest["inbetween"]
        s = model.sizes
        self.assertEqual(d["model"]["width"], ib["width"])
        self.assertEqual(d["model"]["layers"], ib["layers"])
        self.assertEqual(d["model"]["rank"], ib["rank"])
        self.assertEqual(d["model"]["hyper_hidden"], ib["hyper_hidden"])
        self.assertEqual(d["model"]["connector_size"], s.Pc)
        W, G, Hh = ib["width"], 1 + 2 * ib["time_frequencies"], ib["hyper_hidden"]
        flops = 2 * (W * G + (ib["layers"] - 1) * W * (W + G) + s.out_o * (W + G))
        self.assertEqual(d["inr_flops_per_frame"], flops)
        self.assertEqual(d["hypernetwork_flops_per_sequence"],
                         2 * (s.in_h * Hh + ib["hyper_res_blocks"] * Hh * Hh + Hh * s.Pc))
        self.assertEqual([(c["batch"], c["frames"]) for c in d["results"]], [(1, 5), (1, 9), (3, 5), (3, 9)])
        self.assertTrue(d["chunked"])
        for c in d["results"]:
            self.assertEqual(c["chunked"], c["batch"] == 3)
            sec = c["seconds"]
            self.assertEqual(set(sec), {"hypernetwork", "synthesis", "inr", "output", "total"})
            self.assertTrue(all(v > 0 for v in sec.values()))
            self.assertLessEqual(sum(sec[k] for k in ("hypernetwork", "synthesis", "inr", "output")),
                                 sec["total"] * 1.0001 + 1e-6)
            self.assertAlmostEqual(c["frames_per_second"], c["batch"] * c["frames"] / sec["total"], delta=1e-6)
            self.assertAlmostEqual(c["inr_gflops"], c["batch"] * c["frames"] * flops / sec["inr"] / 1e9, delta=1e-9)
            self.assertLess(c["inr_baddbmm"]["max_abs_diff_vs_reference"], 1e-4)
            self.assertIsInstance(c["contended"], bool)
            self.assertGreaterEqual(c["other_processes_share"], 0.0)

    def test_pass_matches_inbetween_motion(self):
        model = M.Model.load(MODEL)
        sizes = BI.Sizes(model)
        B, T = 5, 11
        with torch.no_grad():
            keyframes = BI.make_keyframes(M, torch, B, sizes.joints, 3)
            rot = M.rot6d_to_matrix(keyframes[0].reshape(B, sizes.joints, 6))
            self.assertTrue(torch.allclose(rot @ rot.transpose(-1, -2), torch.eye(3).expand_as(rot), atol=1e-5))
            tau = torch.linspace(0, 1, T).expand(B, T)
            R_ref, t_ref, _ = model.inbetween_motion(*keyframes, tau)
            for chunk in (B, 2):
                _, (Rs, ts), (_, diff) = BI.run_pass(M, torch, model, keyframes, tau, chunk, sizes, True)
                self.assertEqual(len(Rs), -(-B // chunk))
                torch.testing.assert_close(torch.cat(Rs), R_ref, rtol=0, atol=1e-5)
                torch.testing.assert_close(torch.cat(ts), t_ref, rtol=0, atol=1e-5)
                self.assertLess(diff, 1e-4)

    def test_chunks_when_the_estimate_exceeds_the_budget(self):
        model = M.Model.load(MODEL)
        sizes = BI.Sizes(model)
        self.assertGreater(sizes.estimate_bytes(1024, 512, 1024), sizes.estimate_bytes(1024, 512, 256))
        r = bench("--model", MODEL, "--batches", "4", "--frames", "64", "--repeats", "1", "--threads", "1",
                  "--memory-budget-gb", str(sizes.estimate_bytes(4, 64, 2) / 1e9), "--no-baddbmm")
        self.assertEqual(r.returncode, 0, r.stderr)
        c = json.loads(r.stdout)["results"][0]
        self.assertTrue(c["chunked"])
        self.assertEqual(c["chunk_sequences"], 2)
        self.assertNotIn("inr_baddbmm", c)


if __name__ == "__main__":
    unittest.main()
