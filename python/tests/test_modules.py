import math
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
    from toho_ref import training as TR
    from toho_ref.safetensors_io import read_safetensors, write_safetensors


def random_rotations(g, *shape):
    return M.rot6d_to_matrix(torch.randn(*shape, 6, generator=g, dtype=torch.float64))


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Schema(unittest.TestCase):
    def test_state_dict_names_are_the_schema(self):
        for name in ("tiny", "demo", "paper"):
            m = mf.preset(name)
            model = M.Model(m)
            got = {k: tuple(v.shape) for k, v in model.state_dict().items()}
            self.assertEqual(got, mf.expected_tensors(m), name)

    def test_init_model(self):
        m = mf.preset("tiny")
        a, b, c = M.init_model(m, 3).tensors(), M.init_model(m, 3).tensors(), M.init_model(m, 4).tensors()
        mf.validate_tensors(m, a)
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])
        self.assertFalse(np.array_equal(a["goal_net.rb1.fc1.weight"], c["goal_net.rb1.fc1.weight"]))
        np.testing.assert_array_equal(a["goal_net.norm.mean"], 0)
        np.testing.assert_array_equal(a["inbetween.norm.std"], 1)
        np.testing.assert_array_equal(a["inbetween.hyper.res2.alpha"], np.float32(0.1))
        radius = np.linalg.norm(a["bps.basis"], axis=1)
        self.assertLessEqual(radius.max(), 0.15 + 1e-6)
        self.assertGreater(radius.max(), 0.12)
        for name, (fan_out, fan_in) in [("goal_net.rb2.fc1", (16, 100)), ("inbetween.hyper.connector", (1237, 16))]:
            w = a[name + ".weight"]
            self.assertEqual(w.shape, (fan_out, fan_in))
            self.assertLessEqual(np.abs(w).max(), 1 / math.sqrt(fan_in))
            self.assertGreater(np.abs(w).max(), 0.9 / math.sqrt(fan_in))
            self.assertLessEqual(np.abs(a[name + ".bias"]).max(), 1 / math.sqrt(fan_in))
        w = a["inbetween.inr.out.weight_shared"]
        self.assertLessEqual(np.abs(w).max(), 1 / 5)

    def test_save_load(self):
        m = mf.preset("tiny")
        model = M.init_model(m, 1)
        with tempfile.TemporaryDirectory() as d:
            for dtype in ("F32", "F16", "BF16"):
                path = os.path.join(d, f"{dtype}.safetensors")
                model.save(path, dtype=dtype)
                _, meta, raw = read_safetensors(path)
                self.assertEqual(mf.Manifest.from_json(meta["toho"]).to_dict(), m.to_dict())
                self.assertEqual({v[0] for v in raw.values()}, {dtype})
                back = M.Model.load(path).tensors()
                tol = {"F32": 0, "F16": 1e-3, "BF16": 8e-3}[dtype]
                for k, v in model.tensors().items():
                    np.testing.assert_allclose(back[k], v, atol=tol, rtol=0, err_msg=k)

    def test_load_rejects(self):
        m = mf.preset("tiny")
        tensors = M.init_model(m, 1).tensors()
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "x.safetensors")
            cases = [
                ({}, "toho"),
                ({"toho": "{"}, "JSON"),
                ({"toho": m.to_json().replace('"goal_tasks":["touch","lift","pass"]', '"goal_tasks":["lift","pass"]')},
                 "goal_tasks"),
                ({"toho": mf.preset("demo").to_json()}, "missing tensor"),
            ]
            for meta, word in cases:
                write_safetensors(path, tensors, meta)
                with self.assertRaises(ValueError) as cm:
                    M.Model.load(path)
                self.assertIn(word, str(cm.exception))
                self.assertIn(path, str(cm.exception))
            bad = dict(tensors)
            bad["bps.basis"] = bad["bps.basis"].copy()
            bad["bps.basis"][0, 0] = np.nan
            write_safetensors(path, bad, {"toho": m.to_json()})
            with self.assertRaises(ValueError) as cm:
                M.Model.load(path)
            self.assertIn("bps.basis", str(cm.exception))


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Blocks(unittest.TestCase):
    def test_resblock_and_decoder(self):
        torch.manual_seed(0)
        dec = M.CVAEDecoder(5, 7, [("a", 2), ("b", 3)])
        dec.norm.mean.normal_()
        dec.norm.std.uniform_(0.5, 2)
        x = torch.randn(4, 5)
        lr = lambda v: torch.where(v > 0, v, 0.2 * v)  # noqa: E731
        x0 = (x - dec.norm.mean) / dec.norm.std

        def rb(block, v):
            h = block.fc2(lr(block.fc1(v)))
            s = lr(block.fc3(v)) if block.fc3 is not None else v
            return lr(h + s)

        h = rb(dec.rb3, rb(dec.rb2, torch.cat([x0, rb(dec.rb1, x0)], -1)))
        out = dec(x)
        self.assertIsNone(dec.rb3.fc3)
        self.assertEqual(sorted(out), ["a", "b"])
        torch.testing.assert_close(out["b"], dec.head_b(h))

    def test_hypernetwork(self):
        torch.manual_seed(0)
        hyper = M.HyperNetwork(6, 8, 2, 11)
        for p in hyper.parameters():
            p.data.normal_()
        x = torch.randn(3, 6)
        h = torch.relu(hyper.fc0(x))
        for i in (1, 2):
            r = getattr(hyper, f"res{i}")
            h = h + r.alpha * torch.relu(h @ r.weight.T + r.bias)
        torch.testing.assert_close(hyper(x), hyper.connector(h))

    def test_time_embedding(self):
        tau = torch.tensor([[0.0, 0.3, 1.0]], dtype=torch.float64)
        g = M.time_embedding(tau, 3)
        self.assertEqual(g.shape, (1, 3, 7))
        t = 0.3
        want = [t, math.sin(math.pi * t), math.cos(math.pi * t), math.sin(2 * math.pi * t), math.cos(2 * math.pi * t),
                math.sin(4 * math.pi * t), math.cos(4 * math.pi * t)]
        torch.testing.assert_close(g[0, 1], torch.tensor(want, dtype=torch.float64))
        torch.testing.assert_close(g[0, 0], torch.tensor([0.0, 0, 1, 0, 1, 0, 1], dtype=torch.float64))

    def test_fmm_slicing_and_shapes(self):
        m = mf.preset("tiny")
        model = M.init_model(m, 2).double()
        s = m.sizes()
        B, r = 3, m["inbetween"]["rank"]
        g = torch.Generator().manual_seed(0)
        params = torch.randn(B, s.Pc, generator=g, dtype=torch.float64)
        with torch.no_grad():
            weights = model.inbetween.synthesize(params)
        self.assertEqual([(tuple(W.shape), tuple(b.shape)) for W, b in weights],
                         [((B, o, i), (B, o)) for _, o, i in s.inr_layers])
        # By hand with numpy, slicing [A (out x r), B (r x in), db (out)] layer after layer.
        p = params.numpy()
        offset = 0
        for (name, o, i), (W, b) in zip(s.inr_layers, weights):
            layer = getattr(model.inbetween.inr, name)
            for n in range(B):
                A = p[n, offset:offset + o * r].reshape(o, r)
                Bm = p[n, offset + o * r:offset + o * r + r * i].reshape(r, i)
                db = p[n, offset + o * r + r * i:offset + o * r + r * i + o]
                Wn = layer.weight_shared.detach().numpy() * 2 / (1 + np.exp(-(A @ Bm)))
                np.testing.assert_allclose(W[n].numpy(), Wn, rtol=1e-12, atol=1e-12)
                np.testing.assert_allclose(b[n].numpy(), layer.bias_shared.detach().numpy() + db, atol=1e-12)
            offset += r * (o + i) + o
        self.assertEqual(offset, s.Pc)
        with self.assertRaises(ValueError):
            model.inbetween.synthesize(params[:, :-1])

    def test_inr_per_sample_and_per_sequence(self):
        m = mf.preset("tiny")
        model = M.init_model(m, 2).double()
        s = m.sizes()
        g = torch.Generator().manual_seed(1)
        x_h = torch.randn(3, s.in_h, generator=g, dtype=torch.float64)
        tau = torch.rand(3, 10, generator=g, dtype=torch.float64)
        weights = model.inbetween.synthesize(model.inbetween.connector_params(x_h))
        y = model.inbetween.inr.evaluate(weights, tau)
        self.assertEqual(tuple(y.shape), (3, 10, s.out_o))
        # Reversing tau reverses y; one sequence alone gives the same rows.
        torch.testing.assert_close(model.inbetween.inr.evaluate(weights, tau.flip(1)), y.flip(1))
        one = [(W[1:2], b[1:2]) for W, b in weights]
        torch.testing.assert_close(model.inbetween.inr.evaluate(one, tau[1:2, 3:4]), y[1:2, 3:4])
        # By hand for one sample.
        gam = M.time_embedding(tau[2, 5], m["inbetween"]["time_frequencies"])
        u = gam
        for k, (W, b) in enumerate(weights):
            v = W[2] @ u + b[2]
            if k < len(weights) - 1:
                u = torch.cat([torch.relu(v), gam])
        torch.testing.assert_close(v, y[2, 5])
        torch.testing.assert_close(model.inbetween(x_h, tau), y)


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Rotations(unittest.TestCase):
    def test_6d_rows_convention(self):
        g = torch.Generator().manual_seed(0)
        R = random_rotations(g, 100)
        r6 = M.matrix_to_rot6d(R)
        torch.testing.assert_close(r6[:, :3], R[:, 0, :])
        torch.testing.assert_close(r6[:, 3:], R[:, 1, :])
        torch.testing.assert_close(M.rot6d_to_matrix(r6), R)
        # Decoding any 6D gives a proper rotation whose first row is a1 / |a1|.
        x = torch.randn(100, 6, generator=g, dtype=torch.float64)
        Rx = M.rot6d_to_matrix(x)
        torch.testing.assert_close(Rx @ Rx.transpose(-1, -2), torch.eye(3, dtype=torch.float64).expand(100, 3, 3))
        torch.testing.assert_close(torch.det(Rx), torch.ones(100, dtype=torch.float64))
        torch.testing.assert_close(Rx[:, 0], x[:, :3] / x[:, :3].norm(dim=-1, keepdim=True))
        torch.testing.assert_close(M.rot6d_to_matrix(M.matrix_to_rot6d(Rx)), Rx)
        # float32 round trip.
        R32 = R.float()
        self.assertLess(float((M.rot6d_to_matrix(M.matrix_to_rot6d(R32)) - R32).abs().max()), 1e-6)

    def test_quaternions(self):
        g = torch.Generator().manual_seed(1)
        R = random_rotations(g, 200)
        # include the hard cases: identity and 180-degree turns
        R = torch.cat([R, torch.eye(3, dtype=torch.float64)[None], torch.diag(torch.tensor([1.0, -1, -1]))[None].double(),
                       torch.diag(torch.tensor([-1.0, 1, -1]))[None].double()])
        q = M.matrix_to_quaternion(R)
        self.assertTrue(bool(torch.all(q[:, 0] >= 0)))
        torch.testing.assert_close(M.quaternion_to_matrix(q), R)

    def test_slerp(self):
        g = torch.Generator().manual_seed(2)
        R0, R1 = random_rotations(g, 50), random_rotations(g, 50)
        s = torch.rand(50, generator=g, dtype=torch.float64)
        q0, q1 = M.matrix_to_quaternion(R0), M.matrix_to_quaternion(R1)
        dot = (q0 * q1).sum(-1, keepdim=True)
        q1 = torch.where(dot < 0, -q1, q1)
        om = torch.acos(dot.abs().clamp(max=1))
        qs = (torch.sin((1 - s[:, None]) * om) * q0 + torch.sin(s[:, None] * om) * q1) / torch.sin(om)
        torch.testing.assert_close(M.slerp_rotation(R0, R1, s), M.quaternion_to_matrix(qs))
        self.assertTrue(torch.equal(M.slerp_rotation(R0, R1, torch.zeros(50, dtype=torch.float64)), R0))
        torch.testing.assert_close(M.slerp_rotation(R0, R1, torch.ones(50, dtype=torch.float64)), R1)
        torch.testing.assert_close(M.slerp_rotation(R0, R0, s), R0)


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class PostProcess(unittest.TestCase):
    def setUp(self):
        self.m = mf.preset("tiny")
        self.model = M.init_model(self.m, 5)
        g = torch.Generator().manual_seed(3)
        B, J = 3, self.m.joints
        self.B, self.J = B, J
        self.theta_1 = torch.randn(B, 6 * J, generator=g)  # not normalised on purpose
        self.theta_T = torch.randn(B, 6 * J, generator=g)
        self.t_1 = torch.randn(B, 3, generator=g)
        self.t_T = torch.randn(B, 3, generator=g)
        self.tau = torch.rand(B, 40, generator=g)
        self.tau[:, 0], self.tau[:, 7], self.tau[:, 9] = 0.0, 1.0, 0.0

    def test_keyframes_exact(self):
        with torch.no_grad():
            R, t, y = self.model.inbetween_motion(self.theta_1, self.theta_T, self.t_1, self.t_T, self.tau)
        self.assertEqual(tuple(R.shape), (self.B, 40, self.J, 3, 3))
        self.assertEqual(tuple(t.shape), (self.B, 40, 3))
        R1 = M.rot6d_to_matrix(self.theta_1.reshape(self.B, self.J, 6))
        RT = M.rot6d_to_matrix(self.theta_T.reshape(self.B, self.J, 6))
        for k in (0, 9):
            self.assertTrue(torch.equal(R[:, k], R1))
            self.assertTrue(torch.equal(t[:, k], self.t_1))
        self.assertTrue(torch.equal(R[:, 7], RT))
        self.assertTrue(torch.equal(t[:, 7], self.t_T))
        with torch.no_grad():
            R64, t64, _ = self.model.double().inbetween_motion(
                self.theta_1.double(), self.theta_T.double(), self.t_1.double(), self.t_T.double(), self.tau.double())
        self.assertTrue(torch.equal(R64[:, 0], M.rot6d_to_matrix(self.theta_1.double().reshape(self.B, self.J, 6))))
        self.assertTrue(torch.equal(t64[:, 7], self.t_T.double()))

    def test_blend_definition(self):
        P6, tb = 6 * self.J, self.m.blend_tau
        g = torch.Generator().manual_seed(4)
        y = torch.randn(1, 5, self.m.sizes().out_o, generator=g, dtype=torch.float64)
        tau = torch.tensor([[0.5 * tb, 1 - 0.25 * tb, 0.5, tb, 1 - tb]], dtype=torch.float64)
        th1, thT = self.theta_1[:1].double(), self.theta_T[:1].double()
        t1, tT = self.t_1[:1].double(), self.t_T[:1].double()
        R, t = M.postprocess(y, th1, thT, t1, tT, tau, self.J, tb)
        R_hat = M.rot6d_to_matrix(y[..., :P6].reshape(1, 5, self.J, 6))
        traj = (1 - tau[..., None]) * t1[:, None] + tau[..., None] * tT[:, None] + y[..., P6:P6 + 3]
        # Outside the windows (and on their edges, s = 1): the network output.
        for k in (2, 3, 4):
            torch.testing.assert_close(R[0, k], R_hat[0, k])
            torch.testing.assert_close(t[0, k], traj[0, k])
        s = lambda x: 3 * x ** 2 - 2 * x ** 3  # noqa: E731
        s0, s1 = s(0.5), s(0.25)
        R1 = M.rot6d_to_matrix(th1.reshape(1, self.J, 6))[0]
        RT = M.rot6d_to_matrix(thT.reshape(1, self.J, 6))[0]
        torch.testing.assert_close(R[0, 0], M.slerp_rotation(R1, R_hat[0, 0], torch.tensor(s0, dtype=torch.float64)))
        torch.testing.assert_close(t[0, 0], t1[0] + s0 * (traj[0, 0] - t1[0]))
        torch.testing.assert_close(R[0, 1], M.slerp_rotation(RT, R_hat[0, 1], torch.tensor(s1, dtype=torch.float64)))
        torch.testing.assert_close(t[0, 1], tT[0] + s1 * (traj[0, 1] - tT[0]))
        # Contact logits do not change the result.
        y2 = y.clone()
        y2[..., P6 + 3:] = 100
        R2, t2 = M.postprocess(y2, th1, thT, t1, tT, tau, self.J, tb)
        self.assertTrue(torch.equal(R, R2) and torch.equal(t, t2))

    def test_tau_checked(self):
        for bad in (-0.01, 1.01, float("nan"), float("inf")):
            tau = self.tau.clone()
            tau[0, 3] = bad
            with self.assertRaises(ValueError):
                self.model.inbetween_motion(self.theta_1, self.theta_T, self.t_1, self.t_T, tau)


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Stages(unittest.TestCase):
    def test_object_sampler_assembly(self):
        m = mf.preset("tiny")
        model = M.init_model(m, 1).double()
        g = torch.Generator().manual_seed(0)
        z = torch.randn(2, 4, generator=g, dtype=torch.float64)
        onehot = torch.eye(2, dtype=torch.float64)
        betas = torch.randn(2, 10, generator=g, dtype=torch.float64)
        t0 = torch.randn(2, 3, generator=g, dtype=torch.float64)
        r0 = torch.randn(2, 6, generator=g, dtype=torch.float64)
        x = M.object_sampler_input(z, onehot, betas, t0, r0)
        self.assertEqual(x.shape[1], m.sizes().in_os)
        with torch.no_grad():
            out = model.sample_object(x)
        torch.testing.assert_close(out["t_o_final"], t0 + out["t_off"])
        torch.testing.assert_close(out["R_final"], M.rot6d_to_matrix(out["r_off"]) @ M.rot6d_to_matrix(r0))

    def test_goal_net_heads(self):
        m = mf.preset("tiny")
        model = M.init_model(m, 1)
        x = torch.randn(2, m.sizes().in_gn)
        out = model.goal(x)
        self.assertEqual({k: tuple(v.shape) for k, v in out.items()},
                         {"pose": (2, 330), "transl": (2, 3), "rh2obj": (2, 297), "head": (2, 3)})

    def test_bps(self):
        g = torch.Generator().manual_seed(0)
        p = torch.rand(30, 3, generator=g, dtype=torch.float64) - 0.5
        R = random_rotations(g, 1)[0]
        t = torch.randn(3, generator=g, dtype=torch.float64)
        basis = torch.rand(20, 3, generator=g, dtype=torch.float64) * 0.3 - 0.15
        got = M.bps_encode(p, R, basis)
        world = p @ R.T + t
        brute = torch.tensor([min(float((world[j] - (basis[k] + t)).norm()) for j in range(30)) for k in range(20)],
                             dtype=torch.float64)
        torch.testing.assert_close(got, brute)
        batched = M.bps_encode(torch.stack([p, p]), torch.stack([R, torch.eye(3, dtype=torch.float64)]), basis)
        torch.testing.assert_close(batched[0], got)
        torch.testing.assert_close(batched[1], M.bps_encode(p, torch.eye(3, dtype=torch.float64), basis))


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class BatchNormFolding(unittest.TestCase):
    def test_folded_model_equals_training_model(self):
        m = mf.preset("tiny")
        torch.manual_seed(0)
        tm = TR.TrainingModel(m, seed=1)
        # Non-trivial batch-norm statistics and affine parameters.
        with torch.no_grad():
            for module in tm.modules():
                if isinstance(module, torch.nn.BatchNorm1d) and module.affine:
                    module.weight.uniform_(0.5, 1.5)
                    module.bias.normal_(0, 0.3)
        tm.train()
        s = m.sizes()
        with torch.no_grad():
            for _ in range(5):
                tm.object_sampler(torch.randn(64, s.in_os) * 2 + 0.5)
                tm.goal_net(torch.randn(64, s.in_gn) * 0.7 - 0.2)
        tm.eval()
        exported = TR.export_state_dict(tm)
        self.assertEqual({k: v.shape for k, v in exported.items()}, mf.expected_tensors(m))
        self.assertTrue(all(v.dtype == np.float32 for v in exported.values()))
        self.assertFalse(np.allclose(exported["goal_net.norm.std"], 1))
        model = TR.export_model(tm)
        x_os = torch.randn(16, s.in_os) * 2 + 0.5
        x_gn = torch.randn(16, s.in_gn) * 0.7 - 0.2
        with torch.no_grad():
            for net, x in (("object_sampler", x_os), ("goal_net", x_gn)):
                want = getattr(tm, net)(x)
                got = getattr(model, net)(x)
                self.assertEqual(sorted(want), sorted(got))
                for k in want:
                    torch.testing.assert_close(got[k], want[k], atol=1e-5, rtol=0, msg=f"{net}.{k}")
            tau = torch.rand(2, 5)
            x_h = torch.randn(2, s.in_h)
            torch.testing.assert_close(model.inbetween(x_h, tau), tm.inbetween(x_h, tau), atol=0, rtol=0)
        # The export is a loadable file.
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "trained.safetensors")
            model.save(path)
            again = M.Model.load(path)
            with torch.no_grad():
                torch.testing.assert_close(again.goal(x_gn)["pose"], model.goal(x_gn)["pose"], atol=0, rtol=0)


if __name__ == "__main__":
    unittest.main()
