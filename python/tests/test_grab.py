"""The GRAB converter (python/toho_train/grab.py) on the synthetic GRAB-layout sequence of
python/tools/make_synthetic_grab.py (its docstring says what motion it holds)."""
import copy
import importlib.util
import os
import subprocess
import sys
import tempfile
import unittest

try:
    from . import _paths
except ImportError:
    import _paths

TOOLS = os.path.join(_paths.PYTHON_DIR, "tools")

if _paths.HAVE_NUMPY:
    import numpy as np
    from toho_train.grab import load_grab_sequence
    from toho_train.windows import windows

    _spec = importlib.util.spec_from_file_location("make_synthetic_grab", os.path.join(TOOLS, "make_synthetic_grab.py"))
    SG = importlib.util.module_from_spec(_spec)
    _spec.loader.exec_module(SG)

# (x, y, z) z up -> (x, z, -y) y up
Z_TO_Y = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]) if _paths.HAVE_NUMPY else None


def find_toho():
    return _paths.toho_binary("object")


def rodrigues(aa):
    """[N, 3] -> [N, 3, 3], written here again so the test does not share the converter's code."""
    out = []
    for v in np.asarray(aa, dtype=np.float64):
        angle = np.linalg.norm(v)
        if angle < 1e-12:
            out.append(np.eye(3))
            continue
        x, y, z = v / angle
        K = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
        out.append(np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K)
    return np.stack(out)


def write_root(root, *seqs):
    """A GRAB root holding the box mesh and the given (file name, sequence dict) pairs."""
    mesh_dir = os.path.join(root, "tools", "object_meshes", "contact_meshes")
    os.makedirs(mesh_dir, exist_ok=True)
    SG.box_ply(os.path.join(mesh_dir, "box.ply"))
    paths = []
    for name, seq in seqs:
        path = os.path.join(root, "grab", seq["sbj_id"], name)
        SG.write_sequence(path, seq)
        paths.append(path)
    return paths


@unittest.skipUnless(_paths.HAVE_NUMPY, "python3-numpy not installed")
class Reading(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.addCleanup(self.dir.cleanup)

    def write(self, seq):
        return write_root(self.dir.name, ("box_lift_1.npz", seq))[0]

    def test_reads_the_synthetic_sequence(self):
        s = load_grab_sequence(self.write(SG.sequence()))
        self.assertEqual((s["framerate"], s["n_frames"], s["motion_intent"], s["obj_name"]), (120.0, 80, "lift", "box"))
        self.assertEqual(s["fullpose"].shape, (80, 165))
        self.assertEqual(s["contact_object"].shape, (80, 8))
        self.assertEqual(s["object_mesh"], "tools/object_meshes/contact_meshes/box.ply")

    def expect_error(self, seq, key):
        path = self.write(seq)
        with self.assertRaises(ValueError) as e:
            load_grab_sequence(path)
        self.assertIn(f"'{key}'", str(e.exception))
        self.assertIn(path, str(e.exception))

    def test_missing_key_names_the_key(self):
        for key in ["motion_intent", "framerate", "body.params.fullpose", "object.params.global_orient",
                    "contact.object", "object.object_mesh"]:
            seq = copy.deepcopy(SG.sequence())
            *parents, last = key.split(".")
            node = seq
            for p in parents:
                node = node[p]
            del node[last]
            with self.subTest(key=key):
                self.expect_error(seq, key)

    def test_mis_shaped_key_names_the_key(self):
        seq = SG.sequence()
        seq["body"]["params"]["transl"] = seq["body"]["params"]["transl"][:, :2]
        self.expect_error(seq, "body.params.transl")
        seq = SG.sequence()
        seq["object"]["params"]["transl"] = seq["object"]["params"]["transl"][:-1]
        self.expect_error(seq, "object.params.transl")
        seq = SG.sequence()
        seq["n_frames"] = 79
        self.expect_error(seq, "n_frames")

    def test_not_an_npz(self):
        path = os.path.join(self.dir.name, "x.npz")
        with open(path, "wb") as f:
            f.write(b"not a zip")
        with self.assertRaisesRegex(ValueError, "not"):
            load_grab_sequence(path)

    def test_windows(self):
        self.assertEqual(windows(127), [(0, 64), (16, 80), (32, 96), (48, 112)])
        self.assertEqual(windows(64), [(0, 64)])
        self.assertEqual(windows(63), [])


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Conversion(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.toho = find_toho()
        if cls.toho is None:
            raise unittest.SkipTest("no toho binary with `toho object` (set TOHO_BINARY or build build/toho)")
        from toho_train.grab import convert_grab
        cls.convert_grab = staticmethod(convert_grab)
        cls.dir = tempfile.TemporaryDirectory()
        cls.body = os.path.join(cls.dir.name, "body.npz")
        r = subprocess.run([cls.toho, "body", "--npz", cls.body], capture_output=True, text=True, timeout=120)
        if r.returncode != 0:
            raise RuntimeError(r.stderr)
        cls.raw = SG.sequence()
        cls.d, cls.summary, _ = cls.convert(cls, [("box_lift_1.npz", cls.raw)], "base")

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def convert(self, seqs, name, body=None):
        root = os.path.join(self.dir.name, name)
        paths = write_root(root, *seqs)
        out = os.path.join(root, "out.npz")
        messages = []
        summary = self.convert_grab(paths, body or self.body, self.toho, out, log=messages.append)
        with np.load(out, allow_pickle=False) as f:
            return {k: f[k] for k in f.files}, summary, messages

    def test_layout(self):
        d = self.d
        self.assertEqual(set(d), {"format", "version", "source", "fps", "tasks", "objects", "object_points",
                                  "seq_start", "seq_frames", "touch_frame", "task", "object", "betas", "poses",
                                  "trans", "object_transl", "object_orient", "contacts"})
        self.assertEqual((str(d["format"]), int(d["version"]), float(d["fps"])), ("toho-sequences", 1, 30.0))
        self.assertEqual(list(d["tasks"]), ["lift", "pass", "offhand", "drink", "pour", "inspect"])
        self.assertEqual(list(d["objects"]), ["grab:box@1.00"])
        self.assertEqual(d["object_points"].shape, (1, 2048, 3))
        self.assertLessEqual(np.abs(d["object_points"]).max(), SG.HALF + 1e-6)
        # 80 frames at 120 fps -> every 4th: 20 at 30 fps.
        self.assertEqual(d["seq_frames"].tolist(), [20])
        self.assertEqual(d["seq_start"].tolist(), [0])
        self.assertEqual((d["task"].tolist(), d["object"].tolist()), ([0], [0]))
        for key, shape, dtype in [("poses", (20, 165), np.float32), ("trans", (20, 3), np.float32),
                                  ("object_transl", (20, 3), np.float32), ("object_orient", (20, 3), np.float32),
                                  ("contacts", (20, 8), np.uint8), ("betas", (1, 10), np.float32)]:
            self.assertEqual((d[key].shape, d[key].dtype), (shape, dtype), key)
        self.assertTrue((d["betas"] == 0).all())

    def test_y_up_known_point(self):
        with np.load(self.body) as b:
            self.assertTrue(np.allclose(b["joint_template"][0], 0))  # procedural body: J0 = 0
        t = self.raw["body"]["params"]["transl"][::4]
        np.testing.assert_allclose(t[0], [0, 0, 1])
        np.testing.assert_allclose(self.d["trans"][0], [0, 1, 0], atol=1e-6)  # z up (0,0,1) -> y = 1
        np.testing.assert_allclose(self.d["trans"], t @ Z_TO_Y.T, atol=1e-6)
        # GRAB's upright body (pi/2 about x) is upright without a global rotation in y up.
        np.testing.assert_allclose(self.d["poses"][:, :3], 0, atol=1e-6)
        np.testing.assert_array_equal(self.d["poses"][:, 3:], self.raw["body"]["params"]["fullpose"][::4, 3:])

    def test_pelvis_rest_offset_is_respected(self):
        offset = np.array([0.02, 0.3, -0.05], dtype=np.float32)
        with np.load(self.body) as b:
            shifted = {k: b[k] for k in b.files}
        shifted["joint_template"] = shifted["joint_template"] + offset
        shifted["v_template"] = shifted["v_template"] + offset
        body = os.path.join(self.dir.name, "shifted_body.npz")
        np.savez(body, **shifted)
        d, _, _ = self.convert([("box_lift_1.npz", self.raw)], "shifted", body=body)
        # The pelvis (J0 + trans) is the GRAB pelvis with the axes swapped.
        t = self.raw["body"]["params"]["transl"][::4].astype(np.float64)
        np.testing.assert_allclose(offset + d["trans"], (offset + t) @ Z_TO_Y.T, atol=1e-5)
        self.assertGreater(np.abs(d["trans"] - t @ Z_TO_Y.T).max(), 0.1)

    def test_object_pose_maps_local_points_to_the_same_world_points(self):
        p = self.d["object_points"][0][::64].astype(np.float64)
        go = self.raw["object"]["params"]["global_orient"][::4]
        tg = self.raw["object"]["params"]["transl"][::4]
        Rc = rodrigues(self.d["object_orient"])
        for k in range(20):
            grab_world = p @ rodrigues(go[k:k + 1])[0] + tg[k]  # GRAB's ObjectModel: v @ R + t
            ours = p @ Rc[k].T + self.d["object_transl"][k]      # column vectors: R v + t
            np.testing.assert_allclose(ours, grab_world @ Z_TO_Y.T, atol=1e-5, err_msg=f"frame {k}")

    def test_touch_frame(self):
        # Right hand from 120-fps frame 30 (the left hand's earlier touch does not count): the
        # first kept frame is 32, i.e. frame 8 at 30 fps.
        self.assertEqual(self.d["touch_frame"].tolist(), [8])
        d, _, _ = self.convert([("box_lift_1.npz", SG.sequence(hand_contact=False))], "no_hand")
        # Without right-hand labels: the object starts rising at frame 40 (30 fps: 10) and is
        # 16.7 mm up one frame later.
        self.assertEqual(d["touch_frame"].tolist(), [11])

    def test_touch_at_the_first_frame_is_skipped(self):
        seq = SG.sequence()
        seq["contact"]["object"][:, 0] = 22  # the right hand holds the object from frame 0
        _, summary, _ = self.convert([("box_lift_1.npz", self.raw), ("box_lift_2.npz", seq)], "touch0")
        self.assertEqual(summary["sequences"], 1)
        self.assertIn("touch frame 0", summary["skipped"][0][1])

    def test_the_training_reader_accepts_the_output(self):
        from toho_train.dataset_io import load_sequences
        load_sequences(os.path.join(self.dir.name, "base", "out.npz"))

    def test_foot_contacts(self):
        # Feet 4-5 cm above the floor; standing until frame 10, then moving at 2 m/s.
        c = self.d["contacts"]
        self.assertTrue((c[:10] == 1).all(), c)
        self.assertTrue((c[10:] == 0).all(), c)

    def test_unknown_intent_is_skipped(self):
        d, summary, messages = self.convert([("box_lift_1.npz", self.raw),
                                             ("box_fly_1.npz", SG.sequence(intent="fly"))], "intents")
        self.assertEqual(summary["sequences"], 1)
        self.assertEqual(d["seq_frames"].tolist(), [20])
        self.assertEqual(len(summary["skipped"]), 1)
        self.assertIn("box_fly_1.npz", summary["skipped"][0][0])
        self.assertTrue(any("'fly'" in m for m in messages), messages)
        with self.assertRaisesRegex(ValueError, "no sequence converted"):
            self.convert([("box_fly_1.npz", SG.sequence(intent="fly"))], "only_unknown")

    def test_framerate_must_be_a_multiple_of_30(self):
        seq = SG.sequence()
        seq["framerate"] = 100.0
        with self.assertRaisesRegex(ValueError, "framerate 100 is not an integer multiple of 30"):
            self.convert([("box_lift_1.npz", seq)], "fps100")

    def test_subject_betas_file(self):
        root = os.path.join(self.dir.name, "betas")
        os.makedirs(os.path.join(root, "tools", "subject_meshes", "male"))
        np.save(os.path.join(root, "tools", "subject_meshes", "male", "s1_betas.npy"), np.array([0.5, -0.25]))
        d, _, messages = self.convert([("box_lift_1.npz", self.raw)], "betas")
        np.testing.assert_allclose(d["betas"][0], [0.5, -0.25] + [0] * 8)
        with np.load(self.body) as b:
            J0 = b["joint_template"][0] + b["joint_shapedirs"][0] @ d["betas"][0]
        t = self.raw["body"]["params"]["transl"][::4].astype(np.float64)
        np.testing.assert_allclose(d["trans"], (J0 + t) @ Z_TO_Y.T - J0, atol=1e-5)
        self.assertTrue(any("s1_betas.npy" in m for m in messages), messages)

    def test_cli(self):
        root = os.path.join(self.dir.name, "cli")
        write_root(root, ("box_lift_1.npz", self.raw))
        out = os.path.join(root, "out", "grab.npz")
        os.makedirs(os.path.dirname(out))
        run = lambda *extra: subprocess.run(
            [sys.executable, os.path.join(TOOLS, "convert_grab.py"), root, "--body", self.body, "--out", out,
             "--toho", self.toho, *extra], capture_output=True, text=True, timeout=300)
        r = run("--subjects", "s1")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("1 sequences", r.stdout)
        self.assertEqual(os.listdir(os.path.dirname(out)), ["grab.npz"])  # no temporary left
        r = run("--subjects", "s9")
        self.assertEqual(r.returncode, 1)
        self.assertIn("s9", r.stderr)


if __name__ == "__main__":
    unittest.main()
