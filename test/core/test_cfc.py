"""Tests of crash_pipeline.core.cfc against ISO 6487:2002 Annex A and its Figure 1 corridor.

The reference is ``annex_a_literal`` below: the Annex A pseudo-code transcribed loop by loop in
plain Python (lists, scalar arithmetic, the Annex's variable names), written independently of
the vectorised implementation.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.signal
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crash_pipeline.core.cfc import (
    CFC_CORRIDOR_HZ,
    CFC_DESIGN_HZ,
    CFC_F3DB_HZ,
    CFCFilter,
    CFCWarning,
    StreamingCFC,
    cfc_coefficients,
    cfc_filter,
    cfc_frequency_response,
    corridor_violations,
    iso6487_corridor,
)

# The Annex states F-3db for CFC 60 and 180 only.
ANNEX_F3DB = {60: 100.0, 180: 300.0}


def annex_a_literal(samples, sample_rate_hz, f_3db, pi=math.pi):
    """ISO 6487:2002 Annex A, transcribed literally (``SampleRate`` is the interval T in s).

    ``NumberOfAddPoints = 0,01 / SampleRate`` is stored in an integer; ``+ 1e-9`` keeps e.g.
    0.01 / (1/12500) = 124.99999999999999 at 125 (binary floating point).
    """
    SampleRate = 1.0 / sample_rate_hz  # noqa: N806 - the Annex's names, on purpose
    Samples = [float(v) for v in samples]  # noqa: N806
    NumberOfSamples = len(Samples)  # noqa: N806
    F6db = 1.25 * f_3db  # noqa: N806
    NumberOfAddPoints = int(0.01 / SampleRate + 1e-9)  # noqa: N806
    NumberOfAddPoints = min(max(NumberOfAddPoints, 100), NumberOfSamples - 1)  # noqa: N806
    IndexLastPoint = NumberOfSamples + 2 * NumberOfAddPoints - 1  # noqa: N806
    FilterTab = [0.0] * (IndexLastPoint + 1)  # noqa: N806

    for i in range(NumberOfAddPoints, NumberOfAddPoints + NumberOfSamples):
        FilterTab[i] = Samples[i - NumberOfAddPoints]
    for i in range(0, NumberOfAddPoints):
        FilterTab[NumberOfAddPoints - i - 1] = 2 * Samples[0] - Samples[i + 1]
        FilterTab[NumberOfSamples + NumberOfAddPoints + i] = (
            2 * Samples[NumberOfSamples - 1] - Samples[NumberOfSamples - i - 2])

    Wd = 2.0 * pi * F6db  # noqa: N806
    Wa = math.sin(Wd * SampleRate / 2.0) / math.cos(Wd * SampleRate / 2.0)  # noqa: N806
    b0 = Wa ** 2 / (1 + math.sqrt(2) * Wa + Wa ** 2)
    b1 = 2.0 * b0
    b2 = b0
    a1 = -2 * (Wa ** 2 - 1) / (1 + math.sqrt(2) * Wa + Wa ** 2)
    a2 = (-1 + math.sqrt(2) * Wa - Wa ** 2) / (1 + math.sqrt(2) * Wa + Wa ** 2)

    # filter forward
    y1 = 0
    for i in range(0, 10):
        y1 = y1 + FilterTab[i]
    y1 = y1 / 10.0
    x2 = 0.0
    x1 = FilterTab[0]
    x0 = FilterTab[1]
    FilterTab[0] = y1
    FilterTab[1] = y1
    for i in range(2, IndexLastPoint + 1):
        x2 = x1
        x1 = x0
        x0 = FilterTab[i]
        FilterTab[i] = (b0 * x0 + b1 * x1 + b2 * x2
                        + a1 * FilterTab[i - 1] + a2 * FilterTab[i - 2])

    # filter backward
    y1 = 0
    for i in range(IndexLastPoint, IndexLastPoint - 10, -1):
        y1 = y1 + FilterTab[i]
    y1 = y1 / 10.0
    x2 = 0.0
    x1 = FilterTab[IndexLastPoint]
    x0 = FilterTab[IndexLastPoint - 1]
    FilterTab[IndexLastPoint] = y1
    FilterTab[IndexLastPoint - 1] = y1
    for i in range(IndexLastPoint - 2, -1, -1):
        x2 = x1
        x1 = x0
        x0 = FilterTab[i]
        FilterTab[i] = (b0 * x0 + b1 * x1 + b2 * x2
                        + a1 * FilterTab[i + 1] + a2 * FilterTab[i + 2])

    for i in range(NumberOfAddPoints, NumberOfAddPoints + NumberOfSamples):
        Samples[i - NumberOfAddPoints] = FilterTab[i]
    return Samples


def rel_err(y, ref, x):
    return float(np.max(np.abs(np.asarray(y) - np.asarray(ref))) / np.max(np.abs(x)))


def make_signal(kind: str, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if kind == "random":
        return rng.standard_normal(n) * 20.0 + 3.0
    if kind == "steppy":  # piecewise constant, starting far from zero like a real channel
        return np.repeat(rng.uniform(-50.0, 50.0, n // 5 + 1), 5)[:n] - 14.0
    if kind == "pulse":
        t = np.arange(n) / 10_000.0
        return (-14.0 + 40.0 * np.exp(-((t - 0.08) / 0.02) ** 2) * np.sin(2 * np.pi * 30 * t)
                + rng.standard_normal(n))
    raise ValueError(kind)


@pytest.fixture(autouse=True)
def _no_stray_warnings():
    # Any CFCWarning a test does not expect is an error.
    with warnings.catch_warnings():
        warnings.simplefilter("error", CFCWarning)
        yield


# ------------------------------------------------------------------------------------------
# Annex A agreement
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("fs", [5000.0, 8000.0, 10000.0, 12500.0, 20000.0])
@pytest.mark.parametrize("n", [4, 12, 150, 3000])
@pytest.mark.parametrize("cfc", [60, 180])
@pytest.mark.parametrize("kind", ["random", "steppy"])
def test_matches_literal_annex(fs, n, cfc, kind):
    x = make_signal(kind, n, seed=n + int(fs) + cfc)
    ref = annex_a_literal(x, fs, ANNEX_F3DB[cfc])
    y = cfc_filter(x, fs, cfc)
    assert y.shape == x.shape
    assert rel_err(y, ref, x) <= 1e-12


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    x=st.lists(st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False),
               min_size=4, max_size=400),
    fs=st.floats(2000.0, 60000.0),
    cfc=st.sampled_from([60, 180]),
)
def test_property_matches_literal_annex(x, fs, cfc):
    x = np.array(x)
    ref = annex_a_literal(x, fs, ANNEX_F3DB[cfc])
    y = cfc_filter(x, fs, cfc)
    scale = max(float(np.max(np.abs(x))), 1e-300)
    assert float(np.max(np.abs(y - np.array(ref)))) <= 1e-12 * scale


def test_literal_reference_is_not_trivial():
    # The reference must see the start values: zero-initialised or SciPy-default filtfilt
    # differ from it at the start of a record that begins at -14.
    x = make_signal("pulse", 3000, seed=1)
    ref = np.array(annex_a_literal(x, 10000.0, 100.0))
    b, a = cfc_coefficients(10000.0, 60)
    assert np.max(np.abs(scipy.signal.filtfilt(b, a, x) - ref)) > 0.05
    zero_init = scipy.signal.lfilter(b, a, scipy.signal.lfilter(b, a, x)[::-1])[::-1]
    assert np.max(np.abs(zero_init - ref)) > 1.0
    # ... and the same coefficients agree in the middle of the record.
    mid = slice(1000, 2000)
    assert np.max(np.abs(scipy.signal.filtfilt(b, a, x)[mid] - ref[mid])) < 1e-9


def test_annex_rounded_pi_is_immaterial():
    x = make_signal("pulse", 3000, seed=2)
    ref = annex_a_literal(x, 10000.0, 100.0, pi=3.141592654)
    assert rel_err(cfc_filter(x, 10000.0, 60), ref, x) < 1e-8


def test_odd_sample_rate_add_points_round_safe():
    # 0.01·fs not integral: 123.456 -> 123 added points; must still agree with the Annex.
    x = make_signal("random", 500, seed=3)
    # Rates computed from an interval, e.g. 1/8e-5 = 12499.999999999998 Hz, still add 125.
    for fs in (12345.6, 12500.0, 11000.0, 1 / 8e-5, 1 / 2e-5, 1 / 4e-5):
        assert rel_err(cfc_filter(x, fs, 180), annex_a_literal(x, fs, 300.0), x) <= 1e-12


# ------------------------------------------------------------------------------------------
# signal properties
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("fs,cfc", [(10000.0, 60), (10000.0, 180), (20000.0, 60), (10000.0, 1000)])
def test_constant_passes_unchanged(fs, cfc):
    x = np.full(2000, -14.0)
    np.testing.assert_allclose(cfc_filter(x, fs, cfc), x, rtol=1e-12, atol=0)


def test_linear_ramp_passes_unchanged():
    # The anti-symmetric extension continues a straight line as itself, so only the start
    # values (10-sample means, not the ramp's steady state) leave a small, decaying transient.
    n, fs = 3000, 10000.0
    x = np.linspace(-3.0, 7.0, n)
    for cfc, tol in ((60, 1e-4), (180, 1e-8)):
        y = cfc_filter(x, fs, cfc)
        assert np.max(np.abs(y - x)) <= tol * 7.0
        assert np.max(np.abs(y - x)[n // 3: 2 * n // 3]) <= 1e-12 * 7.0
        # Without that extension (SciPy's 9-sample odd pad and lfilter_zi start) the ends are
        # far worse: the tolerance above is not loose.
        b, a = cfc_coefficients(fs, cfc)
        assert np.max(np.abs(scipy.signal.filtfilt(b, a, x) - x)) > 10 * tol * 7.0


def test_sine_amplitude_matches_frequency_response():
    # The filter itself, not just the formula: a 60 Hz sine at 10 kHz loses 0.45 dB.
    fs, f = 10000.0, 60.0
    t = np.arange(20000) / fs
    y = cfc_filter(np.sin(2 * np.pi * f * t), fs, 60)
    amp = np.max(np.abs(y[5000:15000]))
    gain_db = 20 * np.log10(amp)
    assert gain_db == pytest.approx(float(cfc_frequency_response(f, fs, 60)), abs=2e-3)


# ------------------------------------------------------------------------------------------
# design and frequency response
# ------------------------------------------------------------------------------------------
def test_design_frequencies():
    assert CFC_F3DB_HZ[60] == 100.0 and CFC_F3DB_HZ[180] == 300.0
    assert CFC_DESIGN_HZ[60] == 125.0 and CFC_DESIGN_HZ[180] == 375.0
    for cfc in (60, 180, 600, 1000):
        assert CFC_DESIGN_HZ[cfc] == pytest.approx(25.0 / 12.0 * cfc, rel=1e-12)
        # vs SAE J211's 2.0775·CFC: within 0.3 %
        assert 0 < CFC_DESIGN_HZ[cfc] / (2.0775 * cfc) - 1 < 0.003


@pytest.mark.parametrize("fs", [5000.0, 10000.0, 50000.0])
@pytest.mark.parametrize("cfc", [60, 180, 600, 1000])
def test_coefficients_equal_butter(fs, cfc):
    b, a = cfc_coefficients(fs, cfc)
    b_ref, a_ref = scipy.signal.butter(2, CFC_DESIGN_HZ[cfc], fs=fs)
    np.testing.assert_allclose(b, b_ref, rtol=1e-12)
    np.testing.assert_allclose(a, a_ref, rtol=1e-12, atol=1e-15)


def test_frequency_response_domain_facts():
    g = cfc_frequency_response([60.0, 100.0, 125.0], 10000.0, 60)
    assert g[0] == pytest.approx(-0.45, abs=0.005)
    assert g[1] == pytest.approx(-3.0, abs=0.05)
    assert g[2] == pytest.approx(-6.0206, abs=1e-3)
    g180 = cfc_frequency_response([180.0, 375.0], 10000.0, 180)
    assert g180[0] == pytest.approx(-0.45, abs=0.01)
    assert g180[1] == pytest.approx(-6.0206, abs=1e-3)
    assert cfc_frequency_response(np.array([[0.0]]), 10000.0, 60).shape == (1, 1)


# ------------------------------------------------------------------------------------------
# corridor
# ------------------------------------------------------------------------------------------
def test_corridor_geometry():
    for cfc, (f_h, f_n) in CFC_CORRIDOR_HZ.items():
        f = np.array([0.05, 0.5 * f_h, f_h * (1 - 1e-6), f_h, f_n, 1.01 * f_n, 2 * f_n,
                      4 * f_n, 100 * f_n])
        lower, upper = iso6487_corridor(f, cfc)
        np.testing.assert_allclose(lower[:6], [-0.5, -0.5, -0.5, -1.0, -4.0, -np.inf])
        assert np.all(np.isneginf(lower[5:]))
        np.testing.assert_allclose(upper, [0.5, 0.5, 0.5, 0.5, 0.5,
                                           0.5 - 9 * np.log2(1.01), -8.5, -32.5, -40.0])
    assert CFC_CORRIDOR_HZ[1000] == (1000.0, 1650.0)
    assert CFC_CORRIDOR_HZ[600] == (600.0, 1000.0)


@pytest.mark.parametrize("cfc,fs", [(c, r) for c in (60, 180)
                                    for r in (5000.0, 10000.0, 12500.0, 20000.0, 50000.0)]
                         + [(600, r) for r in (6000.0, 10000.0, 20000.0, 50000.0)]
                         + [(1000, r) for r in (10000.0, 20000.0, 50000.0)])
def test_inside_corridor(cfc, fs):
    assert corridor_violations(fs, cfc) == []


def test_corridor_catches_wrong_design():
    # Passing F_H-like 100 Hz as the class (design 208 Hz) is a known mistake: the response
    # then stays too high above F_N of CFC 60 and leaves its corridor.
    fs = 10000.0
    f = np.geomspace(1.0, 4000.0, 2000)
    b, a = scipy.signal.butter(2, 25.0 / 12.0 * 100.0, fs=fs)
    _, h = scipy.signal.freqz(b, a, worN=f, fs=fs)
    gain = 20 * np.log10(np.abs(h) ** 2)
    lower, upper = iso6487_corridor(f, 60)
    assert np.any(gain > upper)
    # The correct design for the same rate is inside on the same grid.
    good = cfc_frequency_response(f, fs, 60)
    assert np.all((good >= lower) & (good <= upper))


def test_corridor_violations_near_nyquist():
    # Design frequency just below Nyquist: the response no longer falls fast enough.
    with pytest.warns(CFCWarning):
        bad = corridor_violations(4500.0, 1000)
        assert bad and all(v.gain_db > v.upper_db or v.gain_db < v.lower_db for v in bad)
        cfc_filter(np.zeros(200), 4500.0, 1000)


# ------------------------------------------------------------------------------------------
# warnings and errors
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("cfc,fs", [(180, 1000.0), (60, 500.0), (600, 5000.0), (1000, 6000.0)])
def test_warns_below_ten_f_h(cfc, fs):
    with pytest.warns(CFCWarning, match="10·F_H"):
        cfc_filter(np.zeros(200), fs, cfc)
    with pytest.warns(CFCWarning, match="10·F_H"):
        StreamingCFC(fs, cfc)


def test_no_warning_at_ten_f_h():
    # the autouse fixture turns any CFCWarning into an error
    cfc_filter(np.zeros(200), 1800.0, 180)
    cfc_filter(np.zeros(200), 10000.0, 1000)


@pytest.mark.parametrize("cfc", [0, 100, 1001, 60.5, True, "60"])
def test_unknown_class(cfc):
    with pytest.raises(ValueError, match="class"):
        cfc_filter(np.zeros(20), 10000.0, cfc)


@pytest.mark.parametrize("cfc,fs", [(1000, 4000.0), (1000, 4166.0), (60, 250.0), (180, 700.0)])
def test_design_at_or_above_nyquist(cfc, fs):
    with pytest.raises(ValueError, match="Nyquist"):
        cfc_filter(np.zeros(20), fs, cfc)
    with pytest.raises(ValueError, match="Nyquist"):
        cfc_coefficients(fs, cfc)


@pytest.mark.parametrize("bad", [[], [1.0], [1.0, 2.0], [1.0, 2.0, 3.0]])
def test_too_short(bad):
    with pytest.raises(ValueError, match="at least 4"):
        cfc_filter(bad, 10000.0, 60)


def test_bad_inputs():
    with pytest.raises(ValueError, match="non-finite"):
        cfc_filter([0.0, 1.0, np.nan, 2.0, 3.0], 10000.0, 60)
    with pytest.raises(ValueError, match="real"):
        cfc_filter(np.ones(10, dtype=complex), 10000.0, 60)
    with pytest.raises(ValueError, match="sample_rate"):
        cfc_filter(np.ones(10), -1.0, 60)
    with pytest.raises(ValueError, match="axis"):
        cfc_filter(np.ones((3, 10)), 10000.0, 60, axis=2)


# ------------------------------------------------------------------------------------------
# N-D input
# ------------------------------------------------------------------------------------------
def test_two_d_along_axis():
    rng = np.random.default_rng(5)
    x = rng.standard_normal((3, 700)) * 10
    rows = np.stack([cfc_filter(r, 10000.0, 180) for r in x])
    np.testing.assert_array_equal(cfc_filter(x, 10000.0, 180), rows)
    np.testing.assert_array_equal(cfc_filter(x.T, 10000.0, 180, axis=0), rows.T)
    # rows are independent: each matches the literal Annex
    for r, y in zip(x, rows, strict=True):
        assert rel_err(y, annex_a_literal(r, 10000.0, 300.0), r) <= 1e-12
    x3 = rng.standard_normal((2, 500, 3))
    y3 = cfc_filter(x3, 10000.0, 60, axis=1)
    assert y3.shape == x3.shape
    np.testing.assert_array_equal(y3[1, :, 2], cfc_filter(x3[1, :, 2], 10000.0, 60))


# ------------------------------------------------------------------------------------------
# streaming
# ------------------------------------------------------------------------------------------
STREAM_TOL = 1e-6  # the documented bound, relative to max|x|


def run_stream(stream: StreamingCFC, x: np.ndarray, block: int) -> np.ndarray:
    n = x.shape[-1]
    parts = []
    for i in range(0, n, block):
        out = stream.push(x[..., i:i + block])
        parts.append(out)
        assert stream.pending_samples <= stream.latency_samples
    parts.append(stream.flush())
    return np.concatenate(parts, axis=-1)


@pytest.mark.parametrize("cfc", [60, 180])
@pytest.mark.parametrize("block,n", [(1, 4000), (7, 12000), (100, 33008), (10000, 33008)])
def test_stream_matches_whole_record(cfc, block, n):
    fs = 10000.0
    stream = StreamingCFC(fs, cfc)
    for kind in ("pulse", "steppy"):
        x = make_signal(kind, n, seed=block + cfc)
        y = run_stream(stream, x, block)
        assert y.shape == x.shape
        ref = cfc_filter(x, fs, cfc)
        assert rel_err(y, ref, x) <= STREAM_TOL
        # the tail released by flush() is the whole-record result
        tail = slice(n - stream.window_samples, n)
        assert rel_err(y[tail], ref[tail], x) <= 1e-13


def test_stream_window_start_is_a_ramp_fit():
    # The backward window starts from the straight line through its last two forward values.
    # That is a real approximation (the error is not zero), yet on a smooth signal it is ~10x
    # closer than starting from zero or from a constant's steady state (~1e-9 here).
    t = np.arange(20000) / 10000.0
    x = (-14.0 + 40.0 * np.exp(-((t - 0.08) / 0.02) ** 2) * np.sin(2 * np.pi * 30 * t)
         + 5.0 * np.sin(2 * np.pi * 7 * t))
    for cfc in (60, 180):
        err = rel_err(run_stream(StreamingCFC(10000.0, cfc), x, 100),
                      cfc_filter(x, 10000.0, cfc), x)
        assert 0 < err < 4e-10


def test_stream_latency_is_honest_and_tight():
    stream = StreamingCFC(10000.0, 180)
    lat = stream.latency_samples
    assert lat == stream.window_samples + stream.hop_samples - 1
    x = make_signal("random", 3000, seed=11)
    returned, attained = 0, False
    for i, v in enumerate(x, start=1):
        returned += stream.push(np.array([v])).size
        assert returned >= i - lat
        attained |= returned == i - lat
    assert attained
    assert returned + stream.flush().size == x.size


def test_stream_short_record_is_exact():
    # fewer than NumberOfAddPoints + 1 samples: filtered whole at flush (Annex N - 1 cap)
    x = make_signal("random", 60, seed=12)
    stream = StreamingCFC(10000.0, 60)
    y = run_stream(stream, x, 7)
    np.testing.assert_array_equal(y, cfc_filter(x, 10000.0, 60))
    assert stream.flush().size == 0  # reset, nothing left
    with pytest.raises(ValueError, match="at least 4"):
        stream.push([1.0, 2.0])
        stream.flush()


def test_stream_two_d_and_reuse():
    rng = np.random.default_rng(13)
    x = rng.standard_normal((3, 5000)) * 10 - 14
    stream = StreamingCFC(10000.0, 180, hop_samples=50)
    ref = cfc_filter(x, 10000.0, 180)
    for block in (33, 1000):  # the same object, reused after flush
        y = run_stream(stream, x, block)
        assert y.shape == x.shape
        assert rel_err(y, ref, x) <= STREAM_TOL
    with pytest.raises(ValueError, match="channels"):
        stream.push(np.zeros((3, 10)))
        stream.push(np.zeros((2, 10)))


@pytest.mark.parametrize("block", [100, 2000])
def test_cfc_bank_small_blocks_release_every_block_and_equal_the_record_filter(block):
    """The node's bank of filters: with blocks smaller than a filter's window, every block
    out carries samples once the look-ahead is filled (a hop of one block; with the default
    hop, CFC 60 at 10 kHz released 687 samples every ~7th 100-sample block), and the stream
    still equals the whole-record filter."""
    from crash_pipeline.core.streaming import CFCBank

    fs = 10_000.0
    rng = np.random.default_rng(3)
    t = np.arange(12_000) / fs
    x = np.vstack([300.0 * np.exp(-((t - 0.3) / 0.03) ** 2) + rng.normal(0.0, 2.0, t.size),
                   np.cumsum(rng.normal(0.0, 1.0, t.size))])
    bank = CFCBank(fs, (180, 60), 2, block_samples=block)
    outs = [bank.push(x[:, i:i + block]) for i in range(0, t.size, block)]
    sizes = [o[60].shape[1] for o in outs]
    tail = bank.flush()
    if block < 687:
        first = next(i for i, n in enumerate(sizes) if n)
        assert all(n == block for n in sizes[first + 1:])       # one block out per block in
        assert first * block < 1373                             # shorter look-ahead
    for cfc in (180, 60):
        got = np.concatenate([o[cfc] for o in outs] + [tail[cfc]], axis=1)
        want = cfc_filter(x, fs, cfc, axis=-1)
        assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(x))


@pytest.mark.parametrize("tol", [None, 2e-7, 1e-15])
@pytest.mark.parametrize("cfc", [60, 180, 600, 1000])
def test_window_samples_is_the_streaming_filter_s_own(cfc, tol):
    from crash_pipeline.core.cfc_streaming import window_samples

    fs = 10_000.0
    built = StreamingCFC(fs, cfc) if tol is None else StreamingCFC(fs, cfc, decay_tolerance=tol)
    assert window_samples(fs, cfc, tol) == built.window_samples


@pytest.mark.parametrize("fs,cfc", [(10_000.0, 60), (10_000.0, 180), (20_000.0, 1000),
                                    (5_000.0, 60)])
@pytest.mark.parametrize("n", [4, 11, 150, 3_001])
def test_designed_filter_gives_cfc_filters_floats(fs, cfc, n):
    """``CFCFilter`` (designed once, for the fits' objectives) and ``cfc_filter`` agree to the
    bit, on one record and on rows of records."""
    rng = np.random.default_rng(n)
    x = np.cumsum(rng.normal(size=(3, n)), axis=1) + 5.0
    designed = CFCFilter(fs, cfc)
    np.testing.assert_array_equal(designed(x[0]), cfc_filter(x[0], fs, cfc))
    np.testing.assert_array_equal(designed(x), cfc_filter(x, fs, cfc))
    assert designed(x[0]).shape == (n,) and designed(x).shape == (3, n)


def test_designed_filter_refuses_what_cfc_filter_refuses():
    designed = CFCFilter(10_000.0, 60)
    for bad in (np.array([1.0, np.nan, 2.0, 3.0, 4.0]), np.array([0.0, 1.0, np.inf, 2.0, 1.0])):
        with pytest.raises(ValueError, match="non-finite"):
            designed(bad)
    with pytest.raises(ValueError, match="at least 4"):
        designed(np.ones(3))
    with pytest.raises(ValueError, match="unknown channel frequency class"):
        CFCFilter(10_000.0, 100)
