"""The diagnosis figures' data file (what the diagnosis node hands the replay): arrays and
plain values come back as they went in, and nothing in it needs pickle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crash_pipeline.report.figure_data import read_figure_data, write_figure_data


def _sample() -> dict:
    rng = np.random.default_rng(7)
    return {
        "residual": {"t_s": np.linspace(-0.01, 0.3, 31), "baseline_g": rng.normal(size=62),
                     "noise_sigma_g": np.full(31, 0.25),
                     "windows": [(0.012, 0.034, "onset", "accel_x"),
                                 (np.float64(0.1), 0.2, "rebound", "accel_y")]},
        "event": {"t_s": np.arange(5) / 1e4, "counts": np.arange(6, dtype=np.int32).reshape(2, 3),
                  "final_label": "kelvin + sensor_delay", "nan": float("nan")},
    }


def test_arrays_and_plain_values_come_back_as_written(tmp_path):
    pd = _sample()
    path = write_figure_data(tmp_path / "fig.npz", pd, "kelvin + sensor_delay")
    got, label = read_figure_data(path)
    assert label == "kelvin + sensor_delay"
    assert sorted(got) == sorted(pd)
    for section, values in pd.items():
        assert sorted(got[section]) == sorted(values)
        for key, value in values.items():
            if isinstance(value, np.ndarray):
                back = got[section][key]
                assert back.dtype == value.dtype and back.shape == value.shape
                assert np.array_equal(back, value), (section, key)
    # JSON gives lists for tuples, and the same floats (repr round trip), NaN included
    assert got["residual"]["windows"] == [list(w) for w in pd["residual"]["windows"]]
    assert got["event"]["final_label"] == pd["event"]["final_label"]
    assert math.isnan(got["event"]["nan"])
    assert [p.name for p in tmp_path.iterdir()] == ["fig.npz"]  # no temporary file left


def test_a_second_write_replaces_the_file(tmp_path):
    path = tmp_path / "fig.npz"
    write_figure_data(path, _sample(), "first")
    pd = {"event": {"t_s": np.zeros(3)}}
    write_figure_data(path, pd, "second")
    got, label = read_figure_data(path)
    assert label == "second" and sorted(got) == ["event"] and list(got["event"]) == ["t_s"]


def test_an_object_array_is_refused_both_ways(tmp_path):
    objects = np.array([{}, 1], dtype=object)
    with pytest.raises(TypeError, match="residual.bad"):
        write_figure_data(tmp_path / "w.npz", {"residual": {"bad": objects}}, "x")
    # a file holding one (numpy writes it with pickle) does not load: pickle is never used
    path = tmp_path / "r.npz"
    np.savez(path, __meta__=np.array('{"label": "x", "sections": {}}'),
             **{"event/bad": objects})
    with pytest.raises(ValueError, match="pickle"):
        read_figure_data(path)
