"""The compiled second-order section (core/native/biquad.c) against scipy.signal.lfilter, the
reference it mirrors: the same floats, and the CFC filter the same with and without it."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

from crash_pipeline.core import cfc, native
from crash_pipeline.core.cfc import cfc_coefficients, cfc_filter, second_order_filter

LIB = native.kernel("biquad")
pytestmark = pytest.mark.skipif(LIB is None, reason="extension not built")


@settings(max_examples=40, deadline=None)
@given(cls=st.sampled_from([60, 180, 600, 1000]), fs=st.sampled_from([1e4, 2e4, 5e4]),
       rows=st.integers(1, 4), n=st.integers(1, 3000), seed=st.integers(0, 2**31))
def test_equals_lfilter_to_the_bit(cls, fs, rows, n, seed) -> None:
    b, a = cfc_coefficients(fs, cls)
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(rows, n)) * rng.uniform(1e-3, 1e3)
    zi = rng.normal(size=(rows, 2))
    y_ref, z_ref = scipy.signal.lfilter(b, a, x, axis=-1, zi=zi)
    y, z = second_order_filter(b, a, x, zi)
    assert np.array_equal(y, y_ref) and np.array_equal(z, z_ref)
    # a non-contiguous view (the backward pass runs on a reversed one) and a shared state
    y2, _ = second_order_filter(b, a, x[:, ::-1], np.zeros(2))
    assert np.array_equal(y2, scipy.signal.lfilter(b, a, x[:, ::-1], axis=-1,
                                                   zi=np.zeros((rows, 2)))[0])


@settings(max_examples=60, deadline=None)
@given(cls=st.sampled_from([60, 180, 600, 1000]), fs=st.sampled_from([1e4, 12500.0, 2e4, 5e4]),
       rows=st.integers(1, 3), n=st.one_of(st.integers(4, 14), st.integers(15, 3000)),
       seed=st.integers(0, 2**31))
def test_the_fused_annex_filter_is_its_python_form_to_the_bit(cls, fs, rows, n, seed) -> None:
    # annex_filter_rows (extension, both passes, the 10-sample start means in numpy's
    # summation order) against cfc._annex_filter_2d step by step with lfilter
    b, a = cfc_coefficients(fs, cls)
    rng = np.random.default_rng(seed)
    x = (rng.normal(size=(rows, n)) * rng.uniform(1e-3, 1e3)).cumsum(axis=1)
    nadd = cfc._n_add_points(fs, n)
    fused = cfc._annex_filter_2d(x, b, a, nadd)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(native.ENV, "0")
        reference = cfc._annex_filter_2d(x, b, a, nadd)
    assert fused.shape == (rows, n)
    assert np.array_equal(fused, reference)


def test_cfc_filter_is_the_same_without_the_kernel(monkeypatch) -> None:
    x = np.random.default_rng(3).normal(size=(3, 4321)).cumsum(axis=1)
    with_kernel = cfc_filter(x, 10000.0, 60)
    monkeypatch.setenv(native.ENV, "0")
    assert native.kernel("biquad") is None
    assert np.array_equal(cfc_filter(x, 10000.0, 60), with_kernel)


def test_frequency_response_equals_freqz() -> None:
    for fs, cls in [(1e4, 60), (1e4, 180), (2e4, 600), (5e4, 1000)]:
        b, a = cfc_coefficients(fs, cls)
        f = np.linspace(0.0, fs / 2, 2001)
        _, h = scipy.signal.freqz(b, a, worN=f, fs=fs)
        ref = 20.0 * np.log10(np.abs(h) ** 2)
        got = cfc.cfc_frequency_response(f, fs, cls)
        # equal where it means something; below -150 dB both are rounding (the zeros at fs/2)
        audible = ref > -150.0
        assert audible.sum() > 1000
        np.testing.assert_allclose(got[audible], ref[audible], rtol=0, atol=1e-9)
