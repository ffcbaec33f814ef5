"""The compiled path of the planar contact model (core/native/planar.c, through ctypes).

:mod:`crash_pipeline.core.models.planar_contact` keeps the Python form as the reference and
calls these when the kernel is built and both corner laws are ones the kernel knows (the
Kelvin law or a :class:`~crash_pipeline.core.effects.force_law.ForceLaw`); the results are
the same floats (test/core/test_native_planar.py). The kernel writes its nodes into one table
and the output stage into one block of rows, so that each simulation converts few pointers.
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from crash_pipeline.core.effects.force_law import ForceLaw
from crash_pipeline.core.native import as_double_ptr

__all__ = ["NativeModel", "native_model", "nodes_native", "outputs_native"]

Array = NDArray[np.float64]

# the layouts of core/native/planar.c: law kinds, the run's io vector, why a run returned, a
# row of the node table (t, state, rhs, d_max) and the rows of the output block
_KIND_KELVIN, _KIND_FORCE_LAW = 0, 1
_IO_T, _IO_ST, _IO_NSTEPS, _IO_SIZE = 0, 1, 16, 18
_RUN_END, _RUN_CHECK = 0, 1
NODE_T, NODE_ST, NODE_F, NODE_DM, NODE_SIZE = 0, 1, 7, 14, 16
_OUT_PSI, _OUT_COS, _OUT_SIN, _OUT_TH, _OUT_SIZE = 2, 8, 9, 14, 23


@dataclass(frozen=True)
class NativeModel:
    """The kernel and its model arguments (vehicle, friction, both corner laws)."""

    lib: ctypes.CDLL
    args: tuple
    keep: tuple  # the arrays the pointers point into


def _law(law: Callable[[float, float, float], float]) -> tuple[int, Array] | None:
    kc = getattr(law, "kelvin_kc", None)
    if kc is not None:
        return _KIND_KELVIN, np.array(kc, dtype=np.float64)
    if isinstance(law, ForceLaw):
        return _KIND_FORCE_LAW, np.array(law.packed(), dtype=np.float64)
    return None


def native_model(lib: ctypes.CDLL, laws: tuple[Callable[[float, float, float], float], ...],
                 model: tuple[float, ...]) -> NativeModel | None:
    """The model as the kernel takes it; None when a law is a plain callable (the kernel
    knows the Kelvin law and :class:`ForceLaw`). ``model``: m, I_z, front corner (x, y), rear
    corner (x, y), mu, v_reg."""
    front, rear = (_law(law) for law in laws)
    if front is None or rear is None:
        return None
    veh = np.array(model, dtype=np.float64)
    args = (as_double_ptr(veh), ctypes.c_int(front[0]), as_double_ptr(front[1]),
            ctypes.c_int(rear[0]), as_double_ptr(rear[1]))
    return NativeModel(lib, args, (veh, front[1], rear[1]))


def _initial_capacity(t_end: float, h_max: float) -> int:
    """Nodes of the steps of h_max and a few split steps (the table grows if need be)."""
    return max(int(math.ceil(t_end / h_max)), 0) + 16


def nodes_native(
    nm: NativeModel,
    state0: list[float],
    corners: tuple[tuple[float, float], tuple[float, float]],
    h_max: float,
    t_end: float,
    reentry: Callable[..., float | None] | None,
) -> tuple[Array, int]:
    """``planar_contact._nodes_python`` in C: the node table (rows t, state, rhs, d_max) and
    the step count. The free flight's re-entry search ``reentry`` (numpy) stays in Python:
    the kernel stops for it and resumes at its instant."""
    io = np.zeros(_IO_SIZE)
    io[_IO_ST:_IO_ST + 6] = state0
    io_p = as_double_ptr(io)
    cap = max(_initial_capacity(t_end, h_max), 2)
    table = np.empty((cap, NODE_SIZE))
    table_p = as_double_ptr(table)
    n, jump = 0, math.nan
    status = ctypes.c_int(0)
    while True:
        if cap - n < 2:  # more nodes than steps of h_max (split steps): grow
            cap = 2 * cap
            table = np.concatenate([table[:n], np.empty((cap - n, NODE_SIZE))])
            table_p = as_double_ptr(table)
        n = nm.lib.planar_run(*nm.args, ctypes.c_double(h_max), ctypes.c_double(t_end),
                              ctypes.c_double(jump), io_p, ctypes.c_long(n),
                              ctypes.c_long(cap), table_p, ctypes.byref(status))
        jump = math.nan
        if status.value == _RUN_END:
            break
        if status.value == _RUN_CHECK and reentry is not None:
            t = float(io[_IO_T])
            t_next = reentry(io[_IO_ST:_IO_ST + 6].tolist(), corners, t, t_end, h_max)
            if t_next is None:
                t_next = t_end
            if t_next - t > h_max:
                jump = t_next
    return table[:n], int(io[_IO_NSTEPS])


def outputs_native(nm: NativeModel, table: Array, t_out: Array, mu: float) -> Array:
    """``planar_contact._sample``'s interpolation, corner forces and accelerations in C, from
    a node table of >= 2 rows: the rows X, Y, psi, vX, vY, r, d_max (2), cos psi, sin psi,
    penetration (2), normal force (2), tanh of the friction's argument (2), friction (2), body
    a_x, a_y, yaw acceleration, body v_x, v_y. cos, sin and tanh are numpy's, as in the
    reference (numpy's tanh is not the C library's)."""
    n = t_out.size
    t = np.ascontiguousarray(t_out, dtype=np.float64)
    out = np.empty((_OUT_SIZE, n))
    out_p = as_double_ptr(out)
    lib = nm.lib
    lib.planar_interpolate(ctypes.c_long(table.shape[0]), as_double_ptr(table), ctypes.c_long(n),
                           as_double_ptr(t), out_p)
    np.cos(out[_OUT_PSI], out=out[_OUT_COS])
    np.sin(out[_OUT_PSI], out=out[_OUT_SIN])
    lib.planar_corners(*nm.args, ctypes.c_long(n), out_p)
    if mu:
        np.tanh(out[_OUT_TH:_OUT_TH + 2], out=out[_OUT_TH:_OUT_TH + 2])
    lib.planar_accelerations(nm.args[0], ctypes.c_long(n), out_p)
    return out
