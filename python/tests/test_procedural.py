"""The procedural data set: format, determinism, the same motion at any frame rate, the envelope
it covers, and the physical promises of docs/TRAINING.md (feet on the ground, the object still
until touched and then rigid in the right hand; both palms on a big object)."""
import os
import subprocess
import tempfile
import unittest

try:
    from . import _paths
except ImportError:
    import _paths

if _paths.HAVE_TORCH:
    import numpy as np
    from toho_train.body import axis_angle_to_matrix_np
    from toho_train.dataset_io import load_sequences, write_sequences
    from toho_train.procedural import dataset
    from toho_train.procedural.poses import stand
    from toho_train.procedural.rig import BodyArrays, PosedBody


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class ProceduralDataSet(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.toho = _paths.toho_binary()
        if cls.toho is None:
            raise unittest.SkipTest("no toho binary (set TOHO_BINARY)")
        cls.tmp = tempfile.TemporaryDirectory()
        cls.body_npz = os.path.join(cls.tmp.name, "body.npz")
        subprocess.run([cls.toho, "body", "--npz", cls.body_npz], check=True, stdout=subprocess.DEVNULL)
        cls.data = dataset.generate(cls.body_npz, cls.toho, 4, seed=5, fps=20.0)
        cls.arrays = BodyArrays(cls.body_npz)

    def sequence(self, s):
        d = self.data
        a, n = int(d["seq_start"][s]), int(d["seq_frames"][s])
        body = PosedBody(self.arrays, d["betas"][s].astype(np.float64))
        R = axis_angle_to_matrix_np(d["poses"][a:a + n].reshape(n, 55, 3))
        markers = body.vertices(R, d["trans"][a:a + n].astype(np.float64), self.arrays.markers)
        R_o = axis_angle_to_matrix_np(d["object_orient"][a:a + n])
        return body, R, markers, R_o, d["object_transl"][a:a + n].astype(np.float64)

    def test_format(self):
        d = self.data
        self.assertEqual(str(d["format"]), "toho-sequences")
        frames = int(d["seq_frames"].sum())
        for key, shape in (("poses", (frames, 165)), ("trans", (frames, 3)), ("object_transl", (frames, 3)),
                           ("object_orient", (frames, 3)), ("contacts", (frames, 8)), ("betas", (4, 10))):
            self.assertEqual(d[key].shape, shape, key)
        self.assertEqual(d["object_points"].shape[1:], (2048, 3))
        self.assertTrue(all(np.isfinite(d[k]).all() for k in ("poses", "trans", "object_transl", "object_orient")))
        with tempfile.TemporaryDirectory() as tmp:  # numpy reads it back without pickle
            path = os.path.join(tmp, "d.npz")
            write_sequences(path, d)
            back = load_sequences(path)  # the checks training runs, without pickle
            np.testing.assert_array_equal(back["poses"], d["poses"])
            self.assertEqual(list(back["tasks"]), dataset.TASKS)
            self.assertEqual(os.listdir(tmp), ["d.npz"])  # no temporary left

    def test_same_seed_same_bits(self):
        again = dataset.generate(self.body_npz, self.toho, 2, seed=5, fps=20.0)
        n = int(again["seq_frames"].sum())
        np.testing.assert_array_equal(again["poses"], self.data["poses"][:n])
        other = dataset.generate(self.body_npz, self.toho, 1, seed=6, fps=20.0)
        self.assertFalse(np.array_equal(other["betas"][0], self.data["betas"][0]))

    def test_starts_standing_at_the_origin(self):
        for s in range(4):
            body, R, markers, _, _ = self.sequence(s)
            a = int(self.data["seq_start"][s])
            np.testing.assert_allclose(R[0, 16:20], stand()[16:20], atol=1e-5)  # the STAND arms
            self.assertAlmostEqual(float(body.vertices(R[:1], self.data["trans"][a:a + 1].astype(np.float64))[0, :, 1].min()),
                                   0.0, delta=0.02)
            self.assertLess(abs(self.data["trans"][a, 0]) + abs(self.data["trans"][a, 2]), 1e-6)

    def test_feet_stay_on_the_ground(self):
        for s in range(4):
            _, _, markers, _, _ = self.sequence(s)
            feet = markers[:, 6:14]
            self.assertGreater(feet[:, :, 1].min(), -0.01)       # never through the floor
            self.assertLess(feet[-1, :, 1].max(), 0.08)           # standing at the end
            self.assertGreater(feet[:, :, 1].max(), 0.03)         # but the feet were lifted to walk

    def test_object_still_then_rigid_in_the_right_hand(self):
        for s in range(4):
            _, _, markers, R_o, t_o = self.sequence(s)
            touch = int(self.data["touch_frame"][s])
            np.testing.assert_allclose(t_o[:touch + 1], np.repeat(t_o[:1], touch + 1, 0), atol=1e-6)
            hand = markers[touch:, 0:6]
            # Hand markers in the object's frame do not move during the manipulation.
            local = np.einsum("fji,fmj->fmi", R_o[touch:], hand - t_o[touch:, None])
            self.assertLess(np.abs(local - local[:1]).max(), 2e-3)
            self.assertGreater(np.linalg.norm(t_o[-1] - t_o[touch]), 0.15)  # and it was carried
            # The palm is at the object's surface at the touch frame.
            points = self.data["object_points"][self.data["object"][s]] @ R_o[touch].T + t_o[touch]
            self.assertLess(np.linalg.norm(points - markers[touch, 0], axis=1).min(), 0.045)

    def test_any_frame_rate_is_the_same_motion(self):
        """Every builder works in τ: at 60 fps every third frame is the 20 fps frame."""
        dense = dataset.generate(self.body_npz, self.toho, 2, seed=5, fps=60.0, first=0)
        self.assertEqual(int(dense["touch_frame"][0]), 189)
        for s in range(2):
            a, n = int(self.data["seq_start"][s]), int(self.data["seq_frames"][s])
            b = int(dense["seq_start"][s])
            for key in ("poses", "trans", "object_transl"):
                np.testing.assert_allclose(dense[key][b:b + 3 * n - 2:3], self.data[key][a:a + n], atol=2e-5, err_msg=key)
        self.assertEqual(dataset.segment_frames(30.0 / 0.9), 106)
        with self.assertRaises(ValueError):
            dataset.segment_frames(30.0)  # 3.15 s is 94.5 frames

    def test_envelope_covers_the_requests_users_make(self):
        import json
        env = json.loads(str(self.data["envelope"]))
        self.assertEqual(env["object_distance"], [0.4, 4.0])
        self.assertEqual(env["object_azimuth"], [-180.0, 180.0])
        self.assertEqual(env["object_height"], [0.0, 1.7])
        self.assertLessEqual(env["object_size"][0], 0.03)
        self.assertGreaterEqual(env["object_size"][1], 0.4)
        for points in self.data["object_points"]:  # every object of the data set is inside
            size = dataset.object_size(points)
            self.assertTrue(env["object_size"][0] <= size <= env["object_size"][1], size)

    def test_hard_scenes_are_reached(self):
        """The floor, a 1.6 m shelf, behind the person, a crate: the palm(s) on the surface at
        the touch frame, the feet on the floor throughout."""
        from toho_train.procedural.sequence import SequenceBuilder
        names = list(self.data["objects"])
        table = list(self.data["object_points"])
        rng = np.random.default_rng(11)
        cases = (("ball@1.20", 0.0, 1.2, 0.3), ("mug@1.00", 1.6, 1.5, 0.0), ("mug@1.00", 0.87, 1.5, np.pi),
                 ("crate@1.00", 0.5, 2.0, 0.4), ("crate@1.00", 0.0, 1.0, -2.0))
        for name, height, distance, bearing in cases:
            scene, _ = dataset.draw_scene(rng, table)
            scene.object_points = table[names.index(name)].astype(np.float64)
            scene.support_height, scene.object_distance, scene.object_bearing = height, distance, bearing
            extent = scene.object_points.max(0) - scene.object_points.min(0)
            scene.two_hands = bool(min(extent[0], extent[2]) >= dataset.TWO_HANDS_WIDTH)
            body = PosedBody(self.arrays, scene.betas)
            T = 64
            local, transl, R_o, t_o = SequenceBuilder(body, scene, T, rng).build()
            markers = body.vertices(local, transl, self.arrays.markers)
            world = scene.object_points @ R_o[T - 1].T + t_o[T - 1]
            palm = np.linalg.norm(world - markers[T - 1, 0], axis=1).min()
            self.assertLess(palm, 0.04, name)
            self.assertAlmostEqual(float(world[:, 1].min()), height, delta=1e-6)  # standing on its support
            if scene.two_hands:  # the left palm: the right palm's mirror vertex (the body is symmetric)
                rest = self.arrays.v_template
                mirror = int(np.linalg.norm(rest - rest[self.arrays.markers[0]] * [-1, 1, 1], axis=1).argmin())
                left_palm = body.vertices(local[T - 1:T], transl[T - 1:T], [mirror])[0, 0]
                self.assertLess(np.linalg.norm(world - left_palm, axis=1).min(), 0.04, name)
            self.assertGreater(markers[:, 6:14, 1].min(), -0.01, name)
            self.assertLess(markers[-1, 6:14, 1].max(), 0.08, name)  # standing up straight at the end


if __name__ == "__main__":
    unittest.main()
