"""The block form of the running kinematics (core.running_kinematics) against the per-sample
reference loop (core.streaming) to the bit, and against the closed form of a constant pulse."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crash_pipeline.core import streaming
from crash_pipeline.core.running_kinematics import RunningKinematics

RATE_HZ = 10_000.0


def _pushed(obj, t, a, cuts):
    parts = [obj.push(t[i0:i1], a[i0:i1]) for i0, i1 in zip(cuts[:-1], cuts[1:], strict=True)]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 400), contact=st.floats(-0.01, 0.05), on_sample=st.booleans(),
       seed=st.integers(0, 2**32 - 1), n_cuts=st.integers(0, 12))
def test_block_form_equals_the_per_sample_loop_to_the_bit(n, contact, on_sample, seed, n_cuts):
    rng = np.random.default_rng(seed)
    t = -0.005 + np.arange(n) / RATE_HZ
    if on_sample:
        contact = float(t[rng.integers(n)])
    a = rng.normal(-200.0, 150.0, n)
    cuts = np.unique(np.concatenate([[0, n], rng.integers(0, n + 1, n_cuts)])).tolist()
    v0 = 9.7
    got = _pushed(RunningKinematics(v0, contact), t, a, cuts)
    ref = _pushed(streaming.RunningKinematics(v0, contact), t, a, [0, n])
    assert np.array_equal(got[0], ref[0])
    assert np.array_equal(got[1], ref[1])


def test_constant_pulse_gives_the_closed_form():
    # a constant deceleration from a contact between samples: v and crush are a line and a
    # parabola from the contact instant, which the trapezoidal rule integrates exactly
    v0, decel, tc = 10.0, -150.0, 0.01234
    t = np.arange(0, 1000) / RATE_HZ
    vel, crush = RunningKinematics(v0, tc).push(t, np.full(t.size, decel))
    after = t >= tc
    s = t[after] - tc
    assert np.all(vel[~after] == v0) and np.all(crush[~after] == 0.0)
    np.testing.assert_allclose(vel[after], v0 + decel * s, rtol=0, atol=1e-12)
    np.testing.assert_allclose(crush[after], v0 * s + 0.5 * decel * s**2, rtol=0, atol=1e-12)


def test_times_must_increase():
    rk = RunningKinematics(10.0, 0.0)
    rk.push(np.array([0.0, 1e-4]), np.zeros(2))
    with pytest.raises(ValueError, match="increase"):
        rk.push(np.array([1e-4, 2e-4]), np.zeros(2))
