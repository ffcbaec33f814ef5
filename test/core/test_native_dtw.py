"""The compiled DTW of the ISO/TS 18571 rating (core/native/dtw.c) against its Python reference.

``iso18571._banded_dtw_reference`` (numpy, one anti-diagonal at a time) is the reference, itself
tested against a textbook dense DTW in test_iso18571.py. The C form must give the same path and
the same accumulated cost to the bit, on random curves of every length and band, with many exact
ties (integer-valued curves, constants) where only the tie rule decides the path.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crash_pipeline.core import iso18571, native

LIB = native.kernel("dtw")
needs_lib = pytest.mark.skipif(LIB is None, reason="extension not built (test_native_kernels.py)")


def _same_dtw(lib, x, y, band):
    """The kernel ``lib`` and the reference agree to the bit on (x, y, band)."""
    band = max(0, min(band, x.size - 1))
    compiled = iso18571._banded_dtw_native(lib, x, y, band)
    reference = iso18571._banded_dtw_reference(x, y, band)
    assert compiled is not None  # finite curves of moderate size: the trace-back stays inside
    for a, b in zip(compiled[:2], reference[:2], strict=True):
        assert a.dtype == b.dtype and np.array_equal(a, b)
    assert compiled[2] == reference[2]


@st.composite
def curve_pairs(draw):
    n = draw(st.integers(1, 100))
    kind = draw(st.sampled_from(["floats", "integers", "constant", "pulse"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if kind == "floats":  # magnitudes 1e-310 (subnormal) to 1e6
        x, y = (rng.normal(size=n) * 10.0 ** rng.uniform(-310.0, 6.0, n) for _ in range(2))
    elif kind == "integers":  # few values: exact ties everywhere
        x, y = (rng.integers(-2, 3, n).astype(float) for _ in range(2))
    elif kind == "constant":
        x, y = np.full(n, draw(st.floats(-5, 5))), np.full(n, draw(st.floats(-5, 5)))
    else:  # a crash-like pulse against a shifted, scaled and noisy copy
        i = np.arange(n)
        x = 100.0 * np.exp(-0.5 * ((i - 0.4 * n) / (0.08 * n + 1.0)) ** 2)
        y = draw(st.floats(0.5, 1.5)) * np.roll(x, draw(st.integers(-n // 4, n // 4)))
        y = y + rng.normal(0.0, draw(st.sampled_from([0.0, 0.1, 5.0])), n)
    band = draw(st.integers(-1, n + 2))
    return x, y, band


@needs_lib
@settings(max_examples=250, deadline=None)
@given(case=curve_pairs())
def test_compiled_dtw_is_the_reference(case):
    _same_dtw(LIB, *case)


@needs_lib
@pytest.mark.parametrize(("n", "band"), [(2000, 199), (3001, 0), (600, 599)])
def test_compiled_dtw_is_the_reference_on_long_curves(n, band):
    rng = np.random.default_rng(n)
    x = np.cumsum(rng.normal(size=n))
    _same_dtw(LIB, x, x[::-1] + rng.normal(0.0, 0.3, n), band)


@needs_lib
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(20, 400), shift=st.integers(-60, 60),
       scale=st.floats(0.5, 2.0), noise=st.sampled_from([0.0, 1.0, 20.0]))
def test_the_rating_is_the_same_either_way(seed, n, shift, scale, noise):
    # the whole rating through the public switch: every score and the shift equal
    rng = np.random.default_rng(seed)
    i = np.arange(n)
    t = 300.0 * np.exp(-0.5 * ((i - 0.4 * n) / (0.07 * n)) ** 2) + rng.normal(0.0, noise, n)
    c = scale * np.roll(t, shift) + rng.normal(0.0, noise, n)
    compiled = iso18571.iso18571_rating(t, c, 10_000.0)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(native.ENV, "0")
        reference = iso18571.iso18571_rating(t, c, 10_000.0)
    assert compiled == reference


def test_public_dtw_checks_its_input():
    with pytest.raises(ValueError, match="equal length"):
        iso18571.banded_dtw(np.zeros(5), np.zeros(4), 2)
    with pytest.raises(ValueError, match="equal length"):
        iso18571.banded_dtw(np.zeros(0), np.zeros(0), 2)
