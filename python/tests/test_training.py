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
    from toho_train import inbetweener as IB
    from toho_train.inbetweener import InbetweenObjective
    from toho_train.object_sampler import ObjectSamplerObjective
    from toho_train.procedural.rig import BodyArrays, PosedBody
    from toho_train import samples as SM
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
        """The start pelvis lands on the y axis and the start facing on +z (docs/MODEL.md, "Conventions")."""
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
        self.assertEqual([SM.window_frames(f) for f in (20, 30, 60)], [64, 95, 190])
        self.assertEqual([SM.window_stride(f) for f in (20, 30, 60)], [16, 24, 47])
        w = sequence_windows(127, 63, 20)  # the 20 fps procedural sequence: the paper's windows
        self.assertEqual(sorted(w), [(0, 63), (16, 79), (32, 95), (48, 111), (63, 126)])  # approach = first
        # 60 fps, 379 frames, touch 189: both segments and five 190-frame windows, one a duplicate.
        w = sequence_windows(379, 189, 60)
        self.assertEqual(w[:2], [(0, 189), (189, 378)])
        self.assertEqual(sorted(w[2:]), [(47, 236), (94, 283), (141, 330), (188, 377)])
        # Shorter than a paper window: the two segments only, of any length.
        self.assertEqual(sequence_windows(150, 40, 60), [(0, 40), (40, 149)])
        self.assertEqual(sequence_windows(30, 10, 30), [(0, 10), (10, 29)])

    def test_windows_of_the_data_set(self):
        """The toy set is 30 fps, 127 frames, touch 63: the two segments and two 95-frame windows."""
        w, s = self.s["inbetween"], self.s
        self.assertEqual(s["fps"], 30.0)
        self.assertEqual(len(w["seq"]), 4 * s["sequences"])
        lengths = sorted(set((w["last"] - w["first"]).tolist()))
        self.assertEqual(lengths, [63, 94])
        self.assertNotIn("tau", w)  # tau is drawn per step, not stored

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
        # Keyframes are the windows' targets at tau 0 and 1, at any tau in between.
        ids = torch.arange(len(s["inbetween"]["seq"]))
        tau = IB.draw_tau(len(ids), 64, torch.Generator().manual_seed(1))
        tgt = inbetween_targets(s, ids, tau)
        w = s["inbetween"]
        torch.testing.assert_close(tgt["t"][:, 0], w["t_1"], atol=1e-5, rtol=0)
        torch.testing.assert_close(tgt["t"][:, -1], w["t_T"], atol=1e-5, rtol=0)
        torch.testing.assert_close(M.matrix_to_rot6d(tgt["R"][:, 0]).reshape(len(ids), -1), w["theta_1"],
                                   atol=1e-5, rtol=0)
        torch.testing.assert_close(M.matrix_to_rot6d(tgt["R"][:, -1]).reshape(len(ids), -1), w["theta_T"],
                                   atol=1e-5, rtol=0)
        # Segment frame: the first pelvis at the origin of the ground plane.
        pelvis = tgt["t"][:, 0] + s["pelvis"][w["seq"]]
        torch.testing.assert_close(pelvis[:, [0, 2]], torch.zeros(len(ids), 2), atol=1e-5, rtol=0)
        # Target markers = LBS of the target frames (rigid transform of the world markers), at
        # whole frames (tau k / (last - first)).
        B = 3
        L = (w["last"][:B] - w["first"][:B]).float()[:, None]
        whole = (torch.round(torch.linspace(0, 1, 64)[None] * L) / L).float()
        tgt = inbetween_targets(s, torch.arange(B), whole)
        markers = BD.marker_positions(self.fx.body, s["betas"][w["seq"][:B]].repeat_interleave(64, 0),
                                      tgt["R"].reshape(-1, 55, 3, 3), tgt["t"].reshape(-1, 3))
        torch.testing.assert_close(markers.reshape(B, 64, -1, 3), tgt["markers"], atol=1e-4, rtol=0)

    def test_targets_interpolate(self):
        """At tau k / (last - first) the targets are frame first + k of the tables (in the segment
        frame); half-way between two frames they are the mean of the two (lerp), between them."""
        s, w = self.s, self.s["inbetween"]
        ids = torch.tensor([0, 1, len(w["seq"]) - 1])
        L = (w["last"][ids] - w["first"][ids])[:, None]
        k = torch.stack([torch.arange(0, 60, 3)] * len(ids)).clamp(max=L - 1)
        at = lambda frac: inbetween_targets(s, ids, ((k + frac) / L.double()).float())
        whole, next_, half = at(0.0), at(1.0), at(0.5)
        frames = w["first"][ids][:, None] + k
        seg = FR.Frame.unpack(w["frame"][ids])
        direct_t = FR.transl_to_frame(seg.expand(k.shape[1]), s["frames"]["trans"][frames],
                                      s["pelvis"][w["seq"][ids]][:, None, :])
        torch.testing.assert_close(whole["t"], direct_t, atol=1e-6, rtol=0)
        torch.testing.assert_close(whole["contacts"], s["frames"]["contacts"][frames])
        R = SM.frame_rotations(s)[frames]
        torch.testing.assert_close(whole["R"][:, :, 1:], R[:, :, 1:])
        for key in ("R", "t", "markers", "contacts"):
            torch.testing.assert_close(half[key], 0.5 * (whole[key] + next_[key]), atol=1e-5, rtol=0)
            lo, hi = torch.minimum(whole[key], next_[key]), torch.maximum(whole[key], next_[key])
            self.assertTrue(bool(torch.all((half[key] >= lo - 1e-6) & (half[key] <= hi + 1e-6))), key)
        # i0, i1, w: float32 tau k / n lands on frame k exactly; tau 1 on the last frame.
        i0, i1, frac = SM.frame_positions(s, ids, torch.cat([(k / L.double()).float(), torch.ones(3, 1)], 1))
        torch.testing.assert_close(i0[:, :-1], frames)
        self.assertTrue(bool(torch.all(frac == 0)))
        torch.testing.assert_close(i0[:, -1], w["last"][ids])
        torch.testing.assert_close(i1[:, -1], w["last"][ids])

    def test_other_frame_rates(self):
        """A 60 fps set whose sequences are shorter than a 190-frame window: the two segments per
        sequence, the keyframes at their ends."""
        fx = self.fx
        path = os.path.join(fx.tmp.name, "data60.npz")
        d = toy_data.make_toy_sequences(fx.body_path, fx.manifest.tasks, sequences=3, objects=1, seed=4)
        d["fps"] = np.asarray(60.0)
        np.savez(path, **d)
        s = build_samples(path, fx.body_path, fx.body, fx.tm.bps.basis, cache=False, log=lambda text: None)
        w = s["inbetween"]
        self.assertEqual(len(w["seq"]), 6)
        self.assertEqual(sorted(set((w["last"] - w["first"]).tolist())), [63])
        tgt = inbetween_targets(s, torch.arange(6), IB.held_out_tau(6))
        torch.testing.assert_close(tgt["t"][:, -1], w["t_T"], atol=1e-5, rtol=0)

    def test_cache(self):
        again = build_samples(self.fx.data_path, self.fx.body_path, self.fx.body, self.fx.tm.bps.basis,
                              log=lambda text: None)
        self.assertEqual(again["key"], self.s["key"])
        torch.testing.assert_close(again["goal_net"]["bps"], self.s["goal_net"]["bps"])
        torch.testing.assert_close(again["inbetween"]["last"], self.s["inbetween"]["last"])
        self.assertEqual(again["frames"]["markers"].dtype, torch.float32)


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class TauDraws(unittest.TestCase):
    GRID = torch.arange(64, dtype=torch.float64) / 63

    def off_grid(self, tau):
        """Share of the interior tau more than 1e-4 from every i/63."""
        d = (tau[:, 1:-1, None].double() - self.GRID).abs().min(-1).values
        return float((d > 1e-4).double().mean())

    def check(self, tau, rows, T=64):
        self.assertEqual(tau.shape, (rows, T))
        self.assertEqual(tau.dtype, torch.float32)
        self.assertTrue(bool(torch.all(tau[:, 0] == 0)) and bool(torch.all(tau[:, -1] == 1)))
        self.assertTrue(bool(torch.all(tau.diff(dim=1) >= 0)))
        self.assertTrue(bool(torch.all((tau >= 0) & (tau <= 1))))

    def test_draws(self):
        g = torch.Generator().manual_seed(0)
        tau = IB.draw_tau(400, 64, g)
        self.check(tau, 400)
        self.assertGreater(self.off_grid(tau), 0.9)
        self.assertGreater(len(torch.unique(tau)), 10000)  # not one grid
        # Every kind alone, and at another T.
        for kind in IB.TAU_MIX:
            part = IB.draw_tau(50, 64, g, {kind: 1.0})
            self.check(part, 50)
            self.assertGreater(self.off_grid(part), 0.5, kind)
        self.check(IB.draw_tau(5, 7, g), 5, 7)
        # Reproducible from the seed, fresh from one step to the next.
        a = IB.draw_tau(8, 64, torch.Generator().manual_seed(3))
        b = IB.draw_tau(8, 64, torch.Generator().manual_seed(3))
        torch.testing.assert_close(a, b, atol=0, rtol=0)
        self.assertFalse(torch.equal(IB.draw_tau(8, 64, g), IB.draw_tau(8, 64, g)))

    def test_held_out(self):
        tau = IB.held_out_tau(100)
        self.check(tau, 100)
        self.assertGreater(self.off_grid(tau), 0.95)
        torch.testing.assert_close(tau, IB.held_out_tau(100), atol=0, rtol=0)
        torch.testing.assert_close(tau[:40], IB.held_out_tau(40), atol=0, rtol=0)  # row k: window k

    def test_schedules(self):
        """The engine's schedules (runtime/pipeline/tau_schedule.cpp)."""
        np.testing.assert_allclose(IB.tau_dense_start(5, 2.0), np.array([0, 1, 3, 7, 15]) / 15.0)
        np.testing.assert_allclose(IB.tau_dense_end(5, 2.0), 1 - np.array([15, 7, 3, 1, 0]) / 15.0)
        np.testing.assert_allclose(IB.tau_speed_curve(np.array([0, 0.5, 1.0]), np.array([2.0, 2, 2]), 11),
                                   np.linspace(0, 1, 11), atol=1e-12)
        # Speed 1 up to tau 1/2 and 3 after: 3/4 of the time for the first half.
        np.testing.assert_allclose(IB.tau_speed_curve(np.array([0, 0.5, 0.5 + 1e-9, 1.0]),
                                                      np.array([1.0, 1, 3, 3]), 5), [0, 1 / 6, 1 / 3, 0.5, 1],
                                   atol=1e-6)
        # A linear speed ramp against numeric integration.
        knots, speeds = np.array([0, 0.3, 0.7, 1.0]), np.array([0.5, 2.0, 1.0, 3.0])
        u = np.linspace(0, 1, 200001)
        inv = 1 / np.interp(u, knots, speeds)
        time = np.concatenate([[0], np.cumsum(0.5 * (inv[1:] + inv[:-1]) * np.diff(u))])
        np.testing.assert_allclose(IB.tau_speed_curve(knots, speeds, 50), np.interp(np.linspace(0, 1, 50), time / time[-1], u),
                                   atol=1e-8)
        g = np.random.default_rng(0)
        self.assertEqual(list(IB.fit_length(np.linspace(0, 1, 200), 64, g)[[0, -1]]), [0.0, 1.0])
        self.assertEqual(len(IB.fit_length(np.linspace(0, 1, 10), 64, g)), 64)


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
        """Fresh tau every step, the held-out loss on the fixed off-grid tau: it still falls."""
        tm = TrainingModel(self.fx.manifest, seed=1)
        obj = InbetweenObjective(tm, self.fx.samples, self.fx.body)
        obj.set_norm(torch.arange(len(obj.data["seq"])))
        parts = obj.loss(torch.arange(2), 1.0)[1]
        self.assertIn("contact", parts)  # tiny has the contact head
        self.assertIn("floor", parts)
        self.assertNotIn("accel", parts)  # weight 0: not computed
        self.check_decreases(obj, steps=15)

    def test_inbetween_floor_and_accel(self):
        tm = TrainingModel(self.fx.manifest, seed=1)
        obj = InbetweenObjective(tm, self.fx.samples, self.fx.body, {"accel": 0.01}, seed=5)
        obj.set_norm(torch.arange(len(obj.data["seq"])))
        ids = torch.arange(4)
        loss, parts = obj.loss(ids, 1.0)
        self.assertTrue(np.isfinite(parts["accel"]) and parts["accel"] > 0)
        loss.backward()
        grads = [p.grad for p in obj.trainable.parameters() if p.grad is not None]
        self.assertTrue(grads and all(bool(torch.all(torch.isfinite(g))) for g in grads))
        # Held out: the same figures twice (fixed tau and stencils).
        with torch.no_grad():
            a, b = obj.loss(ids, 1.0, stochastic=False)[1], obj.loss(ids, 1.0, stochastic=False)[1]
        self.assertEqual(a, b)
        # The floor term: the feet lowered 10 cm below the ground cost about 10 cm each.
        with torch.no_grad():
            tm.inbetween.inr.out.bias_shared[6 * 55 + 1] -= 10.0
            low = obj.loss(ids, 1.0, stochastic=False)[1]
        self.assertGreater(low["floor"], 1.0)
        # The smoothness figures: the ground truth's acceleration is the data's.
        smooth = obj.smoothness(ids, fps=30.0)
        self.assertEqual(smooth["windows"], 4)
        self.assertTrue(0 < smooth["accel_gt"] < 50 and smooth["pelvis_step_max_gt"] < 0.2, smooth)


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
        self.assertIn("accel_gt", summary["networks"]["inbetween"]["exported_smoothness"])
        self.assertEqual(summary["tau_mix"], dict(IB.TAU_MIX))
        from toho_ref.safetensors_io import read_safetensors
        _, _, raw = read_safetensors(out)
        self.assertEqual({v[0] for v in raw.values()}, {"F16"})

    def test_warm_start_goes_on_from_the_file(self):
        """--init-inbetween: 0 steps export the file's inbetweener as it was; a file whose
        inbetween section differs is refused by name."""
        fx = _Fixture.get()
        from toho_train import train
        first = os.path.join(fx.tmp.name, "first.safetensors")
        again = os.path.join(fx.tmp.name, "again.safetensors")
        common = ["--data", fx.data_path, "--body", fx.body_path, "--preset", "tiny", "--threads", "1",
                  "--minutes", "5", "--dtype", "F32"]
        with contextlib.redirect_stdout(io.StringIO()):
            train.main(common + ["--out", first, "--steps", "3", "--split", "0,0,1"])
            train.main(common + ["--out", again, "--steps", "0", "--split", "0,0,1", "--init-inbetween", first,
                                 "--lr", "inbetween=1e-4", "--warmup-steps", "10"])
        a, b = M.Model.load(first).inbetween.state_dict(), M.Model.load(again).inbetween.state_dict()
        self.assertEqual(sorted(a), sorted(b))
        for name in a:
            self.assertTrue(torch.equal(a[name], b[name]), name)
        with open(again + ".train.json") as f:
            summary = json.load(f)
        self.assertEqual(summary["learning_rates"]["inbetween"], 1e-4)
        self.assertTrue(summary["init_inbetween"].endswith("first.safetensors"))
        with self.assertRaisesRegex(ValueError, "--init-inbetween .*inbetween section"):
            with contextlib.redirect_stdout(io.StringIO()):
                train.main(common + ["--out", again, "--steps", "0", "--split", "0,0,1", "--init-inbetween", first,
                                     "--time-frequencies", "3"])

    def test_learning_rates(self):
        from toho_train.train import parse_learning_rates
        self.assertEqual(parse_learning_rates("inbetween=2e-4, goal=1e-3"), {"inbetween": 2e-4, "goal_net": 1e-3})
        for bad in ("inbetween", "nets=1e-3", "inbetween=0", "inbetween=-1", "inbetween=inf"):
            with self.assertRaises(ValueError, msg=bad):
                parse_learning_rates(bad)

    def test_split(self):
        from toho_train.train import parse_split
        self.assertEqual(parse_split("1,1,2"), {"object_sampler": 0.25, "goal_net": 0.25, "inbetween": 0.5})
        self.assertEqual(parse_split("inbetween=2,object=1,goal=1")["inbetween"], 0.5)
        with self.assertRaises(ValueError):
            parse_split("1,1")

    def test_tau_mix(self):
        from toho_train.train import parse_tau_mix
        self.assertIsNone(parse_tau_mix(""))
        self.assertEqual(parse_tau_mix("uniform=1, native=0.5"), {"uniform": 1.0, "native": 0.5})
        for bad in ("grids=1", "uniform", "uniform=-1", "uniform=0"):
            with self.assertRaises(ValueError, msg=bad):
                parse_tau_mix(bad)


if __name__ == "__main__":
    unittest.main()
