"""Scenarios from Python: TOML round trip, dotted updates, pickling, shipped files, metrics."""

import json
import math
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import nhtrack
from conftest import interrupted_after

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "scenarios").glob("*.toml"))


def test_paper_scenario_equals_the_paper_simulator():
    a = nhtrack.Simulator(nhtrack.Scenario.paper()).run()
    b = nhtrack.Simulator.paper().run(t_end=10.0, dt=1e-3, log_every=1)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.tau, b.tau)


def test_toml_round_trip_and_dict(tmp_path):
    s = nhtrack.Scenario.paper().with_values(
        {"robot.mass": 2.0, "robot.torque_limit": 40.0, "controller.kind": "robust", "simulation.seed": 3}
    )
    assert s.get("robot.mass") == 2.0 and s.get("controller.kind") == "robust"
    p = tmp_path / "s.toml"
    p.write_text(s.to_toml())
    assert nhtrack.Scenario.from_toml(p) == s
    assert nhtrack.Scenario.from_dict(s.to_dict()) == s
    assert pickle.loads(pickle.dumps(s)) == s
    assert s != nhtrack.Scenario.paper()


@pytest.mark.parametrize(
    "text,key",
    [
        ("[robot]\nmas = 1.0\n", "mas"),
        ("[robot]\nmass = -1.0\n", "robot.mass"),
        ("[controller]\nkind = \"lqr\"\n", "lqr"),
        ("[simulation]\ndt = 0.0\n", "simulation.dt"),
        ("[nominal]\nhalf_axle = 0.0\n", "nominal.half_axle"),
        ("[controller.network]\nsignals = [\"x7\"]\n", "controller.network.signals[0]"),
    ],
)
def test_bad_scenarios_name_the_key(text, key):
    with pytest.raises(ValueError, match=key.replace("[", r"\[").replace("]", r"\]")):
        nhtrack.Scenario.from_toml_str(text).validate()


def test_with_values_rejects_unknown_keys():
    with pytest.raises(ValueError, match="masss"):
        nhtrack.Scenario.paper().with_values({"robot.masss": 1.0})
    with pytest.raises(ValueError, match="no such key"):
        nhtrack.Scenario.paper().get("robot.nothing")


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenarios_run_and_converge(path):
    s = nhtrack.Scenario.from_toml(path)
    traj = nhtrack.run_scenario(s)
    m = nhtrack.metrics(traj)
    assert m.position.final < 5e-3, path.name
    assert abs(m.duration - s.get("simulation.t_end")) < 1e-9


def test_sampled_mode_is_refused_by_the_continuous_simulator():
    s = nhtrack.Scenario.paper().with_values({"simulation.mode": "sampled"})
    with pytest.raises(ValueError, match="run_scenario"):
        nhtrack.Simulator(s).run()


def test_metrics_against_numpy(paper_traj):
    m = nhtrack.metrics(paper_traj, thresholds=(0.1, 0.01))
    t = paper_traj.t
    e = paper_traj.q - paper_traj.q_ref
    pos = np.hypot(e[:, 0], e[:, 1])
    head = np.angle(np.exp(1j * e[:, 2]))
    assert m.position.iae == pytest.approx(np.trapezoid(pos, t), rel=1e-12)
    assert m.position.ise == pytest.approx(np.trapezoid(pos**2, t), rel=1e-12)
    assert m.position.itae == pytest.approx(np.trapezoid(t * pos, t), rel=1e-12)
    assert m.position.rms == pytest.approx(math.sqrt(np.trapezoid(pos**2, t) / 10.0), rel=1e-12)
    assert m.heading.iae == pytest.approx(np.trapezoid(np.abs(head), t), rel=1e-12)
    ta = paper_traj.tau_applied[:-1]
    assert m.control_energy == pytest.approx(np.sum((ta**2).sum(axis=1) * np.diff(t)), rel=1e-12)
    assert m.peak_torque == np.abs(paper_traj.tau).max()
    norm = np.sqrt(pos**2 + head**2)
    assert m.settling_time[0.1] == nhtrack.settling_time(t, norm, 0.1)


def test_cli_run_writes_npz_metrics_and_figures(tmp_path):
    src = ROOT / "scenarios" / "kanayama.toml"
    proc = subprocess.run(
        [sys.executable, "-m", "nhtrack", "run", str(src), "--out", str(tmp_path)],
        capture_output=True, text=True, check=True,
    )
    data = np.load(tmp_path / "trajectory.npz")
    assert data["q"].shape == (1001, 3) and data["weights"].shape == (1001, 0, 2)
    out = json.loads((tmp_path / "metrics.json").read_text())
    scenario = nhtrack.Scenario.from_toml(src)
    direct = nhtrack.metrics(nhtrack.run_scenario(scenario), scenario=scenario)
    assert out["metrics"] == json.loads(json.dumps(direct.to_dict()))
    for i in range(1, 5):
        assert (tmp_path / f"fig{i}.png").read_bytes()[:4] == b"\x89PNG"
    assert "IAE" in proc.stdout


def test_cli_run_reports_a_bad_file_cleanly(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot]\nmass = 0.0\n")
    proc = subprocess.run(
        [sys.executable, "-m", "nhtrack", "run", str(bad), "--out", str(tmp_path / "o")],
        capture_output=True, text=True,
    )
    assert proc.returncode == 2 and "robot.mass" in proc.stderr and "Traceback" not in proc.stderr


def test_path_reference_from_numpy_arrays():
    t = np.linspace(0.0, 12.0, 121)
    s = nhtrack.Scenario.paper().with_values(
        {
            "reference.kind": "path",
            "reference.t": t,
            "reference.x": 2 * np.sin(t),
            "reference.y": -2 * np.cos(t),
            "controller.switching": "boundary",
        }
    )
    traj = nhtrack.Simulator(s).run(t_end=10.0, log_every=100)
    assert np.linalg.norm(traj.q[-1, :2] - traj.q_ref[-1, :2]) < 5e-3
    # the spline through samples of the paper's circle is the circle
    assert np.max(np.abs(traj.q_ref[:, :2] - np.stack([2 * np.sin(traj.t), -2 * np.cos(traj.t)], 1))) < 1e-3


def test_vanishing_turn_rate_is_refused_with_the_time():
    t = np.linspace(0.0, 10.0, 101)
    figure_eight = {
        "reference.kind": "path",
        "reference.t": t,
        "reference.x": 2 * np.sin(0.5 * t),
        "reference.y": np.sin(t),
    }
    with pytest.raises(ValueError, match=r"Assumption 3"):
        nhtrack.Simulator(nhtrack.Scenario.paper().with_values(figure_eight))


def test_run_scenario_divergence_and_ctrl_c():
    s = nhtrack.Scenario.paper().with_values({"controller.k1": 1e6, "simulation.dt": 1e-2, "simulation.t_end": 5.0})
    with pytest.raises(nhtrack.DivergenceError) as info:
        nhtrack.run_scenario(s)
    e = info.value
    assert 0 <= e.time < 5.0 and e.last_state.shape == (23,) and np.isfinite(e.last_state).all()
    assert len(e.trajectory) >= 1 and e.trajectory.t[-1] <= e.time
    long = nhtrack.Scenario.paper().with_values({"simulation.t_end": 1e4, "simulation.log_every": 100000})
    assert interrupted_after(0.3, lambda: nhtrack.run_scenario(long)) < 20.0
