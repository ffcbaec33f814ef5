"""The compiled planar contact (core/native/planar.c) against its Python reference: the same floats.

The Python RK4, interpolation and output stage in core/models/planar_contact.py are the
reference; with the extension built the simulation runs the C form. Both are run here on random
vehicles, impact angles, speeds, steps and time bases, with the Kelvin law and random force-law
effects (hysteresis by slope or permanent set, hardening, soft onset, quadratic damping), with
and without friction, and every output must agree to the bit.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crash_pipeline.core import native
from crash_pipeline.core.effects.force_law import force_law
from crash_pipeline.core.models import planar_contact_native
from crash_pipeline.core.models.planar_contact import (
    PlanarContactResult,
    PlanarVehicle,
    simulate_planar_contact,
)

LIB = native.kernel("planar")
needs_lib = pytest.mark.skipif(LIB is None, reason="extension not built "
                                                   "(test_native_kernels.py)")


vehicles = st.builds(
    lambda m, iz, length, width, front, rear, yd: PlanarVehicle(
        m, iz, length, width, front * length, rear_stiffness_ratio=rear, yaw_damping_per_s=yd),
    m=st.floats(700.0, 2500.0), iz=st.floats(600.0, 5000.0), length=st.floats(3.2, 5.5),
    width=st.floats(1.3, 2.0), front=st.floats(0.3, 0.7), rear=st.floats(0.2, 5.0),
    yd=st.sampled_from([0.0, 0.0, 1.3, 4.0]))

#: the effects' laws of every branch; None: the default Kelvin law
factories = st.one_of(
    st.none(),
    st.builds(
        lambda c2, hard, x_h, k2, unload, k_u, phi, n, onset: (
            lambda k, c: force_law(k, c, c2=c2, x_h=x_h if hard else 0.0,
                                   k2=k2 if hard else 0.0,
                                   k_u=k_u if unload == "slope" else None,
                                   phi=phi if unload == "set" else None,
                                   n=n if unload != "none" else 1.0, onset_m=onset)),
        c2=st.sampled_from([0.0, 50.0, 400.0]), hard=st.booleans(), x_h=st.floats(0.05, 0.4),
        k2=st.floats(1e5, 3e6), unload=st.sampled_from(["none", "slope", "set"]),
        k_u=st.floats(1e6, 3e7), phi=st.floats(0.0, 0.95), n=st.sampled_from([1.0, 1.7, 3.0]),
        onset=st.sampled_from([0.0, 0.004, 0.03])))


def _both(*args, **kwargs) -> tuple[PlanarContactResult, PlanarContactResult]:
    """(compiled, reference) results (the switch is read at each call)."""
    compiled = simulate_planar_contact(*args, **kwargs)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(native.ENV, "0")
        reference = simulate_planar_contact(*args, **kwargs)
    return compiled, reference


def _same(a: PlanarContactResult, b: PlanarContactResult) -> None:
    for f in dataclasses.fields(PlanarContactResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.shape == y.shape and np.array_equal(x, y, equal_nan=True), f.name
        elif isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), f.name
        else:
            assert x == y, f.name


@needs_lib
@settings(max_examples=50, deadline=None)
@given(vehicle=vehicles, angle=st.floats(5.0, 90.0), speed=st.floats(3.0, 35.0),
       k=st.floats(1e5, 5e6), c=st.floats(0.0, 5e4), factory=factories,
       mu=st.sampled_from([0.0, 0.1, 0.45]), v_reg=st.sampled_from([0.02, 0.05, 0.2]),
       step=st.sampled_from([2.5e-4, 5e-4, 1e-3]), t0=st.sampled_from([0.0, -0.013, -0.05]),
       dt=st.sampled_from([1e-4, 2.5e-4, 1e-3]), t_end=st.floats(0.05, 0.5),
       sensor=st.sampled_from([None, (0.3, -0.2)]))
def test_the_compiled_simulation_is_the_reference(vehicle, angle, speed, k, c, factory, mu,
                                                  v_reg, step, t0, dt, t_end, sensor):
    t = np.arange(t0, t_end, dt)
    compiled, reference = _both(vehicle, speed, angle, k, c, t, friction_mu=mu,
                                friction_speed_mps=v_reg, force_law_factory=factory,
                                sensor_position_m=sensor, step_s=step)
    _same(compiled, reference)
    # not a vacuous comparison: the car hit the barrier
    assert compiled.n_steps > 0 and np.max(compiled.normal_force_front_n) > 0.0


@needs_lib
def test_a_full_node_buffer_resumes_where_it_stopped(monkeypatch):
    # the kernel writes into a buffer sized for the unsplit steps; when it fills, the run
    # stops, the buffer grows and the run resumes: from two nodes that happens many times
    veh = PlanarVehicle(1400.0, 2300.0, 4.4, 1.8, 2.0)
    t = np.arange(-0.01, 0.3, 2e-4)

    def law(k, c):
        return force_law(k, c, k_u=8e6, n=1.7, onset_m=0.01)

    normal = simulate_planar_contact(veh, 25.0, 30.0, 9e5, 2e4, t, friction_mu=0.3,
                                     force_law_factory=law)
    monkeypatch.setattr(planar_contact_native, "_initial_capacity", lambda t_end, h: 2)
    compiled, reference = _both(veh, 25.0, 30.0, 9e5, 2e4, t, friction_mu=0.3,
                                force_law_factory=law)
    _same(compiled, reference)
    _same(compiled, normal)


def test_a_plain_callable_law_runs_the_reference():
    # a law that is not a core ForceLaw cannot go to C: the Python loop gives the same results
    # as the equivalent ForceLaw
    veh = PlanarVehicle(1100.0, 1700.0, 4.0, 1.7, 1.7)
    t = np.arange(0.0, 0.3, 5e-4)

    def effect_law(k, c):
        return force_law(k, c, phi=0.5, x_h=0.1, k2=4e5)

    def plain_law(k, c):
        law = effect_law(k, c)
        return lambda x, v, xm: law(x, v, xm)

    a = simulate_planar_contact(veh, 20.0, 25.0, 7e5, 1.5e4, t, friction_mu=0.2,
                                force_law_factory=plain_law)
    b = simulate_planar_contact(veh, 20.0, 25.0, 7e5, 1.5e4, t, friction_mu=0.2,
                                force_law_factory=effect_law)
    _same(a, b)
