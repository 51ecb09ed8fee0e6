import copy
import json
import math
import os
import re
import unittest

try:
    from . import _paths
except ImportError:
    import _paths

from toho_ref import manifest as mf

if _paths.HAVE_NUMPY:
    import numpy as np


def doc_manifest() -> dict:
    """The JSON example of docs/WEIGHTS.md ("Manifest")."""
    with open(os.path.join(_paths.REPO_DIR, "docs", "WEIGHTS.md")) as f:
        text = f.read()
    return json.loads(re.search(r"```json\n(.*?)```", text, re.S).group(1))


class Presets(unittest.TestCase):
    def test_paper_is_the_documented_manifest(self):
        doc = doc_manifest()
        paper = mf.preset("paper").to_dict()
        doc.pop("provenance")
        paper.pop("provenance")
        self.assertEqual(paper, doc)
        self.assertEqual(mf.preset("paper")["inbetween"]["blend_tau"], 0.07936507936507936)

    def test_demo(self):
        demo, paper = mf.preset("demo").to_dict(), mf.preset("paper").to_dict()
        self.assertEqual(demo["object_sampler"], {"latent_dim": 16, "hidden": 64})
        self.assertEqual(demo["goal_net"], {"latent_dim": 16, "hidden": 64, "rh2obj_points": 99})
        for key in ("hyper_hidden", "width", "layers", "rank"):
            paper["inbetween"][key] = {"hyper_hidden": 128, "width": 64, "layers": 3, "rank": 4}[key]
        paper["object_sampler"]["hidden"] = paper["goal_net"]["hidden"] = 64
        demo.pop("provenance")
        paper.pop("provenance")
        self.assertEqual(demo, paper)

    def test_tiny(self):
        m = mf.preset("tiny")
        self.assertEqual(m.tasks, ["lift", "pass"])
        self.assertEqual(m.goal_tasks, ["touch", "lift", "pass"])
        self.assertEqual(m["inbetween"], {
            "hyper_hidden": 16, "hyper_res_blocks": 2, "layers": 2, "width": 16, "rank": 2,
            "time_frequencies": 4, "contact_head": True, "contact_markers": 8, "blend_tau": 5 / 63})
        self.assertEqual(m["bps"], {"points": 64, "radius": 0.15})

    def test_unknown_preset(self):
        with self.assertRaises(ValueError):
            mf.preset("huge")

    def test_json_round_trip(self):
        for name in mf.PRESETS:
            m = mf.preset(name)
            self.assertEqual(mf.Manifest.from_json(m.to_json()).to_dict(), m.to_dict())

    def test_derived_sizes(self):
        s = mf.preset("paper").sizes()
        self.assertEqual((s.P6, s.in_os, s.in_gn, s.in_h, s.G, s.out_o), (330, 41, 1060, 663, 17, 333))
        self.assertEqual(s.Pc, 3 * (8 * (256 + 273) + 256) + 8 * (256 + 17) + 256 + 8 * (333 + 273) + 333)
        self.assertEqual(s.inr_layers, (("l1", 256, 17), ("l2", 256, 273), ("l3", 256, 273), ("l4", 256, 273),
                                        ("out", 333, 273)))
        t = mf.preset("tiny").sizes()
        self.assertEqual((t.in_os, t.in_gn, t.G, t.out_o), (4 + 2 + 10 + 9, 10 + 3 + 64 + 3 + 4, 9, 341))
        self.assertEqual(t.Pc, (2 * (16 + 9) + 16) + (2 * (16 + 25) + 16) + (2 * (341 + 25) + 341))


class Validation(unittest.TestCase):
    def assertRejects(self, mutate, *words):
        d = mf.preset("paper").to_dict()
        mutate(d)
        with self.assertRaises(ValueError) as cm:
            mf.Manifest.from_dict(d)
        for word in words:
            self.assertIn(word, str(cm.exception))

    def test_every_key_is_required(self):
        base = mf.preset("paper").to_dict()
        for key in base:
            self.assertRejects(lambda d, k=key: d.pop(k), key, "missing")
            for sub in (base[key] if isinstance(base[key], dict) else {}):
                self.assertRejects(lambda d, k=key, s=sub: d[k].pop(s), f"{key}.{sub}", "missing")

    def test_integers_are_positive_integers(self):
        for section, keys in mf._SECTIONS.items():
            for key, kind in keys.items():
                if kind != "int":
                    continue
                for bad in (0, -3, 2.0, True, "8", None):
                    self.assertRejects(lambda d, s=section, k=key, v=bad: d[s].__setitem__(k, v), f"{section}.{key}")

    def test_reals(self):
        for section, key in (("bps", "radius"), ("inbetween", "blend_tau")):
            for bad in (0, -0.1, float("nan"), float("inf"), "0.1", True, None):
                self.assertRejects(lambda d, s=section, k=key, v=bad: d[s].__setitem__(k, v), f"{section}.{key}")
        self.assertRejects(lambda d: d["inbetween"].__setitem__("blend_tau", 0.6), "blend_tau")
        d = mf.preset("paper").to_dict()
        d["inbetween"]["blend_tau"] = 0.5
        d["bps"]["radius"] = 1  # an integer is a number
        mf.Manifest.from_dict(d)

    def test_contact_head_is_bool(self):
        for bad in (1, 0, "true", None):
            self.assertRejects(lambda d, v=bad: d["inbetween"].__setitem__("contact_head", v), "contact_head")

    def test_format_version_provenance(self):
        self.assertRejects(lambda d: d.__setitem__("format", "safetensors"), "format")
        self.assertRejects(lambda d: d.__setitem__("version", 2), "version")
        self.assertRejects(lambda d: d.__setitem__("version", "1"), "version")
        self.assertRejects(lambda d: d.__setitem__("version", True), "version")
        self.assertRejects(lambda d: d.__setitem__("provenance", 3), "provenance")

    def test_tasks(self):
        self.assertRejects(lambda d: d.update(tasks=[], goal_tasks=["touch"]), "tasks")
        self.assertRejects(lambda d: d.update(tasks=["a", "a"], goal_tasks=["touch", "a", "a"]), "tasks", "twice")
        self.assertRejects(lambda d: d.update(tasks=["touch"], goal_tasks=["touch", "touch"]), "touch")
        self.assertRejects(lambda d: d.update(tasks=["a", ""], goal_tasks=["touch", "a", ""]), "tasks")
        self.assertRejects(lambda d: d.update(tasks=["a", 3], goal_tasks=["touch", "a", 3]), "tasks")
        self.assertRejects(lambda d: d.update(tasks="lift"), "tasks")
        self.assertRejects(lambda d: d["goal_tasks"].reverse(), "goal_tasks")
        self.assertRejects(lambda d: d["goal_tasks"].pop(0), "goal_tasks")
        self.assertRejects(lambda d: d["goal_tasks"].append("extra"), "goal_tasks")

    def test_sections_are_objects(self):
        self.assertRejects(lambda d: d.__setitem__("body", [55, 10]), "body")

    def test_not_an_object(self):
        for text in ("[]", "3", "nope"):
            with self.assertRaises(ValueError):
                mf.Manifest.from_json(text)

    def test_unknown_keys_are_ignored(self):
        d = mf.preset("tiny").to_dict()
        d["comment"] = "x"
        d["body"]["note"] = 1
        m = mf.Manifest.from_dict(d)
        self.assertNotIn("comment", json.loads(m.to_json()))


class Envelope(unittest.TestCase):
    GOOD = {"object_distance": [0.4, 4.0], "object_azimuth": [-180, 180], "object_height": [0.0, 1.75],
            "object_size": [0.03, 0.45], "betas": [-2.0, 2.0]}

    def test_optional_and_kept(self):
        self.assertIsNone(mf.preset("tiny").envelope)
        self.assertNotIn("envelope", json.loads(mf.preset("tiny").to_json()))
        m = mf.preset("tiny").replace(envelope=self.GOOD)
        self.assertEqual(m.envelope, self.GOOD)
        back = mf.Manifest.from_json(m.to_json())
        self.assertEqual(json.loads(back.to_json())["envelope"], self.GOOD)
        # Every key is optional, the empty envelope too; a range may be one point.
        for partial in ({}, {"betas": [-1, 1]}, {"object_height": [0.8, 0.8]}):
            self.assertEqual(mf.preset("tiny").replace(envelope=partial).envelope, partial)

    def test_bad_envelopes_name_the_key(self):
        def rejects(envelope, *words):
            with self.assertRaises(ValueError) as cm:
                mf.preset("tiny").replace(envelope=envelope)
            for word in words:
                self.assertIn(word, str(cm.exception))

        rejects([0.4, 4.0], "envelope must be an object")
        rejects({"object_reach": [0, 1]}, "envelope.object_reach is not an envelope key", "object_distance")
        for bad in ([4.0, 0.4], [0, float("nan")], [float("-inf"), 1], [1], [0, 1, 2], "0,1", [0, "1"], [False, 1],
                    None, {"min": 0, "max": 1}):
            rejects({"object_distance": bad}, "envelope.object_distance must be [min, max]")


class Schema(unittest.TestCase):
    def test_names_and_shapes(self):
        m = mf.preset("paper")
        e = mf.expected_tensors(m)
        self.assertEqual(list(e), sorted(e))
        self.assertEqual(len(e), 71)
        self.assertEqual(e["object_sampler.norm.mean"], (41,))
        self.assertEqual(e["object_sampler.rb1.fc3.weight"], (256, 41))
        self.assertEqual(e["object_sampler.rb2.fc1.weight"], (256, 297))
        self.assertEqual(e["object_sampler.rb2.fc3.weight"], (256, 297))
        self.assertNotIn("object_sampler.rb3.fc3.weight", e)
        self.assertEqual(e["object_sampler.head_r_off.weight"], (6, 256))
        self.assertEqual(e["goal_net.head_pose.weight"], (330, 256))
        self.assertEqual(e["goal_net.head_rh2obj.bias"], (297,))
        self.assertEqual(e["goal_net.head_head.weight"], (3, 256))
        self.assertEqual(e["bps.basis"], (1024, 3))
        self.assertEqual(e["inbetween.hyper.fc0.weight"], (512, 663))
        self.assertEqual(e["inbetween.hyper.res2.alpha"], (1,))
        self.assertNotIn("inbetween.hyper.res3.weight", e)
        self.assertEqual(e["inbetween.hyper.connector.weight"], (m.sizes().Pc, 512))
        self.assertEqual(e["inbetween.inr.l1.weight_shared"], (256, 17))
        self.assertEqual(e["inbetween.inr.l4.weight_shared"], (256, 273))
        self.assertEqual(e["inbetween.inr.out.weight_shared"], (333, 273))
        self.assertEqual(e["inbetween.inr.out.bias_shared"], (333,))
        self.assertEqual(len(mf.expected_tensors(mf.preset("demo"))), 69)  # one INR layer fewer

    def test_rb1_fc3_absent_when_input_equals_hidden(self):
        m = mf.preset("tiny").replace(object_sampler={"latent_dim": 4, "hidden": 25})
        e = mf.expected_tensors(m)
        self.assertNotIn("object_sampler.rb1.fc3.weight", e)
        self.assertNotIn("object_sampler.rb1.fc3.bias", e)
        self.assertIn("object_sampler.rb2.fc3.weight", e)
        self.assertIn("goal_net.rb1.fc3.weight", e)

    def test_contact_head_widens_the_output(self):
        m = mf.preset("tiny")
        self.assertEqual(mf.expected_tensors(m)["inbetween.inr.out.weight_shared"], (341, 25))
        off = m.replace(inbetween={"contact_head": False})
        self.assertEqual(mf.expected_tensors(off)["inbetween.inr.out.weight_shared"], (333, 25))

    @unittest.skipUnless(_paths.HAVE_NUMPY, "python3-numpy not installed")
    def test_validate_tensors(self):
        m = mf.preset("tiny")
        good = {k: np.zeros(v, np.float32) for k, v in mf.expected_tensors(m).items()}
        mf.validate_tensors(m, good)

        def rejects(tensors, *words):
            with self.assertRaises(ValueError) as cm:
                mf.validate_tensors(m, tensors)
            for word in words:
                self.assertIn(word, str(cm.exception))

        t = dict(good)
        del t["goal_net.head_head.bias"]
        rejects(t, "missing", "goal_net.head_head.bias")
        t = dict(good, **{"goal_net.head_extra.bias": np.zeros(3, np.float32)})
        rejects(t, "unexpected", "goal_net.head_extra.bias")
        t = dict(good, **{"bps.basis": np.zeros((3, 64), np.float32)})
        rejects(t, "bps.basis", "shape [3, 64]", "[64, 3]")
        t = dict(good, **{"inbetween.hyper.res1.alpha": np.zeros((), np.float32)})
        rejects(t, "inbetween.hyper.res1.alpha", "shape")
        for bad in (np.nan, np.inf, -np.inf):
            w = np.zeros((16, 9), np.float32)
            w[3, 4] = bad
            rejects(dict(good, **{"inbetween.inr.l1.weight_shared": w}), "inbetween.inr.l1.weight_shared",
                    "non-finite")


if __name__ == "__main__":
    unittest.main()
