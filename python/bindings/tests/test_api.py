"""The bindings' surface on the cpu backend: schedules, model, body, objects, requests, errors,
zero-copy arrays, the GIL, exports, and the default request against `toho generate`."""
import os
import threading
import time

import numpy as np
import pytest

import toho
from conftest import FIXTURES_DIR, run


def test_tau_schedules():
    np.testing.assert_array_equal(toho.tau_uniform(5), np.float32([0, 0.25, 0.5, 0.75, 1]))
    assert toho.tau_uniform(5).dtype == np.float32
    assert toho.tau_from_duration(2.0, 30).size == 61
    assert toho.tau_speed(64, 2.0).size == 33
    d = toho.tau_dense_start(10, 1.2)
    assert d[0] == 0 and d[-1] == 1 and np.all(np.diff(d) > 0) and np.diff(d)[0] < np.diff(d)[-1]
    np.testing.assert_allclose(toho.tau_dense_end(10, 1.2), 1 - d[::-1], atol=1e-6)
    c = toho.tau_speed_curve([(0, 1), (0.5, 3), (1, 1)], 20)
    assert c.size == 20 and c[-1] == 1
    np.testing.assert_array_equal(toho.tau_explicit([0.5, 0, 1]), np.float32([0.5, 0, 1]))
    np.testing.assert_array_equal(toho.parse_tau_spec("dense-start:10:1.2"), d)
    with pytest.raises(toho.Error, match="dense-start"):
        toho.parse_tau_spec("dense-start:x")
    with pytest.raises(toho.Error, match="1.5"):
        toho.validate_tau([0, 1.5], "my tau")
    assert issubclass(toho.Error, RuntimeError)


def test_model_and_body():
    m = toho.default_model()
    assert m is toho.default_model()  # loaded once
    assert m.embedded and m.name.endswith(".safetensors") and m.tasks and m.joints == 55
    assert m.manifest["format"] == "toho-weights"
    name = m.tensor_names[0]
    t = m.tensor(name)
    assert t.dtype == np.float32 and not t.flags.writeable and not t.flags.owndata
    tiny = toho.load_model(os.path.join(FIXTURES_DIR, "tiny_model.safetensors"))
    assert len(tiny.fingerprint) == 16 and tiny.fingerprint != m.fingerprint
    with pytest.raises(toho.Error, match="no_such_model.safetensors"):
        toho.load_model("no_such_model.safetensors")
    with pytest.raises(toho.Error, match="no tensor 'nope'"):
        m.tensor("nope")
    b = toho.procedural_body()
    assert b.name == "procedural" and b.v_template.shape == (b.vertex_count, 3)
    assert b.parents.shape == (55,) and b.parents[0] == -1 and len(toho.joint_names) == 55
    assert toho.preset_pose("stand").shape == (55, 3, 3)
    with pytest.raises(toho.Error, match="stand"):
        toho.preset_pose("sit")


def test_objects_and_rotations():
    mug = toho.builtin_object("mug")
    assert mug.points.shape == (2048, 3) and not mug.is_point_cloud and "mug" in toho.builtin_object_names()
    cloud = toho.object_from_points("cloud", np.random.RandomState(0).randn(50, 3) * 0.05)
    assert cloud.is_point_cloud and cloud.points.shape == (50, 3)
    with pytest.raises(toho.Error, match="no_such_object.obj"):
        toho.load_object("no_such_object.obj")
    aa = np.random.RandomState(1).randn(4, 2, 3).astype(np.float32)
    R = toho.rotation_from_axis_angle(aa)
    assert R.shape == (4, 2, 3, 3)
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-5)
    np.testing.assert_allclose(toho.rotation_from_axis_angle(toho.axis_angle_from_rotation(R)), R, atol=1e-5)
    np.testing.assert_array_equal(toho.rot6d_from_rotation(R), R[..., :2, :].reshape(4, 2, 6))
    with pytest.raises(toho.Error, match=r"shape \(\.\.\., 3\)"):
        toho.rotation_from_axis_angle(np.zeros((2, 4)))


def test_request_defaults_and_errors():
    q = toho.Request()
    assert q.task == "" and q.object.name == "mug" and q.start_translation is None
    assert toho.Request().object is q.object  # built-in objects are sampled once and shared
    assert q.approach_tau.size == 96 and q.approach_duration == 3.15  # 3.15 s at 30 fps
    np.testing.assert_allclose(q.object_translation, [-0.15, 0.92, 1.6])
    assert toho.Request(approach_tau=16).approach_tau.size == 16
    assert toho.Request(approach_tau="dense-start:20:1.1").approach_tau.size == 20
    with pytest.raises(toho.Error, match="start_pose has 7 values"):
        toho.Request(start_pose=np.zeros(7))
    with pytest.raises(toho.Error, match="approach: .*1.5"):
        toho.Request(approach_tau=[0, 1.5])
    with pytest.raises(toho.Error, match="object_translation has shape"):
        toho.Request(object_translation=[1, 2])
    with pytest.raises(toho.Error, match="backend must be"):
        toho.Generator(backend="tpu")


def test_generate_arrays_are_zero_copy(cpu_generator):
    q = toho.Request(approach_tau=8, manipulation_tau=6, seed=3)
    (motion,) = cpu_generator.generate([q])
    assert motion.error == "" and motion.frames == 8 + 6 - 1
    F = motion.frames
    shapes = {"time": (F,), "tau": (F,), "segment": (F,), "pose_6d": (F, 55, 6), "rotations": (F, 55, 3, 3),
              "axis_angle": (F, 55, 3), "translation": (F, 3), "joints": (F, 55, 3), "object_rotation": (F, 3, 3),
              "object_translation": (F, 3)}
    for name, shape in shapes.items():
        a = getattr(motion, name)
        assert a.shape == shape, name
        assert not a.flags.owndata and not a.flags.writeable, name
        assert np.shares_memory(a, getattr(motion, name)), name  # views of the one buffer, not copies
    # The base keeps the motion alive after the Python name is gone.
    joints = motion.joints
    del motion
    assert np.isfinite(joints).all()
    assert cpu_generator.stats["chunks"] >= 1


def test_bad_request_raises_with_the_engines_message(cpu_generator):
    with pytest.raises(toho.Error, match="request 1.*task.*'juggle'"):
        cpu_generator.generate([toho.Request(approach_tau=4), toho.Request(task="juggle", approach_tau=4)])
    good, bad = cpu_generator.generate([toho.Request(approach_tau=4, manipulation_tau=4),
                                        toho.Request(task="juggle", approach_tau=4)], raise_errors=False)
    assert good.error == "" and good.frames == 7 and "juggle" in bad.error and bad.frames == 0


def test_keyframes_make_the_motion_again(cpu_generator):
    (a,) = cpu_generator.generate([toho.Request(seed=5, approach_tau=9, manipulation_tau=9)])
    again = toho.Request(keyframes=a.keyframes, seed=5, approach_tau=9, manipulation_tau=9,
                         start_translation=a.start_translation)
    (b,) = cpu_generator.generate([again])
    np.testing.assert_array_equal(a.joints, b.joints)
    np.testing.assert_array_equal(a.object_translation, b.object_translation)
    # Without stage 5 the object is not needed at all.
    (c,) = cpu_generator.generate([toho.Request(seed=5, approach_tau=9, manipulation_tau=9)], refine=False)
    (d,) = cpu_generator.generate([toho.Request(object=None, keyframes=c.keyframes, approach_tau=9,
                                                manipulation_tau=9)], refine=False)
    np.testing.assert_array_equal(c.joints, d.joints)


def test_gil_is_released_while_the_engine_runs(cpu_generator):
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    requests = [toho.Request(seed=s, approach_tau=64, manipulation_tau=64) for s in range(8)]
    t = threading.Thread(target=tick)
    t.start()
    time.sleep(0.01)
    start = time.perf_counter()
    cpu_generator.generate(requests)
    end = time.perf_counter()
    done.set()
    t.join()
    # With the GIL held the ticker could not run at all until the call returned.
    inside = [x for x in ticks if start < x < end]
    assert len(inside) >= 3, (len(inside), end - start)


def test_exports(cpu_generator, tmp_path):
    (m,) = cpu_generator.generate([toho.Request(approach_tau=6, manipulation_tau=6)])
    toho.write_glb(tmp_path / "m.glb", m, name="request_0")
    toho.write_amass_npz(tmp_path / "m.npz", m)
    toho.write_motion_json(str(tmp_path / "m.json"), m)
    assert (tmp_path / "m.glb").read_bytes()[:4] == b"glTF"
    with np.load(tmp_path / "m.npz") as z:
        assert z["poses"].shape == (m.frames, 165) and float(z["mocap_frame_rate"]) == 30.0
        np.testing.assert_array_equal(z["trans"], m.translation)
    import json
    d = json.loads((tmp_path / "m.json").read_text())
    assert d["frames"] == m.frames and d["model"]["embedded"]
    with pytest.raises(toho.Error, match="m2.glb|No such|directory"):
        toho.write_glb(tmp_path / "missing_dir" / "m2.glb", m)


def test_default_generator_matches_toho_generate(cpu_generator, toho_cli, tmp_path):
    """toho.Generator().generate() is `toho generate` with no arguments (here on the cpu backend)."""
    run([toho_cli, "generate", "--backend", "cpu", "--format", "npz", "--out", str(tmp_path), "--quiet"])
    (m,) = cpu_generator.generate()
    with np.load(tmp_path / "request_0.npz") as z:
        assert z["poses"].shape[0] == m.frames
        np.testing.assert_array_equal(z["trans"], m.translation)
        np.testing.assert_array_equal(z["poses"].reshape(-1, 55, 3), m.axis_angle)
