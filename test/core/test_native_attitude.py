"""The compiled attitude integration (core/native/attitude.c) against its Python reference.

``integrate_attitude``'s Python step loop (``_attitude_steps``, plain floats) is the
reference; with the extension built the C loop runs. Both must give the same floats on random
rates and time bases (jitter, repeated samples, steps without rotation, t = 0 between samples);
the independent truths are SciPy's ``expm`` and ``Rotation`` for a constant rate, and
orthonormality over a long record.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from crash_pipeline.core import native
from crash_pipeline.core.frames import integrate_attitude

LIB = native.kernel("attitude")
needs_lib = pytest.mark.skipif(LIB is None,
                               reason="extension not built (test_native_kernels.py)")


def _both(*args):
    compiled = integrate_attitude(*args)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(native.ENV, "0")
        reference = integrate_attitude(*args)
    return compiled, reference


@needs_lib
@settings(max_examples=60, deadline=None)
@given(fs=st.sampled_from([100.0, 1e4, 2e4]), t0=st.floats(-0.02, 0.01),
       rate=st.sampled_from([0.0, 1e-3, 1.0, 30.0]), jitter=st.sampled_from([0.0, 1e-9]),
       repeats=st.booleans(), still=st.booleans(), seed=st.integers(0, 2**16))
def test_compiled_steps_are_the_reference(fs, t0, rate, jitter, repeats, still, seed):
    rng = np.random.default_rng(seed)
    t = t0 + np.arange(int(0.2 * fs) + 2) / fs + rng.normal(0.0, jitter, int(0.2 * fs) + 2)
    t = np.sort(t)
    if repeats:    # zero-length steps: no rotation, the rate is not taken over
        t[5::7] = t[4::7][: t[5::7].size]
    w = rng.normal(0.0, rate, (t.size, 3)).cumsum(axis=0) / np.sqrt(t.size)
    if still:      # a stretch of zero rate: steps below the Rodrigues cut-off
        w[t.size // 3: t.size // 2] = 0.0
    att0 = rng.uniform(-1.0, 1.0, 3)
    compiled, reference = _both(t, att0, w)
    assert compiled.shape == (t.size, 3, 3) and np.array_equal(compiled, reference)


@pytest.mark.parametrize("switch", ["1", "0"])
def test_both_forms_are_exact_for_a_constant_rate(switch, monkeypatch):
    # independent truth: R0 expm([w] t) for a constant body rate; R0 before contact
    monkeypatch.setenv(native.ENV, switch)
    t = np.arange(-10, 2000) * 1e-4 + 3e-5      # contact between samples
    w = np.array([0.8, -1.5, 2.0])
    R = integrate_attitude(t, (0.1, -0.2, 0.3), np.tile(w, (t.size, 1)))
    R0 = Rotation.from_euler("ZYX", [0.3, -0.2, 0.1]).as_matrix()
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    for i in (0, 9, 10, 11, 700, t.size - 1):
        np.testing.assert_allclose(R[i], R0 @ expm(K * max(t[i], 0.0)), rtol=0, atol=1e-12)


@pytest.mark.parametrize("switch", ["1", "0"])
def test_both_forms_stay_orthonormal(switch, monkeypatch):
    # 30 000 steps of a tumbling rate: the product of exact rotations drifts only by rounding
    monkeypatch.setenv(native.ENV, switch)
    t = np.arange(30_000) * 1e-4
    w = np.column_stack([3.0 * np.sin(7.0 * t), 2.0 * np.cos(3.0 * t), 1.5 + t])
    R = integrate_attitude(t, (0.0, 0.0, 0.4), w)
    err = np.einsum("nji,njk->nik", R, R) - np.eye(3)
    assert np.max(np.abs(err)) < 1e-12
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
