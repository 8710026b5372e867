"""Defects found trying nhtrack as a new user: each test failed before its fix."""

import copy
import pickle
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import nhtrack
from conftest import interrupted_after

ROOT = Path(__file__).resolve().parents[2]


def _diverge(_):
    try:
        nhtrack.Simulator(k1=1e6).run(t_end=5.0, dt=1e-2)
    except nhtrack.DivergenceError as e:
        return e
    return None


def test_divergence_errors_trajectories_and_states_pickle():
    e = _diverge(0)
    assert type(e).__module__ == "nhtrack._core"
    again = pickle.loads(pickle.dumps(e))
    assert type(again) is nhtrack.DivergenceError and again.time == e.time and again.step == e.step
    np.testing.assert_array_equal(again.last_state, e.last_state)
    np.testing.assert_array_equal(again.trajectory.q, e.trajectory.q)
    with ProcessPoolExecutor(1) as pool:  # a worker's error travels back
        remote = pool.submit(_diverge, 0).result()
    assert isinstance(remote, nhtrack.DivergenceError) and remote.time == e.time
    traj = nhtrack.Simulator.paper().run(t_end=0.1)
    for clone in (pickle.loads(pickle.dumps(traj)), copy.deepcopy(traj)):
        assert len(clone) == len(traj)
        for f in ("t", "q", "q_ref", "v", "u", "u_star", "tau", "tau_applied", "weights", "psi_max"):
            np.testing.assert_array_equal(getattr(clone, f), getattr(traj, f))
    state = nhtrack.Simulator.paper().state
    np.testing.assert_array_equal(copy.deepcopy(state).q, state.q)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(state)).weights, state.weights)


@pytest.mark.parametrize("call", [
    lambda s: s.run(t_end=True), lambda s: s.step(True), lambda s: s.run(t_end="1"),
    lambda s: s.set_state([3, 0, 0.5], [0, 0], time=True),
])
def test_bools_and_strings_are_not_numbers(call):
    with pytest.raises(TypeError, match=r"^(t_end|dt|time) must be a real number"):
        call(nhtrack.Simulator())


def test_batches_keep_finished_work_and_empty_ones_have_the_columns():
    a = nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.1})
    b = a.with_values({"controller.kind": "robust"})  # no network: other weight shapes
    rows = nhtrack.run_batch([a, b], keep="full")
    assert len(rows.trajectories) == 2 and rows.arrays is None
    assert rows.trajectories[0].weights.shape[1] == 9 and rows.trajectories[1].weights.shape[1] == 0
    empty = nhtrack.run_batch([])
    assert set(empty.columns) == set(rows.columns) and all(len(empty[c]) == 0 for c in empty.columns)
    with pytest.raises(ValueError, match="^grid: give at least one key"):
        nhtrack.sweep(a, grid={})


def test_errors_name_the_right_key():
    with pytest.raises(ValueError, match=r"^simulation.control_period: 20"):
        nhtrack.Scenario.paper().with_values({"simulation.mode": "sampled", "simulation.control_period": 20.0})
    # one validation, at construction, the same for every way of making a scenario
    for make in (lambda: nhtrack.Scenario.paper().with_values({"robot.mass": float("nan")}),
                 lambda: nhtrack.Scenario.from_dict({"robot": {"mass": -1.0}}),
                 lambda: nhtrack.Scenario.from_toml_str("[robot]\nmass = nan\n")):
        with pytest.raises(ValueError, match=r"^robot.mass must be"):
            make()
    t = np.linspace(0, 1.0, 11)
    path = nhtrack.Scenario.paper().with_values({
        "reference.kind": "path", "reference.t": t, "reference.x": 3 * np.sin(0.6 * t),
        "reference.y": -1.5 * np.cos(0.6 * t), "simulation.t_end": 1.0, "initial.q": [0.0, -1.5, 0.0]})
    sim = nhtrack.Simulator(path)
    sim.run(t_end=1.0)
    with pytest.raises(ValueError, match=r"^dt: 1.001\d* is beyond the reference's horizon"):
        sim.step(1e-3)
    out = subprocess.run([sys.executable, "-m", "nhtrack", "reproduce", "--out", "/nonexistent-never",
                          "--t-end", "1e9"], capture_output=True, text=True, check=False)
    assert out.returncode == 2 and "--t-end" in out.stderr and "log_every" in out.stderr
    assert "raise log_every" not in out.stderr


def test_ctrl_c_stops_a_sampled_run():
    long = nhtrack.Scenario.paper().with_values({
        "simulation.mode": "sampled", "simulation.t_end": 2e4, "simulation.log_every": 1_000_000})
    assert interrupted_after(0.3, lambda: nhtrack.run_scenario(long)) < 5.0


def test_memory_is_checked_before_a_run_and_named():
    try:
        nhtrack.set_memory_budget(10**8)  # 95 MiB
        with pytest.raises(MemoryError, match=r"^log_every: the log of 1000001 records would need 274"):
            nhtrack.Simulator.paper().run(t_end=1000.0, log_every=1)
        with pytest.raises(MemoryError, match=r"^keep: keeping 100 trajectories"):
            nhtrack.run_batch([nhtrack.Scenario.paper()] * 100, keep="full")
        long = nhtrack.Scenario.paper().with_values({"simulation.t_end": 5000.0})
        with pytest.raises(MemoryError, match=r"^simulation.log_every"):
            nhtrack.run_batch([long] * 8, keep="metrics")
        assert nhtrack.memory_budget() == 10**8
        # within the budget the same run goes
        nhtrack.Simulator.paper().run(t_end=10.0, log_every=1)
    finally:
        nhtrack.set_memory_budget(None)
    assert nhtrack.memory_budget() > 10**8


def test_names_are_exact_everywhere():
    for key, value in (("simulation.integrator", "RK4"), ("planner.chart", "Path"),
                       ("controller.network.input", "Paper"), ("controller.kind", "Neural")):
        with pytest.raises(ValueError, match=key.split(".")[-1] if key != "controller.kind" else "variant"):
            nhtrack.Scenario.paper().with_values({key: value})
    with pytest.raises(ValueError, match="integrator"):
        nhtrack.Simulator(integrator="RK4")


def test_sweep_tables_with_strings_and_lists_write_csv(tmp_path):
    import csv

    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.2, "simulation.log_every": 100})
    table = nhtrack.sweep(base, grid={"controller.kind": ["neural", "robust"],
                                      "initial.q": [[3.0, 0.0, 0.5], [2.0, 0.0, 0.5]]})
    table.to_csv(tmp_path / "t.csv")
    rows = list(csv.reader(open(tmp_path / "t.csv")))
    assert len(rows) == 5 and rows[0][:2] == ["controller.kind", "initial.q"]
    assert {r[0] for r in rows[1:]} == {"neural", "robust"}  # no Python quotes
    assert {r[1] for r in rows[1:]} == {"[3.0, 0.0, 0.5]", "[2.0, 0.0, 0.5]"}
    k = rows[0].index("position_rms")
    np.testing.assert_array_equal([float(r[k]) for r in rows[1:]], table["position_rms"])  # round trip
    sweep_file = tmp_path / "s.toml"
    sweep_file.write_text('seed = "x"\n[sample]\n"robot.mass" = [0.5, 1.0]\n')
    out = subprocess.run([sys.executable, "-m", "nhtrack", "sweep", str(sweep_file), "--out", str(tmp_path / "o"),
                          "--quiet"], capture_output=True, text=True, check=False)
    assert out.returncode == 2 and "seed must be an integer" in out.stderr


def test_infinite_bounds_and_widths_say_so():
    with pytest.raises(ValueError, match=r"sample\['robot.mass'\]: the range must be finite"):
        nhtrack.sweep(nhtrack.Scenario.paper(), sample={"robot.mass": (1, float("inf"))}, n=2)
    with pytest.raises(ValueError, match=r"^controller.boundary must be finite, got inf"):
        nhtrack.Simulator(boundary=float("inf"))


def test_runs_that_fail_in_their_first_step_are_flagged_in_a_batch():
    road = nhtrack.Scenario.from_toml(nhtrack.SCENARIOS / "road.toml").with_values({"simulation.t_end": 2.0})
    bad = nhtrack.Scenario.paper().with_values({"planner.chart": "path", "simulation.dt": 0.01})
    with pytest.raises(nhtrack.DivergenceError, match="planner.chart") as info:
        nhtrack.run_scenario(bad)
    assert info.value.time == 0.0 and len(info.value.trajectory) == 0
    rows = nhtrack.run_batch([road, bad, road], keep="full")
    assert rows["diverged"].tolist() == [False, True, False]
    assert np.isnan(rows["position_rms"][1]) and rows["position_rms"][0] < 1.0
    # an adaptive step that cannot meet its tolerance is flagged the same way
    far = nhtrack.Scenario.paper().with_values({"controller.switching": "boundary", "simulation.t_end": 1.0,
                                                "simulation.integrator": "rk45", "initial.q": [1e7, 0.0, 0.0]})
    rows = nhtrack.run_batch([road, far])
    assert rows["diverged"].tolist() == [False, True]
    with pytest.raises(ValueError, match="bytes must be from 1"):
        nhtrack.set_memory_budget(0)


def test_batch_arguments_are_checked_by_name():
    s = [nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.05})]
    with pytest.raises(TypeError, match=r'^keep must be "metrics", "decimated" or "full", got NoneType'):
        nhtrack.run_batch(s, keep=None)
    with pytest.raises(ValueError, match=r'^stride is only used with keep="decimated" \(keep is "metrics"\)'):
        nhtrack.run_batch(s, stride=5)
    for bad in ([True], ["0.1"], [0.1, None]):
        with pytest.raises(TypeError, match=r"^thresholds must be a 1-d sequence of real numbers"):
            nhtrack.run_batch(s, thresholds=bad)
    with pytest.raises(TypeError, match=r"^thresholds must be"):
        nhtrack.metrics(nhtrack.run_scenario(s[0]), thresholds=[False])
    # numpy thresholds are numbers, and a stride with keep="decimated" is used
    rows = nhtrack.run_batch(s, keep="decimated", stride=7, thresholds=np.array([0.2]))
    assert "settling_0.2" in rows.columns and len(rows.trajectories[0]) == 50 // 7 + 2


def test_tolerances_belong_to_the_adaptive_integrator():
    with pytest.raises(ValueError, match=r'^simulation.rtol: 1e-8 is set but only integrator = "rk45" uses it'):
        nhtrack.Scenario.paper().with_values({"simulation.rtol": 1e-8})
    with pytest.raises(ValueError, match=r"^simulation.atol: "):
        nhtrack.Scenario.from_toml_str('[simulation]\nintegrator = "euler"\natol = 1e-3\n')
    ok = nhtrack.Scenario.paper().with_values({"simulation.integrator": "rk45", "simulation.rtol": 1e-8,
                                               "controller.switching": "boundary"})
    assert ok.to_dict()["simulation"]["rtol"] == 1e-8


def test_the_divergence_hint_fits_the_integrator():
    far = {"q0": [20.0, 0.0, 0.0], "boundary": 0.05}
    with pytest.raises(nhtrack.DivergenceError) as fixed:
        nhtrack.Simulator(**far).run(t_end=2.0, dt=1e-2)
    assert "a smaller step may help" in str(fixed.value) and "rtol" not in str(fixed.value)
    # rk45 with tolerances so loose that it diverges: the hint is the tolerances, not rk45
    loose = nhtrack.Scenario.paper().with_values({
        "initial.q": [20.0, 0.0, 0.0], "controller.switching": "boundary", "simulation.integrator": "rk45",
        "simulation.rtol": 10.0, "simulation.atol": 10.0, "simulation.dt": 0.5, "simulation.t_end": 20.0})
    with pytest.raises(nhtrack.DivergenceError) as adaptive:
        nhtrack.run_scenario(loose)
    message = str(adaptive.value)
    assert "smaller simulation.rtol and simulation.atol may help" in message, message
    assert 'integrator = "rk45"' not in message


def test_a_controller_kind_keeps_the_gains_a_reference_kind_starts_afresh():
    tuned = nhtrack.Scenario.paper().with_values({"controller.switching": "boundary", "controller.k2": 0.1})
    robust = tuned.with_values({"controller.kind": "robust"})
    assert robust.get("controller.switching") == "boundary" and robust.get("controller.k2") == 0.1
    # one call or two give the same scenario
    assert robust == nhtrack.Scenario.paper().with_values(
        {"controller.kind": "robust", "controller.switching": "boundary", "controller.k2": 0.1})
    # a new reference kind drops the old kind's keys; the same kind keeps them
    arc = nhtrack.Scenario.paper().with_values({"reference.kind": "arc", "reference.x0": 1.0})
    assert arc.get("reference.kind") == "arc" and arc.get("reference.x0") == 1.0
    wide = nhtrack.Scenario.paper().with_values({"reference.radius": 3.0})
    assert wide.with_values({"reference.kind": "circle"}).get("reference.radius") == 3.0


def test_a_key_only_another_kind_uses_is_refused_and_a_new_kind_drops_it():
    for key, value, user in (("controller.ki", 3.0, 'kind = "integral"'),
                             ("controller.boundary", 0.1, 'switching = "boundary"'),
                             ("controller.model", "nominal", 'kind = "computed_torque"')):
        with pytest.raises(ValueError, match=f"^{key}: is set but only {user} uses it"):
            nhtrack.Scenario.paper().with_values({key: value})
    with pytest.raises(ValueError, match="^controller.ki: is set but only"):
        nhtrack.Simulator(ki=3.0)
    integral = nhtrack.Scenario.paper().with_values({"controller.kind": "integral", "controller.ki": 3.0})
    assert integral.get("controller.ki") == 3.0
    neural = integral.with_values({"controller.kind": "neural"})
    with pytest.raises(ValueError, match="controller.ki: no such key"):
        neural.get("controller.ki")
    # the run without the integral keys is the paper's, bit for bit
    a = nhtrack.Simulator(neural).run(t_end=0.2)
    b = nhtrack.Simulator().run(t_end=0.2)
    assert np.array_equal(a.q, b.q)


def test_a_scenario_tuned_for_rk45_switches_to_rk4_by_keyword():
    rk45 = nhtrack.Scenario.paper().with_values({
        "simulation.integrator": "rk45", "simulation.rtol": 1e-9, "controller.switching": "boundary"})
    with pytest.raises(ValueError, match="^simulation.rtol: .* only integrator = \"rk45\""):
        rk45.with_values({"simulation.integrator": "rk4", "simulation.rtol": 1e-9})
    fixed = nhtrack.Simulator(rk45, integrator="rk4").run(t_end=0.2)
    plain = nhtrack.Simulator(nhtrack.Scenario.paper().with_values({"controller.switching": "boundary"})).run(t_end=0.2)
    assert np.array_equal(fixed.q, plain.q)


def test_a_bad_value_in_a_section_selected_by_kind_names_its_dotted_key():
    with pytest.raises(ValueError, match="^reference.speed: invalid type: string \"x\", expected f64"):
        nhtrack.Scenario.from_dict({"reference": {"kind": "arc", "speed": "x"}})
    with pytest.raises(ValueError, match="^reference.t\\[1\\]: invalid type"):
        nhtrack.Scenario.from_dict({"reference": {"kind": "path", "t": [0.0, "b"]}})
    with pytest.raises(ValueError, match="^reference.segments\\[1\\]: missing field `angle`"):
        nhtrack.Scenario.from_dict({"reference": {"kind": "road", "segments": [
            {"kind": "line", "length": 1.0}, {"kind": "arc", "radius": 2.0}]}})


def test_times_in_messages_are_short():
    sim = nhtrack.Simulator(k1=1e6)
    with pytest.raises(nhtrack.DivergenceError) as e:
        sim.run(t_end=5.0, dt=1e-2)
    t = str(e.value).split("t = ")[1].split(" ")[0]
    assert len(t) <= 14 and float(t) == pytest.approx(e.value.time, rel=1e-11), str(e.value)


def test_the_classes_have_signatures():
    import inspect
    for cls in (nhtrack.Simulator, nhtrack.Plant, nhtrack.Controller, nhtrack.Reference):
        assert list(inspect.signature(cls).parameters) == ["scenario", "overrides"], cls
    assert list(inspect.signature(nhtrack.Simulator.run).parameters) == ["self", "t_end", "dt", "log_every"]


def test_gains_per_channel_equal_entries_are_the_paper_bit_for_bit():
    paper = nhtrack.Simulator().run(t_end=0.3)
    same = nhtrack.Simulator(k1=[10.0, 10.0], k2=[10, 10]).run(t_end=0.3)
    assert np.array_equal(paper.q, same.q) and np.array_equal(paper.tau, same.tau)
    s = nhtrack.Scenario.from_toml_str("[controller]\nk1 = [10.0, 3.0]\n")
    assert s.get("controller.k1") == [10.0, 3.0]
    other = nhtrack.Simulator(s).run(t_end=0.3)
    assert not np.array_equal(paper.tau, other.tau)
    with pytest.raises(ValueError, match="k1"):
        nhtrack.Simulator(k1=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="(?s)^scenario: .*expected a number \\(both channels\\) or \\[u1"):
        nhtrack.Scenario.from_toml_str("[controller]\nk1 = \"x\"\n")


def test_a_tick_time_within_rounding_of_a_finite_horizon_is_the_horizon():
    t = np.linspace(0.0, 1.4, 15)
    s = nhtrack.Scenario.paper().with_values({
        "reference.kind": "path", "reference.t": t, "reference.x": 3 * np.sin(0.6 * t),
        "reference.y": -1.5 * np.cos(0.6 * t), "initial.q": [0.0, -1.5, 0.6],
        "controller.switching": "boundary", "simulation.t_end": 1.4,
        "simulation.mode": "sampled", "simulation.control_period": 1e-3})
    plant, ctrl = nhtrack.Plant(s), nhtrack.Controller(s)
    assert 1400 * 1e-3 > 1.4  # the tick time lands an ulp past the horizon
    for k in range(1401):
        q, v = plant.measure()
        tau = ctrl.update(k * 1e-3, q, v)
        if k < 1400:
            plant.step(tau, 1e-3)
    ref = nhtrack.Reference(s)
    assert np.array_equal(ref.sample(1400 * 1e-3)[0], ref.sample(1.4)[0])
    with pytest.raises(ValueError, match=r"^t: 1.41 is outside the reference's time range \[0, 1.4\]"):
        ref.sample(1.41)


def test_a_whole_table_is_merged_into_its_section():
    a = nhtrack.Scenario.paper().with_values({"controller.k1": 3, "controller.switching": "boundary",
                                              "controller.boundary": 0.2})
    b = a.with_values({"controller": {"k2": 1}})
    assert (b.get("controller.k1"), b.get("controller.switching"), b.get("controller.k2")) == (3.0, "boundary", 1.0)
    p = nhtrack.Scenario.paper()
    for values in ({"robot.mass": 2.0, "robot": {"inertia": 1.0}}, {"robot": {"inertia": 1.0}, "robot.mass": 2.0}):
        s = p.with_values(values)
        assert (s.get("robot.mass"), s.get("robot.inertia")) == (2.0, 1.0)


def test_step_without_dt_takes_the_scenario_s_step():
    s = nhtrack.Simulator(nhtrack.Scenario.paper().with_values({"simulation.dt": 5e-4}))
    s.step()
    assert s.time == 5e-4
