"""toho_train.quality, the motion quality gate's metrics and thresholds (docs/TRAINING.md, "Quality
gate"), on synthetic motion: a smooth walk-and-reach passes every smoothness row; the same motion
with a 64-cycle wiggle per segment, or with a jitter that vanishes on the native τ grid (what a
model trained only at τ = i/63 may do), fails them. Numpy only: no engine, body or torch."""
import unittest

try:
    from . import _paths
except ImportError:
    import _paths

if _paths.HAVE_NUMPY:
    import numpy as np
    from toho_train import quality as Q

SECONDS = 3.15


def smooth_joints(segment, tau):
    """55 joints of a synthetic person: over the approach the pelvis walks 1.5 m along +z (min-jerk),
    the limbs sway at about 1 Hz; over the manipulation the pelvis stays and the right-arm joints
    rise 30 cm. Positions [N, 55, 3]."""
    segment, tau = np.asarray(segment), np.asarray(tau, np.float64)
    s = np.where(segment == 0, tau, 1.0)
    walk = 1.5 * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
    t = np.where(segment == 0, tau, 1.0 + tau) * SECONDS
    j = np.arange(55)
    offset = np.stack([0.02 * np.cos(j), 0.02 * j % 1.6 - 0.8, 0.05 * np.sin(j)], -1)  # [55, 3]
    sway = 0.05 * np.sin(2 * np.pi * 1.0 * t[:, None] + 0.3 * j[None]) * (j[None] > 0)  # [N, 55]
    lift = np.where(segment == 1, 0.3 * (3 * tau ** 2 - 2 * tau ** 3), 0.0)[:, None] * np.isin(j, [17, 19, 21])[None]
    x = np.zeros((len(tau), 55, 3))
    x[..., 0] = offset[None, :, 0] + sway
    x[..., 1] = 0.9 + offset[None, :, 1] + lift
    x[..., 2] = walk[:, None] + offset[None, :, 2]
    return x


def schedule(T=None, tau_a=None, tau_m=None):
    """Frames of a request: (tau, segment, time) for T uniform frames per segment, or given τ."""
    if T is not None:
        tau_a = tau_m = np.linspace(0.0, 1.0, T)
    tau = np.concatenate([tau_a, tau_m[1:]])
    seg = np.array([0] * len(tau_a) + [1] * (len(tau_m) - 1))
    return tau, seg, np.where(seg == 0, tau, 1.0 + tau) * SECONDS


def motion(tau, seg, time, extra=None):
    j = smooth_joints(seg, tau)
    if extra is not None:
        j = j + extra(tau, seg)[:, None, :]
    return {"joints": j, "tau": tau, "segment": seg, "time": time}


def wiggle_64(tau, seg, amplitude=0.01):
    """64 cycles per segment along x and z (the pelvis path gets them too)."""
    w = amplitude * np.sin(2 * np.pi * 64 * tau)
    return np.stack([w, np.zeros_like(w), w], -1)


def grid_jitter(tau, seg, amplitude=0.02):
    """A jitter that is 0 at every τ = i/63: invisible to the 64-frame grid."""
    w = amplitude * np.sin(np.pi * 63 * tau)
    return np.stack([w, 0.5 * w, np.zeros_like(w)], -1)


@unittest.skipUnless(_paths.HAVE_NUMPY, "numpy not installed")
class Metrics(unittest.TestCase):
    def test_second_derivative_uneven_steps(self):
        rs = np.random.RandomState(0)
        t = np.cumsum(rs.uniform(0.01, 0.05, 40))
        x = np.stack([3.0 * t ** 2 - t + 2, -0.5 * t ** 2, 7 * t], -1)[:, None]  # [N, 1, 3]
        a = Q.second_derivative(x, t)
        np.testing.assert_allclose(a[:, 0], np.broadcast_to([6.0, -1.0, 0.0], (38, 3)), atol=1e-8)
        self.assertAlmostEqual(Q.mean_joint_acceleration(x, t), float(np.hypot(6, 1)), places=6)
        with self.assertRaises(ValueError):
            Q.second_derivative(x, t[::-1])

    def test_catmull_rom_reproduces_quadratics_and_samples(self):
        grid_tau = np.linspace(0, 1, 64)
        f = lambda u: np.stack([2 * u ** 2 - u, 1 - 3 * u ** 2, 0.5 + 0 * u], -1)
        q = np.random.RandomState(1).uniform(0, 1, 500)
        np.testing.assert_allclose(Q.catmull_rom(f(grid_tau), q), f(q), atol=1e-12)
        np.testing.assert_allclose(Q.catmull_rom(f(grid_tau), grid_tau), f(grid_tau), atol=1e-12)
        np.testing.assert_allclose(Q.catmull_rom(f(grid_tau), [0.0, 1.0]), f(np.array([0.0, 1.0])), atol=1e-12)

    def test_stratified_tau(self):
        tau = Q.stratified_tau(np.random.default_rng(3), 96)
        self.assertEqual(len(tau), 96)
        self.assertEqual((tau[0], tau[-1]), (0.0, 1.0))
        self.assertGreater(np.diff(tau).min(), 0.2 / 95 - 1e-6)
        self.assertFalse(np.allclose(tau, np.linspace(0, 1, 96)))
        np.testing.assert_array_equal(tau, tau.astype(np.float32).astype(np.float64))

    def test_path_error_and_floor(self):
        self.assertTrue(Q.path_error(1.53, 1.5)["pass"])      # 2 %
        self.assertFalse(Q.path_error(1.62, 1.5)["pass"])     # 8 %, 12 cm
        self.assertTrue(Q.path_error(0.12, 0.10)["pass"])     # 20 % but 2 cm: the floor
        self.assertFalse(Q.path_error(0.13, 0.10)["pass"])

    def test_thresholds_table(self):
        for key, t in Q.THRESHOLDS.items():
            self.assertIn(t.op, ("<=", ">="), key)
            self.assertTrue(t.what, key)
        self.assertTrue(Q.check(-0.5, "lowest_foot_cm"))
        self.assertFalse(Q.check(-1.5, "lowest_foot_cm"))
        self.assertTrue(Q.check(1.5, "accel_ratio"))
        self.assertFalse(Q.check(1.51, "accel_ratio"))
        self.assertIsNone(Q.check(None, "accel_ratio"))


@unittest.skipUnless(_paths.HAVE_NUMPY, "numpy not installed")
class Smoothness(unittest.TestCase):
    """The A rows on the synthetic motion at 30 and 120 fps and at a random τ."""

    def rows(self, extra):
        gate = Q.Gate()
        gt_native = motion(*schedule(T=Q.NATIVE_FRAMES))
        native = motion(*schedule(T=Q.NATIVE_FRAMES), extra)  # the model's own native-grid samples
        rng = np.random.default_rng(5)
        cases = {"30fps": schedule(T=96), "120fps": schedule(T=379),
                 "random": schedule(tau_a=Q.stratified_tau(rng, 96), tau_m=Q.stratified_tau(rng, 96))}
        for name, frames in cases.items():
            m = motion(*frames, extra)
            gt = motion(*(frames if name != "random" else schedule(T=96)))
            f = Q.smoothness(m, native, gt, gt_native)
            Q.smoothness_rows(gate, f"A.{name}", [("synthetic", f)])
            Q.smoothness_rows(gate, f"A.{name}.straight", [("synthetic", f)], straight=True)
        return gate

    def test_smooth_motion_passes(self):
        gate = self.rows(None)
        self.assertTrue(gate.passed, gate.table())
        self.assertEqual(len(gate.rows), 18)
        self.assertIn("PASSED", gate.table())

    def test_64_cycle_wiggle_fails(self):
        gate = self.rows(wiggle_64)
        failed = {r.name for r in gate.failed}
        for name in ("30fps", "120fps", "random"):
            for row in ("accel_ratio", "native_excess_cm", "path_error"):
                self.assertIn(f"A.{name}.{row}", failed, gate.table())
        self.assertIn("FAILED", gate.table())

    def test_jitter_between_grid_points_fails(self):
        gate = self.rows(grid_jitter)
        failed = {r.name for r in gate.failed}
        for name in ("30fps", "120fps", "random"):
            self.assertIn(f"A.{name}.accel_ratio", failed, gate.table())
            self.assertIn(f"A.{name}.native_excess_cm", failed, gate.table())

    def test_native_deviation_of_the_smooth_motion_is_small(self):
        native = motion(*schedule(T=Q.NATIVE_FRAMES))
        m = motion(*schedule(T=379))
        dev = Q.native_grid_deviation(native["joints"], native["segment"], m["joints"], m["tau"], m["segment"])
        self.assertLess(dev.max(), 1e-3)
        # the touch frame and every grid τ are exact
        self.assertLess(dev[m["tau"] == 1.0].max(), 1e-12)


@unittest.skipUnless(_paths.HAVE_NUMPY, "numpy not installed")
class Contact(unittest.TestCase):
    def box(self, size=(0.1, 0.06, 0.04)):
        hx, hy, hz = (s / 2 for s in size)
        V = np.array([[x, y, z] for x in (-hx, hx) for y in (-hy, hy) for z in (-hz, hz)])
        # index = 4 * (x > 0) + 2 * (y > 0) + (z > 0); outward (counter-clockwise seen from outside)
        quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
        F = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
        return V, F

    def test_box_signed_distance(self):
        V, F = self.box()
        n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
        centre = V[F].mean(1)
        self.assertTrue(np.all((n * centre).sum(-1) > 0))  # outward
        p = np.array([[0, 0, 0], [0.045, 0, 0], [0.1, 0, 0], [0.06, 0.04, 0], [0, 0, -0.03]])
        sd = Q.signed_distance(p, V, F)
        np.testing.assert_allclose(sd, [-0.02, -0.005, 0.05, np.hypot(0.01, 0.01), 0.01], atol=1e-12)
        np.testing.assert_allclose(Q.penetration_depth(p, V, F), [0.02, 0.005, 0, 0, 0], atol=1e-12)
        # brute force: the distance to dense samples of the surface is never smaller
        rs = np.random.RandomState(2)
        q = rs.uniform(-0.1, 0.1, (50, 3))
        uv = rs.rand(20000, 2)
        uv[uv.sum(1) > 1] = 1 - uv[uv.sum(1) > 1]
        tri = rs.randint(len(F), size=20000)
        a, b, c = V[F[tri, 0]], V[F[tri, 1]], V[F[tri, 2]]
        pts = a + uv[:, :1] * (b - a) + uv[:, 1:] * (c - a)
        brute = np.sqrt(((q[:, None] - pts[None]) ** 2).sum(-1)).min(1)
        exact = np.abs(Q.signed_distance(q, V, F))
        self.assertTrue(np.all(exact <= brute + 1e-12))
        self.assertLess(np.max(brute - exact), 0.004)

    def test_object_frame(self):
        c, s = np.cos(0.5), np.sin(0.5)
        R = np.array([[[c, 0, s], [0, 1, 0], [-s, 0, c]]])
        t = np.array([[1.0, 0.9, 2.0]])
        local = np.array([[[0.03, 0.01, -0.02]]])
        world = local @ R[0].T + t
        np.testing.assert_allclose(Q.to_object_frame(world, R, t), local, atol=1e-12)

    def test_feet_and_object_rules(self):
        tau, seg, time = schedule(T=10)
        N = len(tau)
        markers = np.zeros((N, 14, 3))
        markers[:, 6:14, 1] = 0.01
        self.assertEqual(Q.airborne_frames(markers, seg), 0)
        markers[12:15, 6:14, 1] = 0.05      # both feet up in three manipulation frames
        markers[2:4, Q.LEFT_FOOT, 1] = 0.2  # one foot up in the approach: walking
        self.assertEqual(Q.airborne_frames(markers, seg), 3)
        markers[16, Q.LEFT_FOOT, 1] = 0.2   # one foot up while standing is not airborne
        self.assertEqual(Q.airborne_frames(markers, seg), 3)
        pts = np.random.RandomState(0).randn(50, 3) * 0.05
        R = np.broadcast_to(np.eye(3), (N, 3, 3)).copy()
        t = np.zeros((N, 3))
        self.assertEqual(Q.object_motion_before_touch(R, t, seg, pts), 0.0)
        t[9:] = 0.3  # moving from the touch frame on is fine
        self.assertEqual(Q.object_motion_before_touch(R, t, seg, pts), 0.0)
        t[5, 0] = 0.004
        self.assertAlmostEqual(Q.object_motion_before_touch(R, t, seg, pts), 0.004)
        # foot skating: a planted foot does not skate, a sliding one does
        markers = np.zeros((N, 14, 3))
        markers[:, 6:14, 1] = 0.01
        sk, tr, _ = Q.foot_skating(markers, 30.0)
        self.assertEqual((sk, tr), (0, N - 1))
        markers[:, 6, 0] = np.arange(N) * 0.01
        self.assertEqual(Q.foot_skating(markers, 30.0)[0], N - 1)

    def test_gate_rows(self):
        g = Q.Gate()
        g.add("x.pass", 0.4, "penetration_mean_cm")
        g.add("x.fail", 0.6, "penetration_mean_cm")
        g.add("x.missing", None, "penetration_mean_cm")
        g.skip("x.skip", "penetration_mean_cm", "no mesh")
        g.note("x.note", "reported only")
        g.flag("x.flag", True)
        self.assertEqual([r.status for r in g.rows], ["pass", "FAIL", "FAIL", "skip", "note", "pass"])
        self.assertEqual([r.name for r in g.failed], ["x.fail", "x.missing"])
        self.assertFalse(g.passed)
        self.assertIn("2 of 4 gated rows pass", g.table())


if __name__ == "__main__":
    unittest.main()
