"""Typed results: Metrics, Summary, FrictionNeeded, Evaluation, ControlStep and Table."""

import dataclasses
import json
from collections.abc import Mapping

import numpy as np
import pytest

import nhtrack
from nhtrack.results import ControlStep, Evaluation, FrictionNeeded, Metrics, Summary
from nhtrack.table import Table


@pytest.fixture(scope="module")
def short():
    s = nhtrack.Scenario.paper().with_values({"simulation.t_end": 2.0, "simulation.log_every": 10})
    return s, nhtrack.run_scenario(s)


def test_metrics_are_typed_and_read_back_from_their_json_form(short):
    scenario, traj = short
    m = nhtrack.metrics(traj, thresholds=(0.1, 0.01, 1e-5), scenario=scenario)
    assert isinstance(m, Metrics) and isinstance(m.friction_needed, FrictionNeeded)
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.peak_torque = 0.0  # type: ignore[misc]
    d = json.loads(json.dumps(m.to_dict()))  # JSON-ready
    # the dict form's threshold keys are the text Rust writes, and read back to the same numbers
    assert list(d["settling_time"]) == ["0.1", "0.01", "0.00001"]
    assert Metrics.from_dict(d) == m
    assert m.settling_time[0.01] == d["settling_time"]["0.01"]
    # the typed fields are the Rust dict's, one by one
    raw = nhtrack._core.metrics(
        np.ravel(traj.t), np.ravel(traj.q), np.ravel(traj.q_ref), np.ravel(traj.tau),
        np.ravel(traj.tau_applied), (0.1, 0.01, 1e-5))
    assert m.position.rms == raw["position"]["rms"] and m.heading.final == raw["heading"]["final"]
    assert m.last_third.torque_variation == raw["last_third"]["torque_variation"]
    assert m.friction_needed.peak == max(w.peak for w in m.friction_needed.wheels)


def test_summary_is_typed_and_its_json_form_reads_back(short):
    scenario, traj = short
    s = nhtrack.summary(traj, scenario=scenario)
    assert isinstance(s, Summary) and s.records == len(traj) and s.final_error.phi is None
    e = nhtrack.tracking_error(traj)[-1]
    assert (s.final_error.x, s.final_error.y, s.final_error.theta) == tuple(e)
    assert s.final_error.norm == pytest.approx(np.linalg.norm(e), rel=1e-15)
    d = json.loads(json.dumps(s.to_dict()))
    assert "phi" not in d["final_error"] and Summary.from_dict(d) == s


def test_evaluate_and_last_are_typed():
    sim = nhtrack.Simulator()
    e = sim.evaluate()
    assert isinstance(e, Evaluation) and e.x.shape == (3,) and e.weight_rate.shape == (sim.nodes, 2)
    assert set(e.to_dict()) == {f.name for f in dataclasses.fields(Evaluation)}
    c = nhtrack.Controller()
    assert c.last is None
    tau = c.update(0.0, [3.0, 0.0, 0.5], [0.0, 0.0])
    assert isinstance(c.last, ControlStep) and c.last.t == 0.0
    np.testing.assert_array_equal(c.last.tau, tau)


def test_table_is_a_read_only_mapping_of_equal_columns():
    t = Table({"a": [1.0, 2.0, 3.0], "b": np.array([True, False, True])})
    assert isinstance(t, Mapping) and len(t) == 2 and list(t) == ["a", "b"] and t.rows == 3
    assert t.row(1) == {"a": 2.0, "b": False} and t.row(-1)["a"] == 3.0
    assert "a" in t and dict(t).keys() == {"a", "b"} and t == Table(t.to_dict())
    assert repr(t) == "Table(3 rows x 2 columns: a, b)"
    with pytest.raises(TypeError):
        t["c"] = np.zeros(3)  # type: ignore[index]
    with pytest.raises(KeyError, match=r"'c': no such column; the columns are \['a', 'b'\]"):
        t["c"]
    with pytest.raises(IndexError, match="row 3: the table has 3 rows"):
        t.row(3)
    with pytest.raises(ValueError, match="one value per run"):
        Table({"a": [1.0, 2.0], "b": [1.0]})
    with pytest.raises(ValueError, match=r"columns\['a'\]: .*scalar"):
        Table({"a": 1.0})
    assert Table().rows == 0 and len(Table()) == 0


def test_to_xarray_holds_the_trajectories_and_the_metrics():
    xr = pytest.importorskip("xarray")
    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.5})
    ss = [base.with_values({"robot.mass": m}) for m in (1.0, 2.0)]
    table = nhtrack.run_batch(ss, keep="decimated", stride=50)
    ds = table.to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert ds["q"].dims == ("run", "record", "coordinate") and ds["weights"].dims[-2:] == ("node", "wheel")
    np.testing.assert_array_equal(ds["q"].values[1], table.trajectories[1].q)
    np.testing.assert_array_equal(ds["t"].values, table.arrays["t"])
    np.testing.assert_array_equal(ds["position_rms"].values, table["position_rms"])
    with pytest.raises(ValueError, match="no trajectories were kept"):
        nhtrack.run_batch(ss).to_xarray()


def test_results_are_read_only_hashable_and_checked_when_read_back(short):
    scenario, traj = short
    m = nhtrack.metrics(traj, scenario=scenario)
    with pytest.raises(TypeError, match="read-only"):
        m.settling_time[0.5] = 1.0  # type: ignore[index]
    assert hash(m) == hash(Metrics.from_dict(m.to_dict()))
    d = m.to_dict()
    with pytest.raises(TypeError, match=r"^position\.rms must be a number, got str"):
        Metrics.from_dict({**d, "position": {**d["position"], "rms": "0.5"}})
    with pytest.raises(ValueError, match=r"^position: unknown \['foo'\]"):
        Metrics.from_dict({**d, "position": {**d["position"], "foo": 1.0}})
    with pytest.raises(ValueError, match="missing"):
        Metrics.from_dict({})
    with pytest.raises(TypeError, match="must be a mapping"):
        Summary.from_dict(None)  # type: ignore[arg-type]
    step = nhtrack.Controller()
    step.update(0.0, [3.0, 0.0, 0.5], [0.0, 0.0])
    with pytest.raises(ValueError, match="read-only"):
        step.last.tau[0] = 1.0


def test_bad_arguments_to_the_measures_are_named(short):
    scenario, traj = short
    with pytest.raises(TypeError, match="^traj must be an nhtrack.Trajectory"):
        nhtrack.metrics(None)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="^scenario must be the run's Scenario or None, got str"):
        nhtrack.summary(traj, scenario="paper")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^thresholds\[0\] must be > 0"):
        nhtrack.summary(traj, thresholds=(-1.0,))
    with pytest.raises(ValueError, match="robot.*has 4"):
        nhtrack.metrics(traj, scenario=nhtrack.Scenario.car())
    with pytest.raises(TypeError, match="^base must be an nhtrack.Scenario"):
        nhtrack.sweep("paper", grid={"robot.mass": [1.0]})  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="^n must be an integer"):
        nhtrack.sweep(scenario, sample={"robot.mass": (1.0, 2.0)}, n=2.5)  # type: ignore[arg-type]


def test_table_columns_are_read_only_and_ragged_columns_are_values():
    t = Table({"k": [[10.0, 1.0], 5.0], "x": [1.0, 2.0]})
    assert t["k"].dtype == object and t.row(0)["k"] == [10.0, 1.0] and t.row(1)["k"] == 5.0
    with pytest.raises(ValueError, match="read-only"):
        t["x"][0] = 3.0
    with pytest.raises(TypeError, match="row index must be an integer"):
        t.row("1")  # type: ignore[arg-type]
    with pytest.raises(AttributeError):
        t.arrays = {}  # type: ignore[misc]
    empty = nhtrack.run_batch([], keep="decimated")
    with pytest.raises(ValueError, match="the batch was empty"):
        empty.to_xarray()


def test_a_sweep_file_checks_its_metric_first_and_writes_a_plain_npz(tmp_path):
    import subprocess
    import sys

    bad = tmp_path / "bad.toml"
    bad.write_text('metric = "position_rsm"\n[grid]\n"simulation.t_end" = [0.1, 0.2]\n')
    proc = subprocess.run([sys.executable, "-m", "nhtrack", "sweep", str(bad), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "did you mean 'position_rms'" in proc.stderr, proc.stderr
    assert not (tmp_path / "o" / "results.csv").exists()  # refused before running
    good = tmp_path / "good.toml"
    good.write_text('[grid]\n"controller.k1" = [[10.0, 1.0], 5.0]\n"simulation.t_end" = [0.1]\n')
    subprocess.run([sys.executable, "-m", "nhtrack", "sweep", str(good), "--out", str(tmp_path / "g"), "--quiet"],
                   capture_output=True, text=True, check=True)
    data = np.load(tmp_path / "g" / "results.npz")  # no allow_pickle needed
    assert [json.loads(x) for x in data["controller.k1"]] == [[10.0, 1.0], 5.0]
