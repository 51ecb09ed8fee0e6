"""The bindings' arrays fed to the PyTorch reference (python/toho_ref, python/toho_train, float64):
the Inbetweener's frames against toho_ref's inbetween_motion, and generate()'s whole motion
against the PyTorch pipeline, on the tiny fixture model, to float32 rounding."""
import importlib.util
import os

import numpy as np
import pytest

import toho
from conftest import FIXTURES_DIR, PYTHON_DIR, run

torch = pytest.importorskip("torch")
from toho_ref.modules import Model  # noqa: E402

MODEL = os.path.join(FIXTURES_DIR, "tiny_model.safetensors")


def random_6d(rs, joints):
    R = toho.rotation_from_axis_angle((0.6 * rs.randn(joints, 3)).astype(np.float32))
    return toho.rot6d_from_rotation(R)


def test_inbetweener_matches_toho_ref():
    torch.set_num_threads(min(2, torch.get_num_threads()))
    model = toho.load_model(MODEL)
    joints = model.joints
    rs = np.random.RandomState(7)
    keyframes = [toho.SegmentKeyframes(random_6d(rs, joints), random_6d(rs, joints), rs.randn(3) * 0.3,
                                       rs.randn(3) * 0.3 + [0, 0, 1]) for _ in range(3)]
    taus = [toho.tau_uniform(17), toho.tau_dense_start(23, 1.1), toho.tau_explicit([1, 0.5, 0.02, 0, 0.97])]
    frames = toho.Inbetweener(model=model, backend="cpu").synthesize(keyframes).evaluate(taus)
    assert len(frames) == 3 and list(frames.offsets) == [0, 17, 40, 45]

    ref = Model.load(MODEL).double()
    P6 = 6 * joints
    for s, (k, tau) in enumerate(zip(keyframes, taus)):
        row = lambda a: torch.as_tensor(np.asarray(a, np.float64).reshape(1, -1))  # noqa: E731
        with torch.no_grad():
            R, t, y = ref.inbetween_motion(row(k.start_pose), row(k.end_pose), row(k.start_translation),
                                           row(k.end_translation), row(tau))
        got = frames[s]
        np.testing.assert_allclose(got["rotations"], R[0].numpy(), atol=2e-5, rtol=1e-4, err_msg=f"rotations {s}")
        np.testing.assert_allclose(got["translations"], t[0].numpy(), atol=2e-5, rtol=1e-4,
                                   err_msg=f"translations {s}")
        if model.contact_head:
            np.testing.assert_allclose(got["contacts"], y[0, :, P6 + 3:].numpy(), atol=2e-5, rtol=1e-4,
                                       err_msg=f"contacts {s}")
    # The same keyframes as one tau for every sequence, in chunks of 7 frames: the same values.
    chunked = toho.Inbetweener(model=model, backend="cpu").synthesize(keyframes).evaluate(taus[0], chunk_frames=7)
    np.testing.assert_allclose(chunked[0]["rotations"], frames[0]["rotations"], atol=1e-6)
    with pytest.raises(toho.Error, match="taus has 2 vectors for 3 sequences"):
        toho.Inbetweener(model=model, backend="cpu").synthesize(keyframes).evaluate(taus[:2])


def load_evaluate():
    spec = importlib.util.spec_from_file_location("toho_evaluate", os.path.join(PYTHON_DIR, "tools", "evaluate.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_generate_matches_the_pytorch_pipeline(toho_cli, tmp_path):
    """As python/tests/test_pipeline.py's EngineParity, with the motions from the bindings."""
    from toho_train import pipeline as pl
    from toho_train.body import axis_angle_to_matrix, load_body
    torch.set_num_threads(min(2, torch.get_num_threads()))
    body_path = str(tmp_path / "body.npz")
    run([toho_cli, "body", "--npz", body_path])
    body = load_body(body_path)
    P = pl.Pipeline(Model.load(MODEL), body)
    rs = np.random.RandomState(2)
    aa = (0.3 * rs.randn(55, 3)).astype(np.float32)
    aa[0] = [0.2, 2.2, -0.1]
    R0 = axis_angle_to_matrix(torch.as_tensor(aa, dtype=torch.float64)).numpy()
    obj_aa = np.float32([0.3, 1.2, -0.4])
    mug = toho.builtin_object("mug")
    requests = [
        pl.Request(task="lift", points=np.array(mug.points), object_translation=np.float32([0.1, 0.85, 0.4]), seed=3,
                   stream=0, tau_approach=pl.tau_uniform(16), tau_manipulation=pl.tau_uniform(12)),
        pl.Request(task="pass", points=(0.05 * rs.randn(300, 3)).astype(np.float32),
                   object_rotation=pl.rotation_from_axis_angle(obj_aa), object_translation=np.float32([0.5, 0.9, -0.6]),
                   betas=np.float32([1.0, -0.5, 0.3, 0, 0, 0, 0, 0, 0, 0.2]),
                   start_pose_6d=R0[:, :2].reshape(55, 6).astype(np.float32),
                   start_translation=np.float32([0.5, 0.02, -1.0]), seed=11, stream=1,
                   tau_approach=pl.parse_tau_spec("dense-start:20:1.1"),
                   tau_manipulation=pl.parse_tau_spec("list:0.1,0.5,0.7,1")),
    ]
    ours = []
    for i, q in enumerate(requests):
        obj = mug if i == 0 else toho.object_from_points("cloud", q.points)
        start_pose = q.start_pose_6d if q.start_pose_6d is not None else "rest"
        ours.append(toho.Request(task=q.task, object=obj, object_rotation=q.object_rotation,
                                 object_translation=q.object_translation, betas=q.betas, start_pose=start_pose,
                                 start_translation=q.start_translation, seed=q.seed, stream=q.stream,
                                 approach_tau=q.tau_approach, manipulation_tau=q.tau_manipulation))
    motions = toho.Generator(model=MODEL, body=None, backend="cpu").generate(ours, refine=False)
    exports = []
    for m in motions:
        e = {k: np.asarray(getattr(m, k), np.float64) for k in (
            "time", "axis_angle", "rotations", "translation", "joints", "object_rotation", "object_translation",
            "final_object_rotation", "final_object_translation")}
        e["tau"], e["segment"] = np.array(m.tau), np.asarray(m.segment, np.int32)
        if m.contacts.shape[1]:
            e["contacts"] = np.asarray(m.contacts, np.float64)
        exports.append(e)
    with torch.no_grad():
        report = load_evaluate().parity(P, body, requests, exports)
    mx = report["max"]
    assert mx["tau"] == 0.0 and mx["segment"] == 0.0 and mx["time"] < 1e-6
    for key in ("joints_m", "translation_m", "rotations_below_3.1rad", "object_rotation", "object_translation_m",
                "final_object_rotation", "final_object_translation_m"):
        assert mx[key] < 1e-4, (key, mx[key])
