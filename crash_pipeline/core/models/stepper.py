"""Streaming exact discretisation of the 1D Kelvin model: one batch of samples at a time."""

from __future__ import annotations

import ctypes
import math
from typing import TYPE_CHECKING

import numpy as np

from crash_pipeline.core.native import as_double_ptr, kernel

if TYPE_CHECKING:
    from crash_pipeline.core.models.kelvin1d import Kelvin1D

__all__ = ["KelvinStepper"]

_INT64_P = ctypes.POINTER(ctypes.c_int64)
_BOOL_P = ctypes.POINTER(ctypes.c_ubyte)


class KelvinStepper:
    """:meth:`Kelvin1D.simulate` one batch at a time (the node pipeline's model node).

    ``advance(t_batch)`` continues the exact discretisation from the state the previous batch
    left, so any split of a time base into consecutive batches gives bit for bit the response
    of one ``simulate`` call on the whole of it (``simulate`` is this class on one batch).
    The sample loop runs in C (core/native/stepper.c) when it is built; the Python loop below
    is its reference, and both give the same floats.
    """

    def __init__(self, model: Kelvin1D, v0_mps: float) -> None:
        self.model = model
        self.v0 = float(v0_mps)
        self._xs, self._vs, self._tc = 0.0, self.v0, 0.0
        self.max_crush_m = self.t_max_crush_s = math.nan
        self.t_separation_s = self.separation_velocity_mps = math.nan
        self._x_sep = math.nan
        self.separated = False
        self._last_t = -math.inf

    def advance(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Crush, velocity, force and contact flag at the (increasing) times ``t_s``."""
        mdl = self.model
        k, c = mdl.k_n_per_m, mdl.c_ns_per_m
        t = np.asarray(t_s, dtype=float)
        if t.size and t[0] <= self._last_t:
            raise ValueError("KelvinStepper.advance: times must continue increasing")
        n = t.size
        v0 = self.v0
        x = np.where(t >= 0.0, v0 * t, 0.0)  # force-free default; no crush before contact
        v = np.full(n, v0)
        f = np.zeros(n)
        con = np.zeros(n, bool)
        if n:
            self._last_t = float(t[-1])
        if k == 0.0 and c == 0.0:       # no element: nothing ever acts
            return x, v, f, con
        if self.separated:
            return self._free(t, x, v, f, con)
        idx = np.flatnonzero(t >= 0.0)
        lib = kernel("stepper")
        # the C loop takes the contact samples as one run (a time base, increasing)
        if lib is not None and idx.size and idx[-1] - idx[0] + 1 == idx.size:
            plan = self._plan(t[idx[0]:])
            if plan is not None:
                return self._advance_native(lib, plan, t, int(idx[0]), x, v, f, con)
        return self._advance_python(t, idx, x, v, f, con)

    def _advance_python(self, t, idx, x, v, f, con):
        """The sample loop in Python: the reference of ``stepper.c``."""
        mdl = self.model
        k, c = mdl.k_n_per_m, mdl.c_ns_per_m
        xs, vs, tc = self._xs, self._vs, self._tc
        for i in idx.tolist():
            h_total = float(t[i]) - tc
            nsub = 0 if h_total <= 0.0 else max(1, math.ceil(h_total / mdl._h_max))
            if nsub:
                hs = h_total / nsub
                p00, p01, p10, p11 = mdl._phi(hs)
                for _ in range(nsub):
                    xn = p00 * xs + p01 * vs
                    vn = p10 * xs + p11 * vs
                    if math.isnan(self.t_max_crush_s) and vs > 0.0 >= vn:
                        self._max_crush_in_step(xs, vs, tc, hs)
                    if mdl.unilateral and k * xn + c * vn <= 0.0:
                        self._separate_in_step(xs, vs, tc, hs)
                        break
                    xs, vs, tc = xn, vn, tc + hs
                tc = float(t[i])  # no drift from summing sub-steps
            if self.separated:
                self._xs, self._vs, self._tc = xs, vs, tc
                return self._free(t, x, v, f, con)
            x[i], v[i] = xs, vs
            f[i] = k * xs + c * vs
            con[i] = True
        self._xs, self._vs, self._tc = xs, vs, tc
        return x, v, f, con

    def _plan(self, tp: np.ndarray):
        """Sub-steps of the samples ``tp`` (all at t >= 0) as the Python loop takes them.

        The loop's clock ``tc`` is the latest sample time stepped to, i.e. the running maximum;
        the sub-step counts and lengths are the same float operations as in the loop. None when
        a time is not finite (the Python loop then raises as it always did).
        """
        mdl = self.model
        tc = np.maximum.accumulate(np.concatenate(([self._tc], tp[:-1])))
        h_total = tp - tc
        if not np.all(np.isfinite(h_total)):
            return None
        step = h_total > 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            nsub = np.where(step, np.maximum(1.0, np.ceil(h_total / mdl._h_max)), 0.0)
            hs = np.where(step, h_total / nsub, 0.0)
        return np.ascontiguousarray(tp), hs, nsub.astype(np.int64), step

    def _advance_native(self, lib, plan, t, i0, x, v, f, con):
        """The sample loop in C (core/native/stepper.c): the same floats as the Python loop."""
        mdl = self.model
        tp, hs, nsub, step = plan
        n = tp.size
        # Kelvin1D._phi per distinct sub-step, in the order the Python loop first asks for
        # them, so that its cache ends as after the loop (see _keep_phi_cache)
        h_step = hs[step]
        uniq, first, inv = np.unique(h_step, return_index=True, return_inverse=True)
        order = np.argsort(first, kind="stable")
        rank = np.empty_like(order)
        rank[order] = np.arange(order.size)
        h_first = uniq[order].tolist()
        cache0 = (dict(mdl._phi_cache), mdl._last_h, mdl._last_phi)
        table = np.array([mdl._phi(h) for h in h_first] or [(1.0, 0.0, 0.0, 1.0)])
        idx = np.zeros(n, np.int64)
        idx[step] = rank[inv]
        st = np.array([self._xs, self._vs, self._tc])
        ev = np.zeros(8)
        found = ctypes.c_int(0)
        end = lib.kelvin_contact(
            as_double_ptr(tp), as_double_ptr(hs), nsub.ctypes.data_as(_INT64_P),
            idx.ctypes.data_as(_INT64_P), as_double_ptr(table), ctypes.c_long(n),
            ctypes.c_double(mdl.k_n_per_m), ctypes.c_double(mdl.c_ns_per_m),
            ctypes.c_int(int(mdl.unilateral)), ctypes.c_int(int(math.isnan(self.t_max_crush_s))),
            as_double_ptr(st), as_double_ptr(x[i0:]), as_double_ptr(v[i0:]),
            as_double_ptr(f[i0:]), con[i0:].ctypes.data_as(_BOOL_P), ctypes.byref(found),
            as_double_ptr(ev))
        e = ev.tolist()
        if found.value:
            self._max_crush_in_step(*e[:4])
        n_step = int(np.count_nonzero(step[:end])) + (1 if end < n else 0)
        self._keep_phi_cache(cache0, h_first, first[order], n_step, h_step)
        self._xs, self._vs, self._tc = st.tolist()
        if end < n:
            self._separate_in_step(*e[4:])
            return self._free(t, x, v, f, con)
        return x, v, f, con

    def _keep_phi_cache(self, cache0, h_first, first_sorted, n_step, h_step):
        """Leave ``Kelvin1D._phi``'s cache as the Python loop does after ``n_step`` sub-steps.

        The table asked for every sample's sub-step; when the contact separated before the
        last, only those the loop reached may stay cached.
        """
        mdl = self.model
        reached = int(np.searchsorted(first_sorted, n_step, side="left"))
        if reached < len(h_first):
            mdl._phi_cache, mdl._last_h, mdl._last_phi = cache0
            for h in h_first[:reached]:
                mdl._phi(h)
        if n_step:
            mdl._phi(float(h_step[n_step - 1]))  # the loop's last request

    def _max_crush_in_step(self, xs: float, vs: float, tc: float, hs: float) -> None:
        """v crosses 0 inside the step from (xs, vs) at tc: the instant and the crush there."""
        mdl = self.model
        tau = mdl._root_in_step(lambda s: mdl._state_after(s, xs, vs)[1], hs)
        self.t_max_crush_s = tc + tau
        self.max_crush_m = mdl._state_after(tau, xs, vs)[0]

    def _separate_in_step(self, xs: float, vs: float, tc: float, hs: float) -> None:
        """F = k x + c v reaches 0 inside the step from (xs, vs) at tc: separation there."""
        mdl = self.model
        k, c = mdl.k_n_per_m, mdl.c_ns_per_m
        tau = mdl._root_in_step(
            lambda s: k * (st := mdl._state_after(s, xs, vs))[0] + c * st[1], hs)
        self.t_separation_s = tc + tau
        self._x_sep, self.separation_velocity_mps = mdl._state_after(tau, xs, vs)
        self.separated = True

    def _free(self, t, x, v, f, con):
        """After separation: free flight at the separation velocity."""
        rest = t >= self.t_separation_s
        x[rest] = self._x_sep + self.separation_velocity_mps * (t[rest] - self.t_separation_s)
        v[rest] = self.separation_velocity_mps
        return x, v, f, con
