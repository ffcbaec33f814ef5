"""The sensor effects' rest checks: where the car is free of the barrier a sensor error
reads as it does everywhere, so it must explain the record there (a known offset placed in
a record with a known pulse)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from crash_pipeline.core.diagnosis.checks import REST_MARGIN_S, free_of_contact, rest_gain
from crash_pipeline.core.diagnosis.data import Noise
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G

FS = 10_000.0
T = np.arange(-0.05, 0.3, 1.0 / FS)
PULSE = np.where((T >= 0.0) & (T <= 0.1), -10.0 * G * np.sin(np.pi * T / 0.1), 0.0)


def _problem(a60: np.ndarray) -> SimpleNamespace:
    idx = np.arange(0, T.size, 5)
    return SimpleNamespace(t=T, fs=FS, a60=a60, idx=idx, t_fit=T[idx])


def _noise(sigma: float) -> Noise:
    n = T.size // 5
    return Noise(sigma_mps2=np.full(T.size, sigma), sigma_rest_mps2=sigma,
                 sigma_crash_median_mps2=sigma, corr_samples=10.0, n=n, n_eff=n / 10.0,
                 method="test")


def test_free_of_contact_is_the_rest_and_the_free_flight_only() -> None:
    free = free_of_contact(_problem(PULSE))
    t = T[np.arange(0, T.size, 5)]
    assert np.all(free[t < -REST_MARGIN_S]) and not np.any(free[(t > -0.005) & (t < 0.1)])
    assert np.all(free[t > 0.12])


def test_an_offset_the_rest_shows_gains_there_and_one_it_does_not_loses() -> None:
    bias = 0.3
    sigma = 0.02
    off = PULSE.copy()
    on = PULSE + bias
    with_bias = _problem(PULSE + bias + np.random.default_rng(0).normal(0, sigma, T.size))
    without = _problem(PULSE + np.random.default_rng(1).normal(0, sigma, T.size))
    for p, sign in ((with_bias, 1.0), (without, -1.0)):
        free = free_of_contact(p)
        gain = rest_gain(p, _noise(sigma), on, off, free)
        # effective chi^2 of the offset on the free samples: n_free (b / sigma)^2 / L
        expected = np.count_nonzero(free) * (bias / sigma) ** 2 / 10.0
        assert abs(sign * gain - expected) < 0.1 * expected
