"""Building blocks of the multi-axis models: one 1D Kelvin element per global axis, and the
attitude ODE integration that stops at the elements' separation instants.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from crash_pipeline.core.models.kelvin1d import Kelvin1D, ModelResponse, _Trajectory


def axis_response(k: float, c: float, m: float, v0: float, t: np.ndarray,
                  unilateral: bool) -> tuple[ModelResponse | None, _Trajectory | None, float]:
    """1D element along a global axis, simulated in its own crush sign (|v0|).

    Returns (response, analytic trajectory, sign of v0); (None, None, 0) when v0 = 0: the
    element then never deforms (a unilateral barrier is not even touched).
    """
    if v0 == 0.0:
        return None, None, 0.0
    mdl = Kelvin1D(k, c, m, unilateral=unilateral)
    return mdl.simulate(t, abs(v0)), _Trajectory(k, c, m, abs(v0), unilateral), math.copysign(
        1.0, v0)


def stack_axis(resp: ModelResponse | None, sign: float, n: int
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Global-axis acceleration, velocity, displacement, force ON the vehicle (0 if idle)."""
    if resp is None:
        z = np.zeros(n)
        return z, z.copy(), z.copy(), z.copy()
    return (sign * resp.accel_mps2, sign * resp.velocity_mps, sign * resp.crush_m,
            -sign * resp.force_n)


def integrate_segments(rhs, t: np.ndarray, edges: list[float], y0: np.ndarray,
                       outs: Sequence[np.ndarray]) -> None:
    """solve_ivp (Radau, rtol 1e-8) segment by segment, writing state columns into ``outs``.

    The segments end at the separation instants, where the contact force has a kink, so the
    integrator never steps across one.
    """
    # imported here: the model node imports this package for the stepper alone
    from scipy.integrate import solve_ivp

    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b <= a:
            continue
        last = b == edges[-1]
        sel = np.flatnonzero((t >= a) & ((t <= b) if last else (t < b)))
        te = np.unique(np.concatenate([t[sel], [b]]))
        sol = solve_ivp(rhs, (a, b), y0, method="Radau", rtol=1e-8, atol=1e-12, t_eval=te)
        if not sol.success:
            raise RuntimeError(f"model integration failed: {sol.message}")
        pos = np.searchsorted(te, t[sel])
        for j, out in enumerate(outs):
            out[sel] = sol.y[j, pos] if out.ndim == 1 else sol.y[
                j * out.shape[1]:(j + 1) * out.shape[1], pos].T
        y0 = sol.y[:, -1]
