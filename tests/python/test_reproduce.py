"""``python -m nhtrack reproduce`` writes four PNGs and a summary that agrees with run()."""

import json
import subprocess
import sys

import numpy as np
import pytest

import nhtrack

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    proc = subprocess.run(
        [sys.executable, "-m", "nhtrack", "reproduce", "--out", str(out)],
        capture_output=True, text=True, check=True,
    )
    return out, proc.stdout


def test_writes_four_valid_pngs(reproduced):
    import matplotlib.image as mpimg

    out, _ = reproduced
    for i in range(1, 5):
        p = out / f"fig{i}.png"
        assert p.read_bytes()[:8] == PNG_MAGIC
        img = mpimg.imread(p)
        assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 300
        assert img.std() > 0.01  # not blank


def test_summary_agrees_with_run(reproduced, paper_traj):
    out, stdout = reproduced
    s = json.loads((out / "summary.json").read_text())
    direct = nhtrack.summary(paper_traj, scenario=nhtrack.Scenario.paper())
    assert nhtrack.Summary.from_dict(s) == direct  # the file reads back as the typed result
    assert s["final_error"] == direct.final_error.to_dict()
    assert s["settling_time"] == {"0.1": direct.settling_time[0.1], "0.01": direct.settling_time[0.01]}
    assert s["max_abs_tau"] == direct.max_abs_tau
    assert s["max_rbf_activation"] == pytest.approx(1.326e-3, rel=1e-3)
    assert direct.final_error.norm < 1e-3
    assert direct.settling_time[0.1] < direct.settling_time[0.01] < 10.0
    # the printed table carries the same numbers
    assert f"{s['max_abs_tau']:.3f}" in stdout
    assert f"{s['final_error']['norm']:.3e}" in stdout
    assert "fig4.png" in stdout


def test_t_end_option(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "nhtrack", "reproduce", "--out", str(tmp_path), "--t-end", "1"],
        capture_output=True, text=True, check=True,
    )
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["t_end"] == pytest.approx(1.0)
    assert s["records"] == 1001
    assert "1.000e" not in proc.stderr


def test_bad_option_is_a_clean_error(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "nhtrack", "reproduce", "--out", str(tmp_path), "--dt", "-1"],
        capture_output=True, text=True,
    )
    assert proc.returncode == 2
    assert "dt" in proc.stderr and "Traceback" not in proc.stderr


def test_settling_time_definition():
    t = np.arange(5.0)
    assert nhtrack.settling_time(t, np.array([1.0, 0.5, 0.05, 0.2, 0.01]), 0.1) == 4.0
    assert nhtrack.settling_time(t, np.array([0.01] * 5), 0.1) == 0.0
    assert nhtrack.settling_time(t, np.array([0.01, 0.01, 0.01, 0.01, 0.5]), 0.1) is None


@pytest.mark.parametrize("command", ["reproduce", "run"])
def test_without_matplotlib_the_numbers_are_written_and_it_succeeds(tmp_path, command):
    """No matplotlib: the numbers are written, stderr says what to install, exit code 0."""
    args = (["reproduce", "--t-end", "0.2"] if command == "reproduce" else ["run", "paper"])
    code = ("import runpy, sys; sys.modules['matplotlib'] = None; "  # import matplotlib fails
            f"sys.argv = ['nhtrack', *{args!r}, '--out', {str(tmp_path)!r}]; "
            "runpy.run_module('nhtrack', run_name='__main__', alter_sys=True)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert 'pip install "nhtrack[plot]"' in proc.stderr and "Traceback" not in proc.stderr
    written = "summary.json" if command == "reproduce" else "metrics.json"
    assert json.loads((tmp_path / written).read_text())
    assert not list(tmp_path.glob("*.png"))
