"""core.butterworth against SciPy's own design and zero-phase filter (the independent truth)."""

import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

from crash_pipeline.core.butterworth import butter2, filtfilt, steady_state


@pytest.mark.parametrize("btype, cutoff_hz, fs", [("low", 13.0, 10_000.0), ("high", 30.0, 10_000.0),
                                                 ("low", 300.0, 1_000.0), ("high", 5.0, 20_000.0)])
def test_design_equals_scipy_butter(btype, cutoff_hz, fs):
    b, a = butter2(cutoff_hz, fs, btype)
    sos = butter(2, cutoff_hz, btype=btype, fs=fs, output="sos")[0]
    np.testing.assert_allclose(b, sos[:3], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(a, sos[3:], rtol=1e-12, atol=1e-15)


def test_steady_state_is_a_steps_state():
    from scipy.signal import lfilter_zi

    b, a = butter2(30.0, 10_000.0, "high")
    np.testing.assert_allclose(steady_state(b, a), lfilter_zi(b, a), rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize("padlen, kwargs", [(None, {}), (0, {"padtype": None}),
                                            (40, {"padlen": 40})])
@pytest.mark.parametrize("btype, cutoff_hz", [("low", 13.0), ("high", 30.0)])
def test_filtfilt_equals_sosfiltfilt(btype, cutoff_hz, padlen, kwargs):
    rng = np.random.default_rng(7)
    t = np.arange(4000) / 10_000.0
    x = 50.0 * np.sin(2 * np.pi * 8.0 * t) + np.cumsum(rng.normal(size=t.size))
    sos = butter(2, cutoff_hz, btype=btype, fs=10_000.0, output="sos")
    want = sosfiltfilt(sos, x, **kwargs)
    got = filtfilt(*butter2(cutoff_hz, 10_000.0, btype), x, padlen)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-10 * np.max(np.abs(want)))


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="Nyquist"):
        butter2(6_000.0, 10_000.0)
    with pytest.raises(ValueError, match="btype"):
        butter2(10.0, 10_000.0, "band")
    with pytest.raises(ValueError, match="longer than the padding"):
        filtfilt(*butter2(10.0, 10_000.0), np.ones(5))
