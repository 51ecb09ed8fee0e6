"""python/tools/upsample_quality.py's interpolation functions (issue 21): slerp's ends and
midpoint, the hemisphere alignment, Catmull-Rom and the natural cubic spline on signals they
reproduce exactly (or nearly), shapes, interpolate_motion on a two-segment motion, each
interpolation's convergence order as the base rate rises, and the methods' names per base rate.
No engine."""
import importlib.util
import os
import unittest

try:
    from . import _paths
except ImportError:
    import _paths

TOOL = os.path.join(_paths.PYTHON_DIR, "tools", "upsample_quality.py")

if _paths.HAVE_TORCH:
    import numpy as np


def load_tool():
    spec = importlib.util.spec_from_file_location("toho_upsample_quality", TOOL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def axis_quaternion(axis, angle):
    axis = np.asarray(axis, np.float64) / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


@unittest.skipUnless(_paths.HAVE_TORCH, "python3-torch not installed")
class Interpolation(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.U = load_tool()

    def test_slerp_ends_and_midpoint(self):
        U = self.U
        q0, q1 = axis_quaternion([0, 1, 0], 0.2), axis_quaternion([0, 1, 0], 1.4)
        keys = np.stack([q0, q1])[:, None]  # [2, 1, 4]
        out = U.slerp([0.0, 1.0], keys, [0.0, 0.5, 1.0])
        self.assertEqual(out.shape, (3, 1, 4))
        np.testing.assert_allclose(out[0, 0], q0, atol=1e-12)
        np.testing.assert_allclose(out[2, 0], q1, atol=1e-12)
        np.testing.assert_allclose(out[1, 0], axis_quaternion([0, 1, 0], 0.8), atol=1e-12)
        # a general axis: the midpoint's angle to each end is half the arc
        a, b = axis_quaternion([1, 2, -0.5], 0.3), axis_quaternion([-0.3, 1, 2], 2.0)
        mid = U.slerp([0.0, 1.0], np.stack([a, b]), [0.5])[0]
        arc = np.arccos(abs(a @ b))
        self.assertAlmostEqual(np.arccos(min(1.0, abs(mid @ a))), arc / 2, places=10)
        self.assertAlmostEqual(np.arccos(min(1.0, abs(mid @ b))), arc / 2, places=10)
        # nearly equal keys take the linear branch without NaNs
        c = U.slerp([0.0, 1.0], np.stack([a, a]), [0.3])
        np.testing.assert_allclose(c[0], a, atol=1e-12)

    def test_slerp_takes_the_short_way_after_alignment(self):
        U = self.U
        q0, q1 = axis_quaternion([0, 0, 1], 0.1), -axis_quaternion([0, 0, 1], 0.5)  # the same rotation as +q
        aligned = U.align_hemisphere(np.stack([q0, q1, -q1])[:, None])
        self.assertTrue(np.all((aligned[1:, 0] * aligned[:-1, 0]).sum(-1) > 0))
        mid = U.slerp([0.0, 1.0], aligned[:2], [0.5])[0, 0]
        np.testing.assert_allclose(mid, axis_quaternion([0, 0, 1], 0.3), atol=1e-12)
        R = U.quaternions_to_matrices(aligned[:, 0])
        np.testing.assert_allclose(R[1], R[2], atol=1e-12)  # a flipped sign is the same rotation

    def test_linear_and_intervals(self):
        U = self.U
        kt = np.array([0.0, 0.2, 0.5, 1.0])
        x = np.stack([3 * kt + 1, -kt], -1)  # [4, 2]
        tau = np.linspace(0, 1, 11)
        np.testing.assert_allclose(U.linear(kt, x, tau), np.stack([3 * tau + 1, -tau], -1), atol=1e-12)
        k, s = U.intervals(kt, [0.0, 0.2, 0.35, 1.0])
        np.testing.assert_array_equal(k, [0, 1, 1, 2])
        np.testing.assert_allclose(s, [0.0, 0.0, 0.5, 1.0])

    def test_catmull_rom_reproduces_quadratics(self):
        U = self.U
        kt = np.linspace(0.0, 1.0, 9)
        f = lambda t: np.stack([2 * t ** 2 - t + 0.5, -3 * t + 1], -1)[:, None]  # [N, 1, 2]
        tau = np.linspace(0.0, 1.0, 101)
        out = U.catmull_rom(kt, f(kt), tau)
        self.assertEqual(out.shape, (101, 1, 2))
        np.testing.assert_allclose(out, f(tau), atol=1e-12)
        with self.assertRaises(ValueError):  # uneven keys are refused
            U.catmull_rom([0.0, 0.1, 0.5, 1.0], np.zeros((4, 3)), tau)

    def test_natural_cubic(self):
        U = self.U
        kt = np.sort(np.concatenate([[0.0, 1.0], np.random.default_rng(3).uniform(0, 1, 14)]))
        tau = np.linspace(0.0, 1.0, 301)
        lin = np.stack([4 * kt - 1, 0.5 * kt], -1)[:, None]
        out = U.natural_cubic(kt, lin, tau)
        self.assertEqual(out.shape, (301, 1, 2))
        np.testing.assert_allclose(out[:, 0], np.stack([4 * tau - 1, 0.5 * tau], -1), atol=1e-12)  # linear: exact
        np.testing.assert_allclose(U.natural_cubic(kt, lin, kt), lin, atol=1e-12)                # through the keys
        # a quadratic: exact only where the natural ends' wrong S'' = 0 has died out (it decays
        # by about 2 - sqrt(3) = 0.27 a knot): small in the middle, largest at the ends
        kt = np.linspace(0.0, 1.0, 31)
        quad = lambda t: (t - 0.3) ** 2
        err = np.abs(U.natural_cubic(kt, quad(kt), tau) - quad(tau))
        mid = (tau > 0.3) & (tau < 0.7)
        self.assertLess(err[mid].max(), 1e-7)
        self.assertLess(err.max(), 1e-3)
        # C2 at the knots: second differences continuous across an interior knot
        h = 1e-4
        for t in kt[5:8]:
            d2 = lambda c: (U.natural_cubic(kt, quad(kt), [c - h, c, c + h]) * [1, -2, 1]).sum() / h ** 2
            self.assertAlmostEqual(d2(t - 2 * h), d2(t + 2 * h), places=2)

    def test_interpolate_motion(self):
        U = self.U
        # keys: two segments of 5 frames each (the touch frame shared: 9 rows), a rotation turning
        # about y at a constant rate and a translation linear in tau per segment
        u = np.linspace(0.0, 1.0, 5)
        tau = np.concatenate([u, u[1:]])
        seg = np.array([0] * 5 + [1] * 4)
        phase = np.where(seg == 0, tau, 1.0 + tau)  # 0..2 over the motion
        q = np.stack([axis_quaternion([0, 1, 0], 0.6 * p) for p in phase])
        R = U.quaternions_to_matrices(q)
        keys = {"rotations": np.repeat(R[:, None], 3, 1), "translation": np.stack([phase, 0 * phase, -phase], -1),
                "object_rotation": R, "object_translation": np.stack([0 * phase, phase, 0 * phase], -1),
                "tau": tau, "segment": seg}
        v = np.linspace(0.0, 1.0, 9)
        t_tau, t_seg = np.concatenate([v, v[1:]]), np.array([0] * 9 + [1] * 8)
        t_phase = np.where(t_seg == 0, t_tau, 1.0 + t_tau)
        want_R = U.quaternions_to_matrices(np.stack([axis_quaternion([0, 1, 0], 0.6 * p) for p in t_phase]))
        for kind in ("slerp", "catmull_rom", "cubic"):
            out = U.interpolate_motion(keys, t_tau, t_seg, kind)
            self.assertEqual(out["rotations"].shape, (17, 3, 3, 3))
            self.assertEqual(out["translation"].shape, (17, 3))
            self.assertEqual(out["object_rotation"].shape, (17, 3, 3))
            tol = 1e-12 if kind == "slerp" else 2e-3  # the splines on quaternion components: near, not on, the arc
            np.testing.assert_allclose(out["rotations"][:, 1], want_R, atol=tol)
            np.testing.assert_allclose(out["object_rotation"], want_R, atol=tol)
            np.testing.assert_allclose(out["translation"][:, 0], t_phase, atol=1e-12)
            np.testing.assert_allclose(out["object_translation"][:, 1], t_phase, atol=1e-12)
            # at the keys' own tau the keys come back
            back = U.interpolate_motion(keys, tau, seg, kind)
            np.testing.assert_allclose(back["rotations"], keys["rotations"], atol=1e-12)

    def test_error_falls_with_the_base_rate(self):
        # keys of a smooth rotation (turning axis, varying speed) over one 3.15 s segment at the
        # engine's frame counts for 30, 15, 10 and 7.5 fps, interpolated at 240 fps: the largest
        # error falls as h^2 for slerp, h^3 for Catmull-Rom, and about h^2 for the natural cubic
        # (its wrong S'' = 0 at the ends dominates the maximum)
        U = self.U
        T = 3.15

        def q_of(t):
            angle = 1.2 * np.sin(2.0 * t) + 0.5 * t
            axis = np.stack([np.sin(t), np.ones_like(t), 0.5 * np.cos(1.5 * t)], -1)
            axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
            return np.concatenate([np.cos(angle / 2)[:, None], np.sin(angle / 2)[:, None] * axis], -1)

        tau = np.linspace(0.0, 1.0, 757)
        want = U.quaternions_to_matrices(q_of(tau * T))
        frames = np.array([96, 48, 33, 25])
        orders = {"slerp": (1.8, 2.3), "catmull_rom": (2.6, 3.3), "cubic": (1.8, 2.5)}
        for kind, (lo, hi) in orders.items():
            rot, _ = U.INTERPOLATORS[kind]
            err = []
            for M in frames:
                kt = np.linspace(0.0, 1.0, M)
                out = U.quaternions_to_matrices(rot(kt, U.align_hemisphere(q_of(kt * T)), tau))
                err.append(U.rotation_angle(out, want).max())
            order = np.log(np.array(err[1:]) / err[:-1]) / np.log(frames[:-1] / frames[1:])
            self.assertTrue(np.all(np.diff(err) > 0), (kind, err))
            self.assertTrue(np.all((order > lo) & (order < hi)), (kind, order))

    def test_method_names(self):
        U = self.U
        self.assertEqual(U.METHODS, ("toho_inr", "toho30_slerp", "toho30_catmull_rom", "toho30_cubic", "gt30_slerp",
                                     "gt30_catmull_rom"))  # the 30 fps base keeps the first version's names
        specs = U.method_specs(U.parse_rates("30,15,7.5,15"))
        names = [m for m, *_ in specs]
        self.assertEqual(len(names), 1 + 3 * 5)
        self.assertEqual(names[6:11], ["toho15_slerp", "toho15_catmull_rom", "toho15_cubic", "gt15_slerp",
                                       "gt15_catmull_rom"])
        self.assertIn(("toho7.5_cubic", "toho", 7.5, "cubic"), specs)
        self.assertIn(("gt7.5_slerp", "gt", 7.5, "slerp"), specs)
        with self.assertRaises(ValueError):
            U.parse_rates("30,0")

    def test_rotation_angle(self):
        U = self.U
        a = U.quaternions_to_matrices(np.stack([axis_quaternion([1, 1, 0], 0.0), axis_quaternion([1, 1, 0], 0.0)]))
        b = U.quaternions_to_matrices(np.stack([axis_quaternion([1, 1, 0], 1e-5), axis_quaternion([0, 1, 1], 2.5)]))
        np.testing.assert_allclose(U.rotation_angle(a, b), [1e-5, 2.5], rtol=1e-6)


if __name__ == "__main__":
    unittest.main()
