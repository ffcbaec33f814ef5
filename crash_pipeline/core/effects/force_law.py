"""The scalar contact force law F(x, v, x_max) that the force effects parameterise.

Loading along the envelope k x (+ k2 (x - x_h)+ when hardening), a smooth onset over
``onset_m`` if given, damping c v + c2 v|v|; below the maximum crush x_m the elastic part
unloads along F_m ((x - x_p)/(x_m - x_p))^n, either from the slope ``k_u`` at x_m
(x_m - x_p = n F_m / k_u) or from the permanent set ``phi`` = x_p / x_m. No tension: F >= 0.

The same law is compiled in ``core/native/force_law.h`` (the simulations' inner loops); this
Python form is its reference, and the differential tests hold the two equal.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["ForceLaw", "ForceLawFn", "force_law"]

#: any force law as a plain callable F(x, v, x_m) -> N
ForceLawFn = Callable[[float, float, float], float]


@dataclass(frozen=True)
class ForceLaw:
    """F(x, v, x_m) >= 0 with the parameters the compiled kernels take (``packed``)."""

    k: float
    c: float
    c2: float = 0.0
    x_h: float = 0.0
    k2: float = 0.0
    k_u: float | None = None
    n: float = 1.0
    onset_m: float = 0.0
    phi: float | None = None

    def packed(self) -> tuple[float, ...]:
        """The parameters in the order of ``core/native/force_law.h`` (NaN = not given)."""
        return (self.k, self.c, self.c2, self.x_h, self.k2,
                math.nan if self.k_u is None else self.k_u, self.n, self.onset_m,
                math.nan if self.phi is None else self.phi)

    def _onset(self, x: float) -> float:
        x_on = self.onset_m
        if x >= x_on:
            return 1.0
        u = x / x_on
        return u * u * (3.0 - 2.0 * u)

    def envelope(self, x: float) -> float:
        """The loading curve (elastic part of the force on first loading)."""
        f = self.k * x
        if self.k2 > 0.0 and x > self.x_h:
            f += self.k2 * (x - self.x_h)
        return f * self._onset(x) if self.onset_m > 0.0 else f

    def __call__(self, x: float, v: float, xm: float) -> float:
        if x < 0.0 or (x == 0.0 and v <= 0.0):
            return 0.0
        s = self._onset(x) if self.onset_m > 0.0 else 1.0
        k_u, phi, n = self.k_u, self.phi, self.n
        if (k_u is not None or phi is not None) and x < xm:
            f_m = self.envelope(xm)
            d = (1.0 - phi) * xm if phi is not None else n * f_m / k_u  # type: ignore[operator]
            if d > xm:
                d = xm
            if d <= 0.0:
                return 0.0
            u = (x - (xm - d)) / d
            if u <= 0.0:
                return 0.0          # below the permanent crush: no longer touching
            f_el = f_m * (u if n == 1.0 else u ** n)
        else:
            f_el = self.envelope(x)
        f = f_el + s * (self.c * v + self.c2 * v * abs(v))
        return f if f > 0.0 else 0.0


def force_law(k: float, c: float, *, c2: float = 0.0, x_h: float = 0.0, k2: float = 0.0,
              k_u: float | None = None, n: float = 1.0, onset_m: float = 0.0,
              phi: float | None = None) -> ForceLaw:
    """The force law F(x, v, x_m) >= 0 (module docstring)."""
    return ForceLaw(float(k), float(c), float(c2), float(x_h), float(k2),
                    None if k_u is None else float(k_u), float(n), float(onset_m),
                    None if phi is None else float(phi))
