"""python/toho_train training: frames, samples, the three objectives, the export. Everything is
built in a temporary directory (a toy body and a toy data set, the `tiny` preset)."""
import contextlib
import io
import json
import os
import tempfile
import unittest

try:
    from . import _paths
except ImportError:
    import _paths

if _paths.HAVE_TORCH:
    import numpy as np
    import torch
    from toho_ref import manifest as mf
    from toho_ref import modules as M
    from toho_ref.training import TrainingModel
    from toho_train import body as BD
    from toho_train import frames as FR
    from toho_train import toy_data
    from toho_train.goal_net import GoalNetObjective
    from toho_train.inbetweener import InbetweenObjective
    from toho_train.object_sampler import ObjectSamplerObjective
    from toho_train.procedural.rig import BodyArrays, PosedBody
    from toho_train.samples import build_samples, inbetween_targets, sequence_windows


def random_rotations(g, *shape):
    return M.rot6d_to_matrix(torch.randn(*shape, 6, generator=g, dtype=torch.float64))


class _Fixture:
    """One toy body, data set and sample set for the whole module."""
    tmp = None

    @classmethod
    def get(cls):
        if cls.tmp is None:
            torch.set_num_threads(1)
            cls.tmp = tempfile.TemporaryDirectory()
            d = cls.tmp.name
            cls.body_path = os.path.join(d, "body.npz")
            cls.data_path = os.path.join(d, "data.npz")
            toy_data.write_toy_body(cls.body_path)
            cls.manifest = mf.preset("tiny")
            toy_data.write_toy_dataset(cls.data_path, cls.body_path, cls.manifest.tasks, sequences=6, objects=2)
            cls.body = BD.load_body(cls.body_path)
            cls.body64 = BD.load_body(cls.body_path, torch.float64)
            cls.tm = TrainingModel(cls.manifest, seed=0)
            cls.samples = build_samples(cls.data_path, cls.body_path, cls.body, cls.tm.bps.basis,
                                        log=lambda text: None)
        return cls


def tearDownModule():
    if _Fixture.tmp is not None:
        _Fixture.tmp.cleanup()


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Frames(unittest.TestCase):
    def setUp(self):
        self.g = torch.Generator().manual_seed(3)
        self.fx = _Fixture.get()

    def random_frame(self, n):
        root = random_rotations(self.g, n)
        return FR.frame_from_start(root, torch.randn(n, 3, generator=self.g, dtype=torch.float64),
                                   torch.randn(n, 3, generator=self.g, dtype=torch.float64)), root

    def test_round_trip(self):
        f, _ = self.random_frame(5)
        x = torch.randn(5, 3, generator=self.g, dtype=torch.float64)
        R = random_rotations(self.g, 5)
        pose = random_rotations(self.g, 5, 55)
        J0 = torch.randn(5, 3, generator=self.g, dtype=torch.float64)
        torch.testing.assert_close(FR.points_from_frame(f, FR.points_to_frame(f, x)), x)
        torch.testing.assert_close(FR.rotations_from_frame(f, FR.rotations_to_frame(f, R)), R)
        torch.testing.assert_close(FR.pose_from_frame(f, FR.pose_to_frame(f, pose)), pose)
        torch.testing.assert_close(FR.transl_from_frame(f, FR.transl_to_frame(f, x, J0), J0), x)
        torch.testing.assert_close(FR.object_from_frame(f, *FR.object_to_frame(f, R, x))[1], x)
        torch.testing.assert_close(FR.Frame.unpack(f.packed()).origin, f.origin)
        Y = FR.yaw_matrix(f)
        torch.testing.assert_close(Y @ Y.transpose(-1, -2), torch.eye(3, dtype=torch.float64).expand(5, 3, 3))
        self.assertTrue(bool(torch.all(torch.linalg.det(Y) > 0)))

    def test_start_state_is_canonical(self):
        """The start pelvis lands on the y axis and the start facing on +z (MODEL-SPEC 1)."""
        b = self.fx.body64
        betas = torch.randn(4, 10, generator=self.g, dtype=torch.float64)
        J0 = BD.rest_joints(b, betas)[:, 0]
        root = random_rotations(self.g, 4)
        t = torch.randn(4, 3, generator=self.g, dtype=torch.float64)
        f = FR.frame_from_start(root, J0, t)
        pelvis = FR.transl_to_frame(f, t, J0) + J0
        torch.testing.assert_close(pelvis[:, [0, 2]], torch.zeros(4, 2, dtype=torch.float64))
        torch.testing.assert_close(pelvis[:, 1], (J0 + t)[:, 1])
        facing = FR.rotations_to_frame(f, root)[:, :, 2]
        torch.testing.assert_close(facing[:, 0], torch.zeros(4, dtype=torch.float64))
        self.assertTrue(bool(torch.all(facing[:, 2] > 0)))
        # A vertical facing keeps the yaw at 0, as the engine does.
        up = torch.tensor([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=torch.float64)[None]
        flat = FR.frame_from_start(up, J0[:1], t[:1])
        self.assertEqual((float(flat.c), float(flat.s)), (1.0, 0.0))

    def test_body_transforms_rigidly(self):
        """FK/LBS of (pose, transl) mapped to a frame = the world joints and vertices mapped."""
        b = self.fx.body64
        betas = torch.randn(3, 10, generator=self.g, dtype=torch.float64)
        pose = random_rotations(self.g, 3, 55)
        t = torch.randn(3, 3, generator=self.g, dtype=torch.float64)
        f, _ = self.random_frame(3)
        J0 = BD.rest_joints(b, betas)[:, 0]
        P, G, _ = BD.forward_kinematics(b, betas, pose, t)
        Pc, Gc, _ = BD.forward_kinematics(b, betas, FR.pose_to_frame(f, pose), FR.transl_to_frame(f, t, J0))
        torch.testing.assert_close(Pc, FR.points_to_frame(f.expand(55), P))
        torch.testing.assert_close(Gc, FR.rotations_to_frame(f.expand(55), G))
        ids = torch.arange(0, b.vertex_count, 7)
        V = BD.vertex_positions(b, betas, pose, t, ids)
        Vc = BD.vertex_positions(b, betas, FR.pose_to_frame(f, pose), FR.transl_to_frame(f, t, J0), ids)
        torch.testing.assert_close(Vc, FR.points_to_frame(f.expand(len(ids)), V))

    def test_known_yaw(self):
        """A frame worked by hand: a root turned by theta about +y after a pitch alpha faces
        (sin theta, 0, cos theta), so Y = R_y(-theta) and Y R = R_x(alpha); pitched past the
        vertical it faces backwards (yaw theta + pi). o is the posed pelvis with y = 0."""
        def ry(a):
            c, s = np.cos(a), np.sin(a)
            return torch.tensor([[c, 0, s], [0, 1, 0], [-s, 0, c]], dtype=torch.float64)

        def rx(a):
            c, s = np.cos(a), np.sin(a)
            return torch.tensor([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=torch.float64)

        theta, alpha = 2.5, 0.4
        root = torch.stack([ry(theta) @ rx(alpha), ry(theta) @ rx(np.pi - alpha)])
        J0 = torch.tensor([[0.01, 0.9, -0.02]] * 2, dtype=torch.float64)
        t = torch.tensor([[1.0, 0.05, -2.0]] * 2, dtype=torch.float64)
        f = FR.frame_from_start(root, J0, t)
        torch.testing.assert_close(f.c, torch.tensor([np.cos(theta), -np.cos(theta)], dtype=torch.float64))
        torch.testing.assert_close(f.s, torch.tensor([np.sin(theta), -np.sin(theta)], dtype=torch.float64))
        torch.testing.assert_close(f.origin, torch.tensor([[1.01, 0, -2.02]] * 2, dtype=torch.float64))
        torch.testing.assert_close(FR.yaw_matrix(f), torch.stack([ry(-theta), ry(-theta - np.pi)]))
        torch.testing.assert_close(FR.rotations_to_frame(f, root)[0], rx(alpha))
        torch.testing.assert_close(FR.rotations_to_frame(f, root)[1], ry(-np.pi) @ rx(np.pi - alpha))
        # A point at offset d (in the turned body's axes) from o lands at d.
        d = torch.tensor([0.3, 1.2, 0.7], dtype=torch.float64)
        torch.testing.assert_close(FR.points_to_frame(f[:1], f.origin[:1] + ry(theta) @ d), d[None])
        torch.testing.assert_close(FR.directions_to_frame(f[:1], (ry(theta) @ d)[None]), d[None])
        # transl: the pelvis J0 + t lands on the y axis, t' = (0, J0_y + t_y, 0) - J0.
        torch.testing.assert_close(FR.transl_to_frame(f, t, J0), torch.tensor([[-0.01, 0.05, 0.02]] * 2, dtype=torch.float64))

    def test_torch_rig_matches_the_numpy_rig(self):
        """body.py's batched FK and LBS against the procedural generator's per-joint numpy rig:
        two implementations of the engine's rig."""
        if self.fx.body64.posedirs is not None:
            self.skipTest("the numpy rig has no pose correctives")
        b = self.fx.body64
        arrays = BodyArrays(self.fx.body_path)
        betas = torch.randn(3, 10, generator=self.g, dtype=torch.float64)
        pose = random_rotations(self.g, 3, 55)
        t = torch.randn(3, 3, generator=self.g, dtype=torch.float64)
        P, G, _ = BD.forward_kinematics(b, betas, pose, t)
        V = BD.vertex_positions(b, betas, pose, t)
        for k in range(3):
            rig = PosedBody(arrays, betas[k].numpy())
            P_np, G_np = rig.skeleton.fk(pose[k:k + 1].numpy(), t[k:k + 1].numpy())
            np.testing.assert_allclose(P[k].numpy(), P_np[0], atol=1e-10)
            np.testing.assert_allclose(G[k].numpy(), G_np[0], atol=1e-10)
            np.testing.assert_allclose(V[k].numpy(), rig.vertices(pose[k:k + 1].numpy(), t[k:k + 1].numpy())[0], atol=1e-10)


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class PostProcess(unittest.TestCase):
    def test_gradients_stay_finite(self):
        """Training differentiates through toho_ref's post-processing; keyframes equal to the
        prediction (a zero-angle slerp) must not give NaN gradients."""
        g = torch.Generator().manual_seed(5)
        B, T, J = 2, 64, 55
        t1, tT = torch.randn(B, 3, generator=g), torch.randn(B, 3, generator=g)
        th = M.matrix_to_rot6d(M.rot6d_to_matrix(torch.randn(B, J, 6, generator=g))).reshape(B, -1)
        same = torch.cat([th[:, None].expand(B, T, -1), torch.zeros(B, T, 3)], -1).requires_grad_()
        R, _ = M.postprocess(same, th, th, t1, tT, torch.linspace(0, 1, T).expand(B, T).contiguous(), J, 5 / 63)
        R.sum().backward()
        self.assertTrue(bool(torch.all(torch.isfinite(same.grad))))
        y = torch.randn(B, T, 6 * J + 11, generator=g, requires_grad=True)
        R, t = M.postprocess(y, th, th, t1, tT, torch.rand(B, T, generator=g), J, 5 / 63)
        (R.sum() + t.sum()).backward()
        self.assertTrue(bool(torch.all(torch.isfinite(y.grad))))


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Samples(unittest.TestCase):
    def setUp(self):
        self.fx = _Fixture.get()
        self.s = self.fx.samples

    def test_windows(self):
        w = sequence_windows(127, 63)
        starts = sorted(int(idx[0]) for idx, _ in w)
        self.assertEqual(starts, [0, 16, 32, 48, 63])  # the approach is the first stride window
        for idx, tau in w:
            self.assertEqual(len(idx), 64)
            self.assertEqual((float(tau[0]), float(tau[-1])), (0.0, 1.0))
        long = sequence_windows(200, 40)  # approach too short, manipulation resampled
        self.assertEqual(int(long[0][0][0]), 40)
        self.assertEqual(int(long[0][0][-1]), 199)

    def test_shapes_and_consistency(self):
        s, m = self.s, self.fx.manifest
        S = s["sequences"]
        self.assertEqual(s["goal_net"]["bps"].shape, (2 * S, m["bps"]["points"]))
        self.assertEqual(s["goal_net"]["rh2obj"].shape, (2 * S, 99, 3))
        self.assertEqual(s["goal_net"]["onehot"].shape, (2 * S, len(m.goal_tasks)))
        self.assertEqual(s["object_sampler"]["cond"].shape[1] + m["object_sampler"]["latent_dim"], m.sizes().in_os)
        # The object sampler's target reassembles the final pose as the engine does.
        os_ = s["object_sampler"]
        x = torch.cat([torch.zeros(S, m["object_sampler"]["latent_dim"]), os_["cond"]], -1)
        t_final, R_final = M.assemble_object(x, os_["t_off"], os_["r_off"])
        last = S  # the task goal samples follow the touch samples
        torch.testing.assert_close(t_final, s["goal_net"]["t_o"][last:], atol=1e-5, rtol=0)
        # Keyframes are the windows' first and last target frames.
        ids = torch.arange(len(s["inbetween"]["seq"]))
        tgt = inbetween_targets(s, ids)
        w = s["inbetween"]
        torch.testing.assert_close(tgt["t"][:, 0], w["t_1"], atol=1e-5, rtol=0)
        torch.testing.assert_close(tgt["t"][:, -1], w["t_T"], atol=1e-5, rtol=0)
        torch.testing.assert_close(M.matrix_to_rot6d(tgt["R"][:, 0]).reshape(len(ids), -1), w["theta_1"],
                                   atol=1e-5, rtol=0)
        # Segment frame: the first pelvis at the origin of the ground plane.
        pelvis = tgt["t"][:, 0] + s["pelvis"][w["seq"]]
        torch.testing.assert_close(pelvis[:, [0, 2]], torch.zeros(len(ids), 2), atol=1e-5, rtol=0)
        # Target markers = LBS of the target frames (rigid transform of the world markers).
        B = 3
        markers = BD.marker_positions(self.fx.body, s["betas"][w["seq"][:B]].repeat_interleave(64, 0),
                                      tgt["R"][:B].reshape(-1, 55, 3, 3), tgt["t"][:B].reshape(-1, 3))
        torch.testing.assert_close(markers.reshape(B, 64, -1, 3), tgt["markers"][:B], atol=1e-4, rtol=0)

    def test_cache(self):
        again = build_samples(self.fx.data_path, self.fx.body_path, self.fx.body, self.fx.tm.bps.basis,
                              log=lambda text: None)
        self.assertEqual(again["key"], self.s["key"])
        torch.testing.assert_close(again["goal_net"]["bps"], self.s["goal_net"]["bps"])


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Objectives(unittest.TestCase):
    def setUp(self):
        self.fx = _Fixture.get()

    def check_decreases(self, objective, steps=25, lr=3e-3):
        torch.manual_seed(0)
        ids = torch.arange(len(objective.data["seq"]))
        measure = lambda: objective.loss(ids, progress=1.0, stochastic=False)[0].item()
        objective.trainable.train()
        with torch.no_grad():
            before = measure()
        opt = torch.optim.Adam(objective.trainable.parameters(), lr=lr)
        for _ in range(steps):
            loss, parts = objective.loss(ids, progress=1.0)
            opt.zero_grad()
            loss.backward()
            opt.step()
            self.assertTrue(all(np.isfinite(v) for v in parts.values()), parts)
        with torch.no_grad():
            after = measure()
        self.assertLess(after, 0.8 * before, objective.name)

    def test_object_sampler(self):
        tm = TrainingModel(self.fx.manifest, seed=1)
        self.check_decreases(ObjectSamplerObjective(tm, self.fx.samples))

    def test_goal_net(self):
        tm = TrainingModel(self.fx.manifest, seed=1)
        self.check_decreases(GoalNetObjective(tm, self.fx.samples, self.fx.body))

    def test_inbetween(self):
        tm = TrainingModel(self.fx.manifest, seed=1)
        obj = InbetweenObjective(tm, self.fx.samples, self.fx.body)
        obj.set_norm(torch.arange(len(obj.data["seq"])))
        self.assertIn("contact", obj.loss(torch.arange(2), 1.0)[1])  # tiny has the contact head
        self.check_decreases(obj, steps=15)


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class TrainAndExport(unittest.TestCase):
    def test_cli_writes_a_model_that_loads(self):
        fx = _Fixture.get()
        from toho_train import train
        from toho_train.export import check_model
        out = os.path.join(fx.tmp.name, "model.safetensors")
        with contextlib.redirect_stdout(io.StringIO()) as log:
            train.main(["--data", fx.data_path, "--body", fx.body_path, "--preset", "tiny", "--out", out,
                        "--minutes", "5", "--steps", "3", "--threads", "1", "--seed", "2", "--provenance", "unit test"])
        self.assertIn("held-out", log.getvalue())
        model = M.Model.load(out)
        self.assertIn("toho_train.toy_data seed 0", model.manifest["provenance"])
        self.assertIn("unit test", model.manifest["provenance"])
        self.assertIn("6 sequences", model.manifest["provenance"])
        self.assertTrue(check_model(out).startswith("OK"))
        with open(out + ".train.json") as f:
            summary = json.load(f)
        self.assertEqual(sorted(summary["networks"]), ["goal_net", "inbetween", "object_sampler"])
        self.assertEqual(summary["networks"]["inbetween"]["steps"], 3)
        from toho_ref.safetensors_io import read_safetensors
        _, _, raw = read_safetensors(out)
        self.assertEqual({v[0] for v in raw.values()}, {"F16"})

    def test_split(self):
        from toho_train.train import parse_split
        self.assertEqual(parse_split("1,1,2"), {"object_sampler": 0.25, "goal_net": 0.25, "inbetween": 0.5})
        self.assertEqual(parse_split("inbetween=2,object=1,goal=1")["inbetween"], 0.5)
        with self.assertRaises(ValueError):
            parse_split("1,1")


if __name__ == "__main__":
    unittest.main()
