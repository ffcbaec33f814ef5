"""The compiled exact discretisation (core/native/stepper.c) against its Python reference.

``KelvinStepper``'s Python sample loop is the reference; with the extension built,
``Kelvin1D.simulate`` and the model node run the C loop. Both must give the same floats on
random models (under-, critically and over-damped, pure damper, bilateral), time bases (jitter,
gaps, sub-steps, contact between samples) and splits into batches; the independent truths are
the closed form of docs/method.md and the batch property (any split = one call).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crash_pipeline.core import native
from crash_pipeline.core.models import Kelvin1D, KelvinStepper, kelvin_closed_form

LIB = native.kernel("stepper")
needs_lib = pytest.mark.skipif(LIB is None,
                               reason="extension not built (test_native_kernels.py)")


def _stream(k, c, m, v0, t, cuts, unilateral=True, model=None):
    """Responses and landmarks of one stepper fed ``t`` in the batches ``cuts``."""
    model = model or Kelvin1D(k, c, m, unilateral=unilateral)
    s = KelvinStepper(model, v0)
    parts = [s.advance(b) for b in np.split(t, cuts)]
    arrays = [np.concatenate(q) for q in zip(*parts, strict=True)]
    return arrays, (s.max_crush_m, s.t_max_crush_s, s.t_separation_s,
                    s.separation_velocity_mps, s.separated, s._xs, s._vs, s._tc)


def _both(*args, **kw):
    compiled = _stream(*args, **kw)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(native.ENV, "0")
        reference = _stream(*args, **kw)
    return compiled, reference


def _same(a, b):
    for x, y in zip(a[0], b[0], strict=True):
        assert x.dtype == y.dtype and np.array_equal(x, y)
    for x, y in zip(a[1], b[1], strict=True):
        assert x == y or (math.isnan(x) and math.isnan(y)), (x, y)


@needs_lib
@settings(max_examples=60, deadline=None)
@given(k=st.floats(1e4, 3e6), zeta=st.sampled_from([0.0, 0.05, 0.3, 0.9, 1.0, 1.8, 6.0]),
       m=st.floats(400.0, 3000.0), v0=st.floats(1.0, 30.0),
       fs=st.sampled_from([20.0, 500.0, 1e4]), t0=st.floats(-0.01, 0.0),
       jitter=st.sampled_from([0.0, 1e-15, 1e-9]), gaps=st.booleans(),
       unilateral=st.booleans(), damper=st.booleans(), seed=st.integers(0, 2**16))
def test_compiled_loop_is_the_reference(k, zeta, m, v0, fs, t0, jitter, gaps, unilateral,
                                        damper, seed):
    # (a jittered clock makes every step distinct, one expm each: short records)
    rng = np.random.default_rng(seed)
    c = 2.0 * zeta * math.sqrt(k * m)
    if damper:
        k, c = 0.0, max(c, 1e3)
    t = t0 + np.arange(max(int((0.05 if jitter else 0.3) * fs), 6) + 2) / fs
    t = np.sort(t + rng.normal(0.0, jitter, t.size))
    if gaps:   # irregular steps, some longer than the model's sub-step limit
        t = np.sort(np.concatenate((t[:5], t[5:][rng.random(t.size - 5) < 0.4])))
    t = np.unique(t)
    cuts = np.sort(rng.choice(np.arange(1, t.size), min(6, t.size - 1), replace=False))
    compiled, reference = _both(k, c, m, v0, t, cuts, unilateral=unilateral)
    _same(compiled, reference)


@needs_lib
@pytest.mark.parametrize("zeta", [0.25, 2.5])
def test_compiled_batches_are_the_closed_form(zeta):
    # independent truth: the analytic response, and one call = any split into batches
    k, m, v0 = 3.5e5, 873.0, 9.833
    c = 2.0 * zeta * math.sqrt(k * m)
    t = np.arange(-100, 4000) * 1e-4
    (x, v, f, con), marks = _stream(k, c, m, v0, t, [37, 800, 801, 2900])
    whole = Kelvin1D(k, c, m).simulate(t, v0)
    for a, b in ((x, whole.crush_m), (v, whole.velocity_mps), (f, whole.force_n),
                 (con, whole.in_contact)):
        assert np.array_equal(a, b)
    cf = kelvin_closed_form(t, k, c, m, v0)
    assert np.max(np.abs(x - cf.crush_m)) < 1e-12
    assert np.max(np.abs(v - cf.velocity_mps)) < 1e-9
    assert np.array_equal(con, cf.in_contact)
    assert marks[1] == pytest.approx(cf.t_max_crush_s, abs=1e-12)
    assert marks[2] == pytest.approx(cf.t_separation_s, abs=1e-12)
    assert marks[3] == pytest.approx(cf.separation_velocity_mps, rel=1e-9)


@needs_lib
def test_steps_after_separation_leave_no_trace_in_the_model():
    # Kelvin1D caches expm(A h) by h rounded to 1e-13 s, the first h of a key standing for
    # all: the C path looks up every sample's step at once, and must keep only those the loop
    # reached. The steps of 3e-4 s come after separation (0.136 s) and are never taken;
    # a later run on steps a few ulps longer must get its own matrix, as with the reference.
    k, c, m, v0 = 3.5e5, 2.0 * 0.25 * math.sqrt(3.5e5 * 873.0), 873.0, 9.833
    t1 = np.concatenate((np.arange(1500) * 1e-4, 0.15 + np.arange(1, 500) * 3e-4))
    t2 = np.arange(1000) * (3e-4 * (1.0 + 1e-14))
    runs = {}
    for switch in ("1", "0"):
        with pytest.MonkeyPatch.context() as mp:
            mp.setenv(native.ENV, switch)
            model = Kelvin1D(k, c, m)
            first = _stream(k, c, m, v0, t1, [], model=model)
            second = _stream(k, c, m, v0, t2, [], model=model)
        assert first[1][4], "the first run must separate before its 3e-4 s steps"
        runs[switch] = (first, second)
    _same(runs["1"][0], runs["0"][0])
    _same(runs["1"][1], runs["0"][1])


def test_an_extremum_at_the_end_of_a_step_survives_rounding():
    """The compiled stepper found v crossing 0 in a step whose end the in-step solution puts
    at +2.6e-16 m/s (seen on a 32 deg bench test): the root is that end, not an error."""
    mdl = Kelvin1D(42902.429498249905, 15996.37857843264, 906.0)
    h = 9.999999999998899e-05
    slope = 0.002683832786719586 / h
    # v(s) falls to the step's end and stays a rounding error above zero there
    assert mdl._root_in_step(lambda s: 2.6107588313450947e-16 + slope * (h - s), h) == h
    assert mdl._root_in_step(lambda s: -1e-17 - slope * s, h) == 0.0  # at the start
    tau = mdl._root_in_step(lambda s: 1.0 - s / (0.4 * h), h)  # a true crossing: Brent
    assert tau == pytest.approx(0.4 * h, rel=1e-12)
