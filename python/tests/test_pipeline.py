"""toho_train.pipeline: Philox known answers, the yaw frames, Kabsch, the evaluation metrics, and
the whole PyTorch request against `toho generate --backend cpu` on the tiny fixture model (skipped
without a toho binary that has `generate`: $TOHO_BINARY, build/toho, build-me/toho)."""
import importlib.util
import os
import subprocess
import tempfile
import unittest

try:
    from . import _paths
except ImportError:
    import _paths

MODEL = os.path.join(_paths.FIXTURES_DIR, "tiny_model.safetensors")
EVALUATE = os.path.join(_paths.PYTHON_DIR, "tools", "evaluate.py")

if _paths.HAVE_TORCH:
    import numpy as np
    import torch
    from toho_ref.modules import Model
    from toho_train import frames as fr
    from toho_train import pipeline as pl
    from toho_train.body import axis_angle_to_matrix, load_body


def load_evaluate():
    spec = importlib.util.spec_from_file_location("toho_evaluate", EVALUATE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def random_rotations(rs, n):
    return axis_angle_to_matrix(torch.as_tensor(rs.randn(n, 3) * 1.5))


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Philox(unittest.TestCase):
    def test_random123_known_answers(self):
        # tests/philox_test.cpp (Random123 kat_vectors).
        cases = [
            ([0, 0, 0, 0], [0, 0], [0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8]),
            ([0xffffffff] * 4, [0xffffffff] * 2, [0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd]),
            ([0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344], [0xa4093822, 0x299f31d0],
             [0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1]),
        ]
        for counter, key, expected in cases:
            self.assertEqual([int(v) for v in pl.philox4x32_10(counter, key)], expected)
        # Vectorized: the same answers in one call.
        got = pl.philox4x32_10([c for c, _, _ in cases], [k for _, k, _ in cases])
        self.assertEqual(got.tolist(), [e for _, _, e in cases])

    def test_streams_prefixes_and_temperature(self):
        a = pl.standard_normals(42, 7, pl.STAGE_GOAL_TOUCH, 16)
        self.assertTrue(np.array_equal(a, pl.standard_normals(42, 7, pl.STAGE_GOAL_TOUCH, 16)))
        self.assertFalse(np.array_equal(a, pl.standard_normals(42, 8, pl.STAGE_GOAL_TOUCH, 16)))
        self.assertFalse(np.array_equal(a, pl.standard_normals(42, 7, pl.STAGE_GOAL_TASK, 16)))
        self.assertTrue(np.array_equal(pl.standard_normals(42, 7, pl.STAGE_GOAL_TOUCH, 5), a[:5]))
        np.testing.assert_allclose(pl.standard_normals(42, 7, pl.STAGE_GOAL_TOUCH, 16, 0.5), 0.5 * a, rtol=1e-6)
        # 64-bit seeds and streams use both words.
        self.assertFalse(np.array_equal(pl.standard_normals(1 << 32, 0, 1, 4), pl.standard_normals(0, 0, 1, 4)))
        self.assertFalse(np.array_equal(pl.standard_normals(0, 1 << 32, 1, 4), pl.standard_normals(0, 0, 1, 4)))
        x = pl.standard_normals(1, 0, pl.STAGE_OBJECT_SAMPLER, 4000)
        self.assertLess(abs(x.mean()), 0.1)
        self.assertLess(abs(x.var() - 1), 0.1)


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Frames(unittest.TestCase):
    """toho_train.frames as the pipeline uses it: frames over a batch applied to windows (trailing
    dimensions by Frame.expand), and segment frames built from canonical keyframes. The frame
    itself (start state canonical, vertical facing, a hand-worked yaw) is in test_training.py."""

    def setUp(self):
        rs = np.random.RandomState(3)
        self.B = 6
        self.root = random_rotations(rs, self.B)
        self.pelvis = torch.as_tensor(rs.randn(self.B, 3) * 0.1)
        self.t = torch.as_tensor(rs.randn(self.B, 3))
        self.f = fr.frame_from_start(self.root, self.pelvis, self.t)
        self.rs = rs

    def test_round_trips_over_windows(self):
        f, rs = self.f, self.rs
        p = torch.as_tensor(rs.randn(self.B, 7, 3))
        fw = f.expand(7)
        np.testing.assert_allclose(fr.points_from_frame(fw, fr.points_to_frame(fw, p)).numpy(), p.numpy(), atol=1e-12)
        # Each window row is mapped by its own batch entry's frame.
        np.testing.assert_allclose(fr.points_to_frame(fw, p)[:, 3].numpy(), fr.points_to_frame(f, p[:, 3]).numpy(),
                                   atol=1e-12)
        t = torch.as_tensor(rs.randn(self.B, 5, 3))
        pel = self.pelvis[:, None]
        fw = f.expand(5)
        np.testing.assert_allclose(fr.transl_from_frame(fw, fr.transl_to_frame(fw, t, pel), pel).numpy(), t.numpy(),
                                   atol=1e-12)
        pose = random_rotations(rs, self.B * 4 * 55).reshape(self.B, 4, 55, 3, 3)
        fw = f.expand(4)
        back = fr.pose_from_frame(fw, fr.pose_to_frame(fw, pose))
        np.testing.assert_allclose(back.numpy(), pose.numpy(), atol=1e-12)
        np.testing.assert_allclose(fr.pose_to_frame(fw, pose)[..., 1:, :, :].numpy(), pose[..., 1:, :, :].numpy())
        joints = torch.as_tensor(rs.randn(self.B, 4, 55, 3))
        fw = f.expand(4, 55)
        np.testing.assert_allclose(fr.points_from_frame(fw, fr.points_to_frame(fw, joints)).numpy(), joints.numpy(),
                                   atol=1e-12)

    def test_segment_frame_is_invariant_to_the_canonical_frame(self):
        # The engine builds each segment frame from canonical keyframes; the same frame from the
        # world keyframes gives the same segment-frame keyframes (evaluation relies on it).
        f, rs = self.f, self.rs
        R1 = random_rotations(rs, self.B)
        t1 = torch.as_tensor(rs.randn(self.B, 3))
        x = torch.as_tensor(rs.randn(self.B, 3))
        seg_w = fr.frame_from_start(R1, self.pelvis, t1)
        seg_c = fr.frame_from_start(fr.rotations_to_frame(f, R1), self.pelvis, fr.transl_to_frame(f, t1, self.pelvis))
        np.testing.assert_allclose(fr.points_to_frame(seg_w, x).numpy(),
                                   fr.points_to_frame(seg_c, fr.points_to_frame(f, x)).numpy(), atol=1e-12)
        np.testing.assert_allclose(fr.rotations_to_frame(seg_w, R1).numpy(),
                                   fr.rotations_to_frame(seg_c, fr.rotations_to_frame(f, R1)).numpy(), atol=1e-12)


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class KabschAndTau(unittest.TestCase):
    def test_kabsch_recovers_a_rotation_and_object_rides_with_the_hand(self):
        rs = np.random.RandomState(1)
        hand0 = torch.as_tensor(rs.randn(6, 3) * 0.05)
        R = random_rotations(rs, 4)
        shift = torch.as_tensor(rs.randn(4, 3))
        hand = torch.cat([hand0[None], hand0[None] @ R.transpose(-1, -2) + shift[:, None]])  # frame n: R_n x + s_n
        rot_1 = random_rotations(rs, 1)[0]
        t_1 = torch.as_tensor(rs.randn(3))
        obj_R, obj_t = pl.object_motion(hand, rot_1, t_1)
        np.testing.assert_allclose(obj_R[0].numpy(), rot_1.numpy(), atol=1e-10)
        np.testing.assert_allclose(obj_R[1:].numpy(), (R @ rot_1).numpy(), atol=1e-10)
        np.testing.assert_allclose(obj_t[1:].numpy(), ((R @ t_1[:, None])[..., 0] + shift).numpy(), atol=1e-10)

    def test_tau_specs(self):
        np.testing.assert_array_equal(pl.parse_tau_spec("5"), np.float32([0, 0.25, 0.5, 0.75, 1]))
        self.assertEqual(len(pl.parse_tau_spec("speed:2@33")), 17)
        self.assertEqual(len(pl.parse_tau_spec("duration:0.5@30")), 16)
        ds = pl.parse_tau_spec("dense-start:20:1.1")
        self.assertTrue(ds[0] == 0 and ds[-1] == 1 and np.all(np.diff(ds) > 0) and ds[1] < ds[-1] - ds[-2])
        de = pl.parse_tau_spec("dense-end:20:1.1")
        np.testing.assert_allclose(de, 1 - ds[::-1], atol=1e-6)
        for tau in (pl.tau_uniform(64), np.float32([0.1, 0.5, 0.3])):
            np.testing.assert_array_equal(pl.parse_tau_spec(pl.tau_spec_for(tau)), tau)


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Metrics(unittest.TestCase):
    def test_foot_skating(self):
        ev = load_evaluate()
        n = 11
        m = np.zeros((n, 14, 3))
        m[:, 6:, 1] = 0.02  # on the ground
        self.assertEqual(ev.foot_skating(m, 30.0)[:2], (0, n - 1))
        m[:, 6, 0] = np.arange(n) * 0.003  # one heel slides 3 mm / frame
        self.assertEqual(ev.foot_skating(m, 30.0)[:2], (n - 1, n - 1))
        self.assertEqual(ev.foot_skating(m, 15.0)[0], 0)  # 3 mm at 15 fps is under the scaled 5 mm
        m[:, 6, 1] = 0.2  # lifted: a swing, not a skate
        self.assertEqual(ev.foot_skating(m, 30.0)[0], 0)

    def test_hand_object_distance(self):
        ev = load_evaluate()
        pts = np.array([[0.0, 0, 0], [0.1, 0, 0]], np.float32)
        markers = np.zeros((2, 14, 3))
        markers[:, 0] = [0.0, 0.03, 0.0]
        markers[:, 1:6] = [0.1, 0.0, 0.05]
        R = np.stack([np.eye(3)] * 2)
        t = np.array([[0.0, 0, 0], [0.0, 0, 1.0]])
        palm, tips = ev.hand_object_distances(markers, R, t, pts)
        np.testing.assert_allclose(palm, [0.03, np.sqrt(0.03 ** 2 + 1)], atol=1e-9)
        np.testing.assert_allclose(tips[0], 0.05, atol=1e-9)


def find_toho():
    return _paths.toho_binary("generate")


TOHO = find_toho() if _paths.HAVE_TORCH else None


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
@unittest.skipUnless(TOHO, "no toho binary with `generate` ($TOHO_BINARY, build/toho, build-me/toho)")
class EngineParity(unittest.TestCase):
    """The PyTorch pipeline equals `toho generate --backend cpu` (float32) on the same inputs."""

    def test_two_requests(self):
        torch.set_num_threads(min(2, torch.get_num_threads()))
        with tempfile.TemporaryDirectory() as d:
            body_path = os.path.join(d, "body.npz")
            mug_path = os.path.join(d, "mug.npz")
            for cmd in ([TOHO, "body", "--npz", body_path], [TOHO, "object", "mug", "--npz", mug_path]):
                r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
                self.assertEqual(r.returncode, 0, r.stderr)
            body = load_body(body_path)
            model = Model.load(MODEL)
            P = pl.Pipeline(model, body)
            rs = np.random.RandomState(2)
            aa = (0.3 * rs.randn(55, 3)).astype(np.float32)
            aa[0] = [0.2, 2.2, -0.1]
            R0 = axis_angle_to_matrix(torch.as_tensor(aa, dtype=torch.float64)).numpy()
            obj_aa = np.float32([0.3, 1.2, -0.4])
            with np.load(mug_path) as z:
                mug = z["points"].astype(np.float32)
            requests = [
                pl.Request(task="lift", points=mug, object_name="mug",
                           object_translation=np.float32([0.1, 0.85, 0.4]), seed=3, stream=0,
                           tau_approach=pl.tau_uniform(16), tau_manipulation=pl.tau_uniform(12)),
                pl.Request(task="pass", points=(0.05 * rs.randn(300, 3)).astype(np.float32),
                           object_rotation=pl.rotation_from_axis_angle(obj_aa), object_axis_angle=obj_aa,
                           object_translation=np.float32([0.5, 0.9, -0.6]),
                           betas=np.float32([1.0, -0.5, 0.3, 0, 0, 0, 0, 0, 0, 0.2]),
                           start_pose_6d=R0[:, :2].reshape(55, 6).astype(np.float32),
                           start_translation=np.float32([0.5, 0.02, -1.0]), seed=11, stream=1,
                           tau_approach=pl.parse_tau_spec("dense-start:20:1.1"),
                           tau_manipulation=pl.parse_tau_spec("list:0.1,0.5,0.7,1")),
            ]
            ev = load_evaluate()
            exports, _ = ev.run_engine(TOHO, MODEL, requests, d, "cpu")
            with torch.no_grad():
                report = ev.parity(P, body, requests, exports)
        self.assertEqual(exports[0]["tau"].size, 16 + 12 - 1)  # the shared touch frame once
        self.assertEqual(exports[1]["tau"].size, 20 + 4)       # tau 0 added for stage 4, not output
        mx = report["max"]
        self.assertEqual(mx["tau"], 0.0)
        self.assertEqual(mx["segment"], 0.0)
        self.assertLess(mx["time"], 1e-6)
        for key in ("joints_m", "translation_m", "rotations_below_3.1rad", "object_rotation", "object_translation_m",
                    "final_object_rotation", "final_object_translation_m", "contacts"):
            self.assertLess(mx[key], 1e-4, key)


if __name__ == "__main__":
    unittest.main()
