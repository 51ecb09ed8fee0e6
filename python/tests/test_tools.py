import os
import struct
import subprocess
import sys
import tempfile
import unittest

try:
    from . import _paths
except ImportError:
    import _paths

TOOLS = os.path.join(_paths.PYTHON_DIR, "tools")
MODEL = os.path.join(_paths.FIXTURES_DIR, "tiny_model.safetensors")

if _paths.HAVE_NUMPY:
    import numpy as np
    from toho_ref.safetensors_io import read_safetensors, write_safetensors


def tool(name, *args):
    return subprocess.run([sys.executable, os.path.join(TOOLS, name), *args], capture_output=True, text=True,
                          timeout=300)


@unittest.skipUnless(_paths.HAVE_NUMPY, "python3-numpy not installed")
class RoundTripAndCompare(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.d = self.dir.name
        self.a = os.path.join(self.d, "a.safetensors")
        raw = {
            "f32": ("F32", (2, 2), struct.pack("<4I", 0x3F800000, 0x7FA00001, 0x80000000, 0x00000001)),
            "f16": ("F16", (3,), struct.pack("<3H", 0x7D01, 0x0001, 0xFC00)),
            "bf16": ("BF16", (2,), struct.pack("<2H", 0x7F81, 0x3F80)),
            "empty": ("F32", (0,), b""),
        }
        write_safetensors(self.a, raw, {"toho": "{}", "note": "n"})
        self.raw = raw

    def tearDown(self):
        self.dir.cleanup()

    def test_roundtrip_keeps_bytes_and_metadata(self):
        b = os.path.join(self.d, "b.safetensors")
        p = tool("roundtrip.py", self.a, b)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        _, meta, raw = read_safetensors(b)
        self.assertEqual(raw, self.raw)
        self.assertEqual(meta, {"toho": "{}", "note": "n"})
        p = tool("compare_tensor_bytes.py", self.a, b)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)

    def test_roundtrip_of_the_model_is_byte_identical(self):
        b = os.path.join(self.d, "m.safetensors")
        self.assertEqual(tool("roundtrip.py", MODEL, b).returncode, 0)
        with open(MODEL, "rb") as f1, open(b, "rb") as f2:
            self.assertEqual(f1.read(), f2.read())

    def test_roundtrip_rejects_a_bad_file(self):
        bad = os.path.join(self.d, "bad.safetensors")
        with open(bad, "wb") as f:
            f.write(b"\x03\0\0\0\0\0\0\0{}")
        p = tool("roundtrip.py", bad, os.path.join(self.d, "out.safetensors"))
        self.assertEqual(p.returncode, 1)
        self.assertFalse(os.path.exists(os.path.join(self.d, "out.safetensors")))

    def test_compare_finds_differences(self):
        def variant(change):
            raw = dict(self.raw)
            change(raw)
            path = os.path.join(self.d, "v.safetensors")
            write_safetensors(path, raw, {"other": "metadata is not compared"})
            return tool("compare_tensor_bytes.py", self.a, path)

        self.assertEqual(variant(lambda r: None).returncode, 0)
        cases = [
            (lambda r: r.pop("f16"), "'f16' is only in the first file"),
            (lambda r: r.__setitem__("new", ("F32", (1,), b"\0" * 4)), "'new' is only in the second file"),
            (lambda r: r.__setitem__("f16", ("BF16", (3,), r["f16"][2])), "'f16': dtype F16 vs BF16"),
            (lambda r: r.__setitem__("f32", ("F32", (4,), r["f32"][2])), "'f32': shape [2, 2] vs [4]"),
            (lambda r: r.__setitem__("bf16", ("BF16", (2,), struct.pack("<2H", 0x7F81, 0x3F81))),
             "'bf16': bytes differ first at byte 2"),
        ]
        for change, words in cases:
            p = variant(change)
            self.assertEqual(p.returncode, 1, words)
            self.assertIn(words, p.stdout)

    def test_compare_rejects_a_bad_file(self):
        bad = os.path.join(self.d, "bad.safetensors")
        with open(bad, "wb") as f:
            f.write(b"\0\0")
        p = tool("compare_tensor_bytes.py", self.a, bad)
        self.assertEqual(p.returncode, 1)
        self.assertIn("too short", p.stdout)


@unittest.skipUnless(_paths.HAVE_NUMPY, "python3-numpy not installed")
class SetEnvelope(unittest.TestCase):
    def test_sets_and_removes_keeping_every_tensor_byte(self):
        import json
        from toho_ref import manifest as mf
        with tempfile.TemporaryDirectory() as d:
            with_envelope, without = os.path.join(d, "e.safetensors"), os.path.join(d, "n.safetensors")
            envelope = {"object_distance": [0.4, 4.0], "betas": [-2, 2]}
            p = tool("set_envelope.py", MODEL, with_envelope, "--envelope", json.dumps(envelope))
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
            _, meta, raw = read_safetensors(with_envelope)
            _, original_meta, original_raw = read_safetensors(MODEL)
            self.assertEqual(raw, original_raw)
            self.assertEqual(mf.Manifest.from_json(meta["toho"]).envelope, envelope)
            p = tool("set_envelope.py", with_envelope, without, "--remove")
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
            _, meta, _ = read_safetensors(without)
            self.assertEqual(json.loads(meta["toho"]), json.loads(original_meta["toho"]))

    def test_rejects_a_bad_envelope(self):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "bad.safetensors")
            for envelope, words in (('{"object_size": [0.5, 0.1]}', "envelope.object_size must be [min, max]"),
                                    ('{"reach": [0, 1]}', "envelope.reach is not an envelope key"),
                                    ("{nope", "not valid JSON")):
                p = tool("set_envelope.py", MODEL, out, "--envelope", envelope)
                self.assertEqual(p.returncode, 1, envelope)
                self.assertIn(words, p.stderr, envelope)
                self.assertFalse(os.path.exists(out))


@unittest.skipUnless(_paths.HAVE_NUMPY, "python3-numpy not installed")
class CombineModels(unittest.TestCase):
    def variant(self, path, provenance, tasks=None):
        """MODEL with zeroed inbetween tensors, another provenance (and tasks)."""
        import json
        _, meta, raw = read_safetensors(MODEL)
        manifest = json.loads(meta["toho"])
        manifest["provenance"] = provenance
        if tasks:
            manifest["tasks"] = tasks
        raw = {k: (v if not k.startswith("inbetween.") else (v[0], v[1], bytes(len(v[2])))) for k, v in raw.items()}
        write_safetensors(path, raw, dict(meta, toho=json.dumps(manifest)))
        return raw

    def test_takes_each_network_from_its_file(self):
        import json
        with tempfile.TemporaryDirectory() as d:
            b, out = os.path.join(d, "b.safetensors"), os.path.join(d, "out.safetensors")
            b_raw = self.variant(b, "the inbetweener run")
            p = tool("combine_models.py", "--out", out, f"object_sampler,goal_net={MODEL}", f"inbetween={b}")
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
            _, meta, raw = read_safetensors(out)
            _, _, a_raw = read_safetensors(MODEL)
            for name, value in raw.items():
                self.assertEqual(value, (b_raw if name.startswith("inbetween.") else a_raw)[name], name)
            self.assertEqual(set(raw), set(a_raw))
            self.assertIn("inbetween from: the inbetweener run", json.loads(meta["toho"])["provenance"])

    def test_refuses_files_that_disagree_or_leave_a_network_out(self):
        with tempfile.TemporaryDirectory() as d:
            b, out = os.path.join(d, "b.safetensors"), os.path.join(d, "out.safetensors")
            self.variant(b, "other tasks", tasks=["lift", "drink"])
            p = tool("combine_models.py", "--out", out, f"object_sampler,goal_net={MODEL}", f"inbetween={b}")
            self.assertEqual(p.returncode, 1)
            self.assertIn("differs from", p.stderr)
            p = tool("combine_models.py", "--out", out, f"object_sampler={MODEL}", f"inbetween={MODEL}")
            self.assertEqual(p.returncode, 1)
            self.assertIn("no file gives goal_net", p.stderr)
            p = tool("combine_models.py", "--out", out, f"decoder={MODEL}")
            self.assertEqual(p.returncode, 1)
            self.assertIn("is not NET[,NET...]=FILE", p.stderr)
            self.assertFalse(os.path.exists(out))


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class CheckModel(unittest.TestCase):
    def test_tiny_fixture(self):
        p = tool("check_model.py", MODEL)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertEqual(len(p.stdout.strip().splitlines()), 1)
        self.assertTrue(p.stdout.startswith("OK "))

    def test_demo_preset_in_bf16(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "demo.safetensors")
            p = tool("init_weights.py", "--preset", "demo", "--seed", "2", "--dtype", "BF16", path)
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
            p = tool("check_model.py", path)
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
            self.assertIn("BF16", p.stdout)

    def test_rejects(self):
        with tempfile.TemporaryDirectory() as d:
            tensors, meta, _ = read_safetensors(MODEL)
            cases = {
                "fixture": (os.path.join(_paths.FIXTURES_DIR, "tiny_inr.safetensors"), "toho"),
            }
            path = os.path.join(d, "missing.safetensors")
            t = dict(tensors)
            del t["inbetween.hyper.res1.alpha"]
            write_safetensors(path, t, meta)
            cases["missing"] = (path, "inbetween.hyper.res1.alpha")
            path = os.path.join(d, "nan.safetensors")
            t = dict(tensors)
            t["goal_net.rb1.fc1.bias"] = t["goal_net.rb1.fc1.bias"].copy()
            t["goal_net.rb1.fc1.bias"][2] = np.inf
            write_safetensors(path, t, meta)
            cases["nan"] = (path, "non-finite")
            path = os.path.join(d, "manifest.safetensors")
            write_safetensors(path, tensors, {"toho": meta["toho"].replace('"rank":2', '"rank":0')})
            cases["manifest"] = (path, "inbetween.rank")
            for name, (path, words) in cases.items():
                p = tool("check_model.py", path)
                self.assertEqual(p.returncode, 1, name)
                self.assertTrue(p.stdout.startswith("FAIL "), name)
                self.assertIn(words, p.stdout, name)


if __name__ == "__main__":
    unittest.main()
