"""The bindings on the vulkan backend (lavapipe here), with the validation layer on: the default
model's Inbetweener and one short request agree with the cpu backend, and no validation message
is printed."""
import numpy as np
import pytest

import toho


@pytest.fixture(scope="module")
def vulkan():
    try:
        context = toho.Context(validation=True)
    except toho.Error as e:
        pytest.skip(f"no Vulkan device: {e}")
    return toho.Backend("vulkan", context=context)


def test_inbetweener_and_generate_match_cpu(vulkan, capfd):
    assert vulkan.kind == "vulkan" and vulkan.context.device_name
    rs = np.random.RandomState(3)
    pose = lambda: toho.rot6d_from_rotation(toho.rotation_from_axis_angle(0.4 * rs.randn(55, 3)))  # noqa: E731
    keyframes = [toho.SegmentKeyframes(pose(), pose(), [0, 0.9, 0], [0.2, 0.9, 1.0])]
    tau = toho.tau_dense_end(24, 1.1)
    got = toho.Inbetweener(backend=vulkan).synthesize(keyframes).evaluate(tau)
    want = toho.Inbetweener(backend="cpu").synthesize(keyframes).evaluate(tau)
    np.testing.assert_allclose(got.rotations, want.rotations, atol=1e-4)
    np.testing.assert_allclose(got.translations, want.translations, atol=1e-4)

    q = toho.Request(approach_tau=12, manipulation_tau=12, seed=1)
    (gv,) = toho.Generator(backend=vulkan).generate([q])
    (gc,) = toho.Generator(backend="cpu").generate([q])
    assert gv.frames == gc.frames == 23
    np.testing.assert_allclose(gv.joints, gc.joints, atol=2e-3)
    np.testing.assert_allclose(gv.object_translation, gc.object_translation, atol=2e-3)
    assert "validation" not in capfd.readouterr().err
