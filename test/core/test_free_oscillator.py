"""The engine mount's free oscillation after separation (``effects.interpolation``) against a
numerical solution of m q'' + c q' + k q = 0, on both of its paths."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from crash_pipeline.core.effects.interpolation import free_oscillator


@pytest.mark.parametrize("zeta", [0.02, 0.1, 0.7, 1.0, 2.5])
def test_free_oscillator_solves_its_equation(zeta: float) -> None:
    m, f_hz = 95.0, 16.0
    k = m * (2.0 * math.pi * f_hz) ** 2
    c = 2.0 * zeta * math.sqrt(k * m)
    q0, qd0 = 0.012, -0.8
    tau = np.linspace(0.0, 0.3, 3001)
    q, qd, qdd = free_oscillator(tau, q0, qd0, k, c, m)
    ref = solve_ivp(lambda t, y: [y[1], -(k * y[0] + c * y[1]) / m], (0.0, 0.3), [q0, qd0],
                    t_eval=tau, method="DOP853", rtol=1e-12, atol=1e-14)
    assert np.max(np.abs(q - ref.y[0])) < 1e-9
    assert np.max(np.abs(qd - ref.y[1])) < 1e-7
    assert np.allclose(qdd, -(k * ref.y[0] + c * ref.y[1]) / m, atol=1e-4)
    assert (q[0], qd[0]) == pytest.approx((q0, qd0), abs=1e-12)
