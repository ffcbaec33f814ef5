"""The planar diagnosis' secondary-contact finder: a later pulse of the record that the
baseline model does not make, on pulses placed at known times."""

from __future__ import annotations

import numpy as np
import pytest

from crash_pipeline.core.diagnosis.planar import PULSE_G, secondary_contact_s
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G

T = np.arange(-0.05, 0.4, 1e-4)


def _pulse(t0: float, t1: float, peak_g: float) -> np.ndarray:
    inside = (T >= t0) & (T <= t1)
    out = np.zeros_like(T)
    out[inside] = peak_g * G * np.sin(np.pi * (T[inside] - t0) / (t1 - t0))
    return out


def test_a_later_pulse_the_model_does_not_make_is_found_where_it_is() -> None:
    model_force = np.where((T >= 0.0) & (T <= 0.14), 1e5, 0.0)   # front contact + tail slap
    ay = _pulse(0.0, 0.06, -15.0) + _pulse(0.09, 0.14, -12.0) + _pulse(0.20, 0.24, -6.0)
    ax = 0.3 * ay
    found = secondary_contact_s(T, ax, ay, model_force)
    assert found is not None
    start, end = found
    # the smoothed resultant crosses PULSE_G inside the pulse, near its ends
    assert 0.200 < start < 0.205 and 0.235 < end < 0.240
    mag = np.hypot(ax, ay)
    assert mag[np.searchsorted(T, start)] < 2 * PULSE_G * G


@pytest.mark.parametrize("later_g", [0.0, 0.5 * PULSE_G])
def test_no_secondary_contact_when_the_record_stays_quiet(later_g: float) -> None:
    model_force = np.where((T >= 0.0) & (T <= 0.14), 1e5, 0.0)
    ay = _pulse(0.0, 0.06, -15.0) + _pulse(0.09, 0.14, -12.0) + _pulse(0.2, 0.3, -later_g)
    assert secondary_contact_s(T, 0.3 * ay, ay, model_force) is None


def test_a_pulse_the_model_makes_too_is_not_secondary() -> None:
    # the model's own contact covers the record's last pulse
    model_force = np.where((T >= 0.0) & (T <= 0.25), 1e5, 0.0)
    ay = _pulse(0.0, 0.06, -15.0) + _pulse(0.20, 0.24, -6.0)
    assert secondary_contact_s(T, 0.3 * ay, ay, model_force) is None
    assert secondary_contact_s(T, ay, ay, np.zeros_like(T)) is None


def test_free_yaw_damping_from_the_record_alone() -> None:
    from crash_pipeline.core.diagnosis.planar import free_yaw_damping_per_s

    tau = 0.45
    ay = _pulse(0.0, 0.06, -15.0) + _pulse(0.09, 0.14, -12.0)
    # contact moments set the rate; in between and after it decays with the tyres' 1/tau
    r = np.where(T < 0.0, 0.0, np.where(T < 0.07, -4.0, np.where(T < 0.15, 2.5, 2.5)))
    for t0, t1 in ((0.07, 0.085), (0.15, 0.4)):
        seg = (T >= t0) & (T < t1)
        r[seg] = r[seg] * np.exp(-(T[seg] - t0) / tau)
    rng = np.random.default_rng(3)
    r_meas = r + rng.normal(0.0, 0.003, T.size)
    assert free_yaw_damping_per_s(T, r_meas, 0.3 * ay, ay) == pytest.approx(1 / tau, rel=0.03)
    # a rate that does not decay: no damping (never negative)
    assert free_yaw_damping_per_s(T, np.where(T > 0.15, 2.5, 0.0), 0.3 * ay, ay) == 0.0
