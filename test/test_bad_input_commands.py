"""Bad input through the commands: analyze and replay give one line and exit 2, leave nothing
that looks complete; implausible data (g instead of m/s², too low a rate, clipping) is caught."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from crash_pipeline import read_test
from crash_pipeline.cli import main
from crash_pipeline.io.bag_writer import write_test_bag

ROOT = Path(__file__).resolve().parents[1]
POLE = ROOT / "bags" / "pole_35kmh"
EXE = Path(sys.executable).with_name("crash-pipeline")
G = 9.80665


@pytest.fixture(scope="module")
def pole():
    return read_test(POLE)


def _write(path: Path, test, *, acc1=None, acc2=None, every: int = 1) -> Path:
    stamps = test.start_stamp_ns + np.round(test.t_s * 1e9).astype(np.int64)
    acc1 = test.accel1_mps2 if acc1 is None else acc1
    acc2 = test.accel2_mps2 if acc2 is None else acc2
    gyro = np.nan_to_num(test.gyro_radps)
    return write_test_bag(path, stamps_ns=stamps[::every], accel1_mps2=acc1[::every],
                          accel2_mps2=acc2[::every], gyro_radps=gyro[::every],
                          params=test.params)


@pytest.fixture(scope="module")
def bad_bags(tmp_path_factory, pole):
    tmp = tmp_path_factory.mktemp("badcmd")
    return {
        "g units": (_write(tmp / "in_g", pole, acc1=pole.accel1_mps2 / G,
                           acc2=pole.accel2_mps2 / G), "looks like g, not m/s²"),
        "rate too low": (_write(tmp / "slow", pole, every=20),
                         "sample rate 500 Hz is too low for CFC"),
        "missing path": (tmp / "nothing_here", "no such file or directory"),
    }


@pytest.mark.parametrize("command", ["analyze", "diagnose"])
@pytest.mark.parametrize("case", ["g units", "rate too low", "missing path"])
def test_analyze_and_diagnose_refuse(case, command, bad_bags, tmp_path, capsys):
    bag, fragment = bad_bags[case]
    out = tmp_path / "out"
    assert main([command, str(bag), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and fragment in err[0] and "Traceback" not in err[0]
    assert not (out / "report.json").exists()


@pytest.mark.parametrize("case", ["g units", "rate too low", "missing path"])
def test_replay_refuses_and_leaves_nothing(case, bad_bags, tmp_path):
    bag, fragment = bad_bags[case]
    out = tmp_path / "out"
    proc = subprocess.run([str(EXE), "replay", str(bag), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and fragment in lines[0]
    assert not (out / "report.json").exists() and not (out / "results.mcap").exists()


def test_clipped_accelerometer_is_a_warning_with_its_span(tmp_path, pole, capsys):
    clipped = pole.accel1_mps2.copy()
    clipped[:, 0] = np.maximum(clipped[:, 0], -20 * G)
    bag = _write(tmp_path / "clip", pole, acc1=clipped)
    out = tmp_path / "out"
    assert main(["analyze", str(bag), "--out", str(out), "--no-plots"]) == 0
    err = capsys.readouterr().err
    assert "accel1_x_mps2 clipped at -20.00 g" in err and "from t = " in err
    import json

    notes = json.loads((out / "report.json").read_text())["notes"]
    assert any("clipped" in n for n in notes)


def test_sample_bags_pass_the_plausibility_checks(capsys):
    for name in ("pole_35kmh", "oblique_104kmh_20deg"):
        from crash_pipeline.workflow.analysis import analyze_signals

        a = analyze_signals(read_test(ROOT / "bags" / name))
        assert not [n for n in a.notes if "clipped" in n]


def test_extra_unknown_topics_are_ignored(tmp_path, bag_copier):
    """the bag format: a bag may carry other topics; the analysis is the same as without them
    (the kinematics are compared: no diagnosis needed)."""
    import json

    def notes(i, _t):
        return [("/diagnostics_text", f"note {i}"), ("/crash/notes", f"note {i}")] \
            if i % 5000 == 0 else []

    dst = bag_copier(POLE, tmp_path / "extra", every=notes)
    reports = {}
    for bag in (POLE, dst):
        out = tmp_path / f"out_{bag.name}"
        assert main(["analyze", str(bag), "--out", str(out), "--no-plots", "--no-diagnose"]) == 0
        report = json.loads((out / "report.json").read_text())
        assert "diagnosis" not in report   # --no-diagnose
        reports[bag.name] = report["kinematics"]
    assert reports["extra"]["max_crush_m"] == reports[POLE.name]["max_crush_m"]
    assert reports["extra"] == reports[POLE.name]


def test_g_check_passes_a_redirected_oblique_test_and_refuses_it_in_g(tmp_path):
    """A car redirected by a barrier loses little speed along body x: the check must use the
    planar velocity change, so the valid oblique sample passes and the same record in g not."""
    from crash_pipeline.errors import CrashInputError
    from crash_pipeline.workflow.analysis import analyze_signals

    oblique = read_test(ROOT / "bags" / "oblique_104kmh_20deg")
    a = analyze_signals(oblique, pulse_fits=False)
    assert a.kinematics.max_crush_m > 0.0
    in_g = _write(tmp_path / "oblique_in_g", oblique, acc1=oblique.accel1_mps2 / G,
                  acc2=oblique.accel2_mps2 / G)
    with pytest.raises(CrashInputError, match="looks like g, not m/s²"):
        analyze_signals(read_test(in_g), pulse_fits=False)


def test_importer_refuses_an_existing_output_with_one_line(tmp_path, capsys):
    header = ROOT / "test" / "data" / "nhtsa_7292" / "v07292.EV5.txt"
    out = tmp_path / "n7292"
    assert main(["import-ev5", str(header), str(out)]) == 0
    capsys.readouterr()
    assert main(["import-ev5", str(header), str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "exists already" in err[0] and str(out) in err[0]
