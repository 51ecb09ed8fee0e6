"""The procedural data set: format, determinism, and the physical promises of docs/TRAINING.md
(feet on the ground, the object still until touched and then rigid in the right hand)."""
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
        cls.data = dataset.generate(cls.body_npz, cls.toho, 4, seed=5)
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
        again = dataset.generate(self.body_npz, self.toho, 2, seed=5)
        n = int(again["seq_frames"].sum())
        np.testing.assert_array_equal(again["poses"], self.data["poses"][:n])
        other = dataset.generate(self.body_npz, self.toho, 1, seed=6)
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


if __name__ == "__main__":
    unittest.main()
