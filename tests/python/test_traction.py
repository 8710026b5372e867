"""The tyre friction a run needs, per wheel, against a numpy restatement; the CLI's warning."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import nhtrack

ROOT = Path(__file__).resolve().parents[2]


def numpy_need(traj, mass, radius):
    lateral = mass * traj.v[:, 0] * traj.v[:, 1] / 2
    mu = np.hypot(traj.tau_applied / radius, lateral[:, None]) / (mass * 9.81 / 2)
    return mu.max(axis=0), traj.t[mu.argmax(axis=0)]


@pytest.mark.parametrize("scenario", [
    nhtrack.Scenario.paper(),
    nhtrack.Scenario.from_toml(ROOT / "scenarios" / "feasible.toml"),
    nhtrack.Scenario.paper().with_values({"robot.mass": 2.0, "robot.wheel_radius": 0.2}),
])
def test_friction_needed_matches_numpy(scenario):
    traj = nhtrack.run_scenario(scenario)
    f = nhtrack.friction_needed(traj, scenario)
    peaks, times = numpy_need(traj, scenario.get("robot.mass"), scenario.get("robot.wheel_radius"))
    for i in range(2):
        assert f.wheels[i].peak == pytest.approx(peaks[i], rel=1e-12)
        assert f.wheels[i].time == times[i]
    assert f.peak == max(peaks)
    # the same numbers from the metrics and from a batch
    assert nhtrack.metrics(traj, scenario=scenario).friction_needed == f
    rows = nhtrack.run_batch([scenario])
    assert rows["friction_needed_1"][0] == pytest.approx(peaks[0], rel=1e-12)


def test_the_paper_needs_hundreds_and_feasible_less_than_one():
    paper = nhtrack.friction_needed(nhtrack.run_scenario(nhtrack.Scenario.paper()), nhtrack.Scenario.paper())
    assert 250 < paper.peak < 350
    feasible = nhtrack.Scenario.from_toml(ROOT / "scenarios" / "feasible.toml")
    f = nhtrack.friction_needed(nhtrack.run_scenario(feasible), feasible)
    assert f.peak < 0.5


def test_the_cli_warns_when_a_run_needs_more_than_one(tmp_path):
    def run(file):
        return subprocess.run([sys.executable, "-m", "nhtrack", "run", str(file), "--out", str(tmp_path)],
                              capture_output=True, text=True, check=False)

    bad = run(ROOT / "scenarios" / "paper.toml")
    assert "needs a tyre friction coefficient of 3" in bad.stderr
    good = run(ROOT / "scenarios" / "feasible.toml")
    assert "tyre friction" not in good.stderr and "tyre friction needed    0.4" in good.stdout
