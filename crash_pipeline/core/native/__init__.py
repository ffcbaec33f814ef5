"""Compiled inner loops of the core (C, built with the package, called through ctypes).

Each ``*.c`` file here is built by ``setup.py`` into the extension ``_<name>`` of this package.
The Python functions they mirror stay in the core as the reference: ``kernel(name)`` is None
when the extension was not built (a source checkout used without ``pip install``) or when
``CRASH_PIPELINE_NATIVE=0`` (the differential tests run both), and the callers then run the
Python form. Results are the same floats either way (no fused multiply-add, same operation
order; the tests check it).
"""

from __future__ import annotations

import ctypes
import importlib.util
import os
from functools import cache
from typing import Any

import numpy as np

__all__ = ["ENV", "as_double_ptr", "enabled", "kernel"]

#: set to 0 to run the Python reference instead of the compiled kernels
ENV = "CRASH_PIPELINE_NATIVE"

_DOUBLE_P = ctypes.POINTER(ctypes.c_double)

#: the return types of the kernels' functions that return something other than int
RETURNS: dict[str, dict[str, type]] = {
    "contact1d": {"rk4_one_mass": ctypes.c_long, "rk4_two_masses": ctypes.c_long},
    "stepper": {"kelvin_contact": ctypes.c_long},
    "attitude": {"attitude_steps": ctypes.c_long},
    "planar": {"planar_run": ctypes.c_long},
}


def enabled() -> bool:
    """False when ``CRASH_PIPELINE_NATIVE=0`` asks for the Python reference."""
    return os.environ.get(ENV, "1") != "0"


@cache
def _load(name: str) -> ctypes.CDLL | None:
    spec = importlib.util.find_spec(f"{__name__}._{name}")
    if spec is None or not spec.origin:
        return None
    lib = ctypes.CDLL(spec.origin)
    for fn, restype in RETURNS.get(name, {}).items():
        getattr(lib, fn).restype = restype
    return lib


def kernel(name: str) -> ctypes.CDLL | None:
    """The compiled extension ``_<name>`` (None: use the Python reference)."""
    return _load(name) if enabled() else None


def as_double_ptr(a: np.ndarray) -> Any:
    """A C ``double *`` argument to a C-contiguous float64 array (no copy); it keeps the
    array alive while it is in use."""
    if a.dtype != np.float64 or not a.flags.c_contiguous:
        raise ValueError("as_double_ptr: need a C-contiguous float64 array")
    try:
        # a reference through the buffer protocol: ~7x cheaper than ndarray.ctypes, which
        # was a fifth of an objective evaluation's cost
        return ctypes.byref(ctypes.c_double.from_buffer(a))
    except (TypeError, ValueError):  # a read-only or empty array
        return a.ctypes.data_as(_DOUBLE_P)
