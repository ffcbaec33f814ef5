"""The compiled inner loops (core/native) against their Python reference: the same floats.

The Python RK4 and force law in core/effects are the reference; with the extension built (what
``make setup`` does) the simulations run the C form. Both are run here on random force laws
(every branch: hardening, onset, unloading by slope or permanent set, exponent, quadratic
damping) and random second masses, and must agree to the bit.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crash_pipeline.core import native
from crash_pipeline.core.effects import kelvin_extended, second_mass
from crash_pipeline.core.effects.force_law import ForceLaw, force_law

LIB = native.kernel("contact1d")


#: every kernel source of core/native (setup.py builds one extension per file)
KERNELS = sorted(p.stem for p in Path(native.__file__).parent.glob("*.c"))


def test_every_kernel_source_is_known():
    assert set(KERNELS) >= {"contact1d", "planar", "stepper", "attitude", "dtw"}


@pytest.mark.parametrize("name", KERNELS)
def test_the_extension_is_built(name):
    # make setup builds them; without one, its callers silently run the slow reference
    assert native.kernel(name) is not None, \
        f"crash_pipeline.core.native._{name} was not built (pip install -e .)"


@pytest.mark.parametrize("name", KERNELS)
def test_the_environment_switch_selects_the_reference(name, monkeypatch):
    lib = native.kernel(name)
    monkeypatch.setenv(native.ENV, "0")
    assert native.kernel(name) is None
    monkeypatch.setenv(native.ENV, "1")
    assert native.kernel(name) is lib


laws = st.builds(
    lambda k, c, c2, hard, x_h, k2, unload, k_u, phi, n, onset: force_law(
        k, c, c2=c2, x_h=x_h if hard else 0.0, k2=k2 if hard else 0.0,
        k_u=k_u if unload == "slope" else None, phi=phi if unload == "set" else None,
        n=n if unload != "none" else 1.0, onset_m=onset),
    k=st.floats(1e5, 3e6), c=st.floats(0.0, 4e4), c2=st.sampled_from([0.0, 50.0, 400.0]),
    hard=st.booleans(), x_h=st.floats(0.05, 0.4), k2=st.floats(1e5, 3e6),
    unload=st.sampled_from(["none", "slope", "set"]), k_u=st.floats(1e6, 3e7),
    phi=st.floats(0.0, 0.95), n=st.sampled_from([1.0, 1.7, 3.0]),
    onset=st.sampled_from([0.0, 0.004, 0.03]))


def _rk4_both(fn, *args):
    """(compiled, reference) results of one RK4 routine (the switch is read at each call)."""
    compiled = fn(*args)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(native.ENV, "0")
        reference = fn(*args)
    return compiled, reference


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        if isinstance(x, np.ndarray):
            assert x.shape == y.shape and np.array_equal(x, y)
        else:
            assert x == y


@pytest.mark.skipif(LIB is None, reason="extension not built (test_the_extension_is_built)")
@settings(max_examples=60, deadline=None)
@given(law=laws, m=st.floats(600.0, 2500.0), v0=st.floats(3.0, 30.0),
       t0=st.sampled_from([0.0, 0.0013]), h=st.sampled_from([2.5e-4, 5e-4, 1e-3]))
def test_one_mass_rk4_is_the_reference(law, m, v0, t0, h):
    compiled, reference = _rk4_both(kelvin_extended._rk4_one_mass, law, m, v0, t0, 0.25, h)
    _same(compiled, reference)
    assert compiled[0].size >= 2


@pytest.mark.skipif(LIB is None, reason="extension not built (test_the_extension_is_built)")
@settings(max_examples=40, deadline=None)
@given(law=laws, m=st.floats(800.0, 2000.0), frac=st.floats(0.03, 0.3),
       f_mount=st.floats(5.0, 40.0), gap=st.floats(0.0, 0.4), kb=st.floats(2e5, 5e6),
       v0=st.floats(5.0, 20.0))
def test_two_mass_rk4_is_the_reference(law, m, frac, f_mount, gap, kb, v0):
    m2 = frac * m
    m1 = m - m2
    k12 = m2 * (2 * math.pi * f_mount) ** 2
    c12 = 0.2 * math.sqrt(k12 * m2)
    engine = force_law(kb, 0.5 * math.sqrt(kb * m2), onset_m=0.02, k_u=10.0 * kb)
    compiled, reference = _rk4_both(second_mass._rk4_two_masses, law, engine, m1, m2, k12, c12,
                                    gap, v0, 0.0, 0.3, 1e-3)
    _same(compiled, reference)


def test_a_plain_callable_law_runs_the_reference():
    # a law that is not a core ForceLaw (the bench's, a test's) cannot go to C: same results
    # as the equivalent ForceLaw, by the Python loop
    law = force_law(1.2e6, 1.5e4, phi=0.6)

    def plain(x, v, xm):
        return law(x, v, xm)

    a = kelvin_extended._rk4_one_mass(plain, 1000.0, 10.0, 0.0, 0.2, 5e-4)
    b = kelvin_extended._rk4_one_mass(law, 1000.0, 10.0, 0.0, 0.2, 5e-4)
    _same(a, b)


def test_kelvin_law_stops_at_the_closed_form_separation():
    # independent truth: a linear Kelvin element (no tension) separates when k x + c v = 0;
    # the RK4 node where it stops must be within one step of the closed form's instant
    k, c, m, v0 = 1.0e6, 1.2e4, 1000.0, 10.0
    tn, xn, vn, an, separated = kelvin_extended._rk4_one_mass(
        ForceLaw(k, c), m, v0, 0.0, 0.5, 1e-4)
    assert separated
    wn = math.sqrt(k / m)
    z = c / (2.0 * math.sqrt(k * m))
    wd = wn * math.sqrt(1.0 - z * z)
    ts = np.linspace(0.0, 0.2, 200001)
    x = v0 / wd * np.exp(-z * wn * ts) * np.sin(wd * ts)
    v = np.gradient(x, ts)
    t_sep = ts[np.argmax((k * x + c * v <= 0.0) & (ts > 1e-3))]
    assert abs(tn[-1] - t_sep) <= 1.5e-4
