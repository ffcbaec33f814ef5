"""Crash-pulse approximation (Gaussian sum, polynomial) and the equivalent square wave.

The seed report (ch. 4.2.3, Fig. 4.6-4.7) fitted the *raw* (wideband) x pulse with MATLAB's
Curve Fitting Toolbox ``gauss8`` model and, for comparison, a polynomial, then integrated the
fitted pulse for velocity and dynamic crush (59.11 cm at 86.11 ms, vs. 50.17 cm at 74.6 ms from
the CFC 180 data, ch. 4.3.1). These functions reproduce that procedure:

- :func:`fit_gaussian_sum`: ``a(t) = Σ_i a_i·exp(-((t - b_i)/c_i)²)`` (the ``gauss<n>`` form), by
  bounded nonlinear least squares (SciPy ``least_squares``, trust-region reflective);
- :func:`fit_polynomial`: NumPy ``Polynomial.fit`` on a scaled domain (well conditioned for
  high degrees, unlike a monomial fit in seconds);
- :func:`integrate_fit`, :func:`compare_kinematics`: fitted pulse → kinematics, and its
  difference from the kinematics of the filtered record;
- :func:`equivalent_square_wave_g`: ESW = v0²/(2·C_m·g) (Huang, *Vehicle Crash Mechanics*,
  ch. 2; docs/method.md: 35 km/h, 0.5 m → 9.6 g).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.polynomial import Polynomial
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import uniform_filter1d
from scipy.optimize import least_squares

from crash_pipeline.core.kinematics import (
    STANDARD_GRAVITY_MPS2,
    Kinematics,
    integrate_kinematics,
)

__all__ = [
    "PulseFit",
    "GaussianSumFit",
    "PolynomialFit",
    "fit_gaussian_sum",
    "fit_polynomial",
    "integrate_fit",
    "compare_kinematics",
    "equivalent_square_wave_g",
]


class PulseFit(Protocol):
    """What :func:`integrate_fit` needs from a fitted pulse."""

    t_start_s: float
    t_end_s: float

    def predict(self, t_s: ArrayLike) -> NDArray[np.float64]: ...


def _window(
    t_s: ArrayLike, accel: ArrayLike, t_start_s: float | None, t_end_s: float | None
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, float]:
    t = np.asarray(t_s, dtype=np.float64)
    y = np.asarray(accel, dtype=np.float64)
    if t.ndim != 1 or t.shape != y.shape:
        raise ValueError("t_s and accel must be 1-D arrays of equal length")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t_s/accel: non-finite samples")
    if t.size < 2 or not np.all(np.diff(t) > 0):
        raise ValueError("t_s: need >= 2 strictly increasing samples")
    t0 = float(t[0]) if t_start_s is None else float(t_start_s)
    t1 = float(t[-1]) if t_end_s is None else float(t_end_s)
    if not t1 > t0:
        raise ValueError(f"fit window [{t0}, {t1}] is empty")
    sel = (t >= t0) & (t <= t1)
    return t[sel], y[sel], t0, t1


def _fit_stats(y: NDArray[np.float64], yhat: NDArray[np.float64]) -> tuple[float, float]:
    res = y - yhat
    rmse = float(np.sqrt(np.mean(res * res)))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res * res)) / ss_tot if ss_tot > 0.0 else math.nan
    return rmse, r2


@dataclass(frozen=True, eq=False)
class GaussianSumFit:
    """``a(t) = Σ a_i·exp(-((t - b_i)/c_i)²)``, terms sorted by centre ``b_i``.

    Units: ``amplitudes`` in the input's unit (m/s²), ``centres_s`` and ``widths_s`` in s.
    ``rmse``/``r_squared`` are over the fit window ``[t_start_s, t_end_s]``.
    """

    amplitudes: NDArray[np.float64]
    centres_s: NDArray[np.float64]
    widths_s: NDArray[np.float64]
    t_start_s: float
    t_end_s: float
    rmse: float
    r_squared: float
    success: bool
    message: str

    def predict(self, t_s: ArrayLike) -> NDArray[np.float64]:
        """Evaluate the Gaussian sum at ``t_s`` (valid anywhere: the terms decay)."""
        t = np.asarray(t_s, dtype=np.float64)
        z = (t[..., None] - self.centres_s) / self.widths_s
        return np.sum(self.amplitudes * np.exp(-z * z), axis=-1)


def _gauss_initial_guess(
    tau: NDArray[np.float64], y: NDArray[np.float64], n_terms: int, c_min: float
) -> NDArray[np.float64]:
    """Greedy peeling: place each term on the largest remaining (smoothed) residual peak.

    Width from the half-maximum width of that peak (FWHM = 2·c·√ln2 for exp(-(t/c)²)).
    """
    width = max(1, tau.size // 100)
    res = uniform_filter1d(y, size=width, mode="nearest") if width > 1 else y.copy()
    p = np.empty(3 * n_terms)
    for i in range(n_terms):
        j = int(np.argmax(np.abs(res)))
        amp = float(res[j])
        if amp == 0.0:
            amp = 1e-3
        half = np.abs(res) < 0.5 * abs(amp)
        left = np.flatnonzero(half[:j])
        right = np.flatnonzero(half[j:])
        lo = tau[left[-1]] if left.size else tau[0]
        hi = tau[j + right[0]] if right.size else tau[-1]
        c = float(np.clip((hi - lo) / (2.0 * math.sqrt(math.log(2.0))), 2.0 * c_min, 0.5))
        p[3 * i : 3 * i + 3] = (amp, tau[j], c)
        res = res - amp * np.exp(-(((tau - tau[j]) / c) ** 2))
    return p


def fit_gaussian_sum(
    t_s: ArrayLike,
    accel: ArrayLike,
    n_terms: int = 8,
    *,
    t_start_s: float | None = None,
    t_end_s: float | None = None,
    max_nfev: int | None = None,
) -> GaussianSumFit:
    """Fit a sum of ``n_terms`` Gaussians (MATLAB ``gauss8`` form) to a pulse (seed ch. 4.2.3).

    Over the window ``[t_start_s, t_end_s]`` (default: all samples; the seed fitted the raw x
    pulse from contact over its contact window). Internally time is mapped to [0, 1] over the
    window and the data divided by its peak magnitude, so the trust-region solver sees
    parameters of order one. Initial guesses come from greedy peeling of the largest residual
    peaks; bounds keep widths ``c_i >= one sample`` (> 0, and no term can shrink onto a single
    noisy sample) and centres within the window extended by 10 % on either side. An analytic
    Jacobian is supplied.
    """
    if n_terms < 1:
        raise ValueError("n_terms must be >= 1")
    t, y, t0, t1 = _window(t_s, accel, t_start_s, t_end_s)
    if t.size < 3 * n_terms:
        raise ValueError(f"fit window has {t.size} samples, fewer than 3·n_terms")
    span = t1 - t0
    tau = (t - t0) / span
    scale = float(np.max(np.abs(y))) or 1.0
    yn = y / scale
    c_min = float(np.median(np.diff(tau)))
    p0 = _gauss_initial_guess(tau, yn, n_terms, c_min)
    lo = np.tile([-np.inf, -0.1, c_min], n_terms)
    hi = np.tile([np.inf, 1.1, 2.0], n_terms)
    p0 = np.clip(p0, lo + 1e-12 * (np.isfinite(lo)), hi - 1e-12 * np.isfinite(hi))

    # the solver asks for the Jacobian at the point whose residual it has just evaluated: keep
    # the terms of the last point (the exponentials are most of the cost of both)
    last: list = [None, None]

    def model_terms(p: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        key = p.tobytes()
        if last[0] == key:
            return last[1]
        a, b, c = p[0::3], p[1::3], p[2::3]
        z = (tau[:, None] - b) / c
        e = np.exp(-z * z)
        last[0], last[1] = key, (a.copy(), c.copy(), z, e)
        return last[1]

    def fun(p: NDArray[np.float64]) -> NDArray[np.float64]:
        a, _, _, e = model_terms(p)
        return e @ a - yn

    def jac(p: NDArray[np.float64]) -> NDArray[np.float64]:
        a, c, z, e = model_terms(p)
        j = np.empty((tau.size, p.size))
        j[:, 0::3] = e
        j[:, 1::3] = e * a * 2.0 * z / c  # d/db
        j[:, 2::3] = e * a * 2.0 * z * z / c  # d/dc
        return j

    sol = least_squares(
        fun,
        p0,
        jac=jac,
        bounds=(lo, hi),
        method="trf",
        x_scale="jac",
        # MATLAB's fit() defaults (TolFun = TolX = 1e-6), the seed's tool: tighter, the solver
        # spends most of its evaluations on the last 1e-5 of the cost (pole: 1064 vs 179)
        ftol=1e-6,
        xtol=1e-6,
        max_nfev=max_nfev if max_nfev is not None else 200 * n_terms,
    )
    a, b, c = sol.x[0::3] * scale, sol.x[1::3] * span + t0, sol.x[2::3] * span
    order = np.argsort(b)
    a, b, c = a[order], b[order], c[order]
    for arr in (a, b, c):
        arr.flags.writeable = False
    fit = GaussianSumFit(a, b, c, t0, t1, math.nan, math.nan, bool(sol.success), sol.message)
    rmse, r2 = _fit_stats(y, fit.predict(t))
    return GaussianSumFit(a, b, c, t0, t1, rmse, r2, bool(sol.success), str(sol.message))


@dataclass(frozen=True, eq=False)
class PolynomialFit:
    """Least-squares polynomial over ``[t_start_s, t_end_s]`` (NumPy ``Polynomial``, scaled domain).

    ``predict`` evaluates the polynomial anywhere, but it is meaningless outside the window
    (polynomials diverge); :func:`integrate_fit` uses zero there.
    """

    polynomial: Polynomial
    t_start_s: float
    t_end_s: float
    rmse: float
    r_squared: float

    def predict(self, t_s: ArrayLike) -> NDArray[np.float64]:
        return np.asarray(self.polynomial(np.asarray(t_s, dtype=np.float64)), dtype=np.float64)


def fit_polynomial(
    t_s: ArrayLike,
    accel: ArrayLike,
    degree: int = 9,
    *,
    t_start_s: float | None = None,
    t_end_s: float | None = None,
) -> PolynomialFit:
    """Least-squares polynomial of ``degree`` (default 9 = MATLAB's ``poly9``; seed Fig. 4.7).

    ``numpy.polynomial.Polynomial.fit`` maps the window to [-1, 1] before fitting, which keeps
    the normal equations well conditioned at high degree.
    """
    if degree < 0:
        raise ValueError("degree must be >= 0")
    t, y, t0, t1 = _window(t_s, accel, t_start_s, t_end_s)
    if t.size <= degree:
        raise ValueError(f"fit window has {t.size} samples, need more than degree={degree}")
    poly = Polynomial.fit(t, y, degree, domain=[t0, t1])
    rmse, r2 = _fit_stats(y, poly(t))
    return PolynomialFit(poly, t0, t1, rmse, r2)


def integrate_fit(
    fit: PulseFit,
    t_s: ArrayLike,
    impact_speed_mps: float,
    contact_time_s: float,
    **kinematics_options: Any,
) -> Kinematics:
    """Kinematics of a fitted pulse: ``fit.predict`` inside its window, 0 outside, then
    :func:`~crash_pipeline.core.kinematics.integrate_kinematics` (seed ch. 4.2.3: velocity and
    dynamic crush by integrating the approximated pulse)."""
    t = np.asarray(t_s, dtype=np.float64)
    inside = (t >= fit.t_start_s) & (t <= fit.t_end_s)
    a = np.where(inside, fit.predict(t), 0.0)
    return integrate_kinematics(t, a, impact_speed_mps, contact_time_s, **kinematics_options)


def compare_kinematics(reference: Kinematics, other: Kinematics) -> dict[str, float]:
    """Differences ``other - reference`` (e.g. fitted raw pulse vs. CFC 180 record).

    Scalars: ``d_max_crush_m``, ``d_t_max_crush_s``, ``d_rebound_speed_mps``; RMS differences
    ``rms_velocity_mps``, ``rms_crush_m`` over the reference samples from contact to the end of
    the shorter record, on time from contact (``other`` is linearly interpolated).
    """
    tr = np.asarray(reference.t_s) - reference.contact_time_s
    to = np.asarray(other.t_s) - other.contact_time_s
    sel = (tr >= 0.0) & (tr <= min(tr[-1], to[-1]))
    v = np.interp(tr[sel], to, other.velocity_mps) - reference.velocity_mps[sel]
    x = np.interp(tr[sel], to, other.crush_m) - reference.crush_m[sel]
    return {
        "d_max_crush_m": other.max_crush_m - reference.max_crush_m,
        "d_t_max_crush_s": other.t_max_crush_s - reference.t_max_crush_s,
        "d_rebound_speed_mps": other.rebound_speed_mps - reference.rebound_speed_mps,
        "rms_velocity_mps": float(np.sqrt(np.mean(v * v))) if v.size else math.nan,
        "rms_crush_m": float(np.sqrt(np.mean(x * x))) if x.size else math.nan,
    }


def equivalent_square_wave_g(v0_mps: float, max_crush_m: float) -> float:
    """Equivalent square wave ESW = v0²/(2·C_m·g), in g (g = 9.80665 m/s²).

    The constant deceleration that stops a vehicle from ``v0`` within the maximum dynamic crush
    ``C_m`` (Huang 2002, ch. 2). 35 km/h and 0.5 m → 9.6 g (docs/method.md).
    """
    v0, cm = float(v0_mps), float(max_crush_m)
    if not (math.isfinite(v0) and math.isfinite(cm) and cm > 0.0):
        raise ValueError("equivalent_square_wave_g: need finite v0 and max_crush_m > 0")
    return v0 * v0 / (2.0 * cm * STANDARD_GRAVITY_MPS2)
