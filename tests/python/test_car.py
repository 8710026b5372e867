"""The car-like robot (robot.kind = "car", n = 4) from Python: run_scenario, metrics, batch,
sweeps and the CLI; what only the unicycle has is refused with its key."""

import json
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import nhtrack

CAR = nhtrack.SCENARIOS / "car_lane_change.toml"


@pytest.fixture(scope="module")
def car():
    return nhtrack.Scenario.from_toml(CAR)


@pytest.fixture(scope="module")
def car_traj(car):
    return nhtrack.run_scenario(car)


def test_the_car_runs_with_four_coordinates_and_converges(car, car_traj):
    assert car.get("robot.kind") == "car"
    n = len(car_traj)
    assert car_traj.q.shape == (n, 4) and car_traj.q_ref.shape == (n, 4)
    assert car_traj.tau.shape == (n, 2) and car_traj.weights.shape == (n, 9, 2)
    # the reference is the lane change: x_d = t, y_d from 0 to 1 m, phi_d back to 0 at the end
    np.testing.assert_allclose(car_traj.q_ref[:, 0], car_traj.t, rtol=0, atol=1e-12)
    assert car_traj.q_ref[0, 1] == 0.0 and abs(car_traj.q_ref[-1, 1] - 1.0) < 1e-12
    assert np.abs(car_traj.q_ref[:, 3]).max() > 0.05 and abs(car_traj.q_ref[-1, 3]) < 1e-9
    e = car_traj.q - car_traj.q_ref
    tail = car_traj.t >= 9.0
    assert np.hypot(e[tail, 0], e[tail, 1]).max() < 5e-3
    assert np.abs(e[tail, 3]).max() < 1e-2


def test_car_metrics_in_rust_equal_numpy_and_have_no_traction(car, car_traj):
    m = nhtrack.metrics(car_traj, scenario=car)
    e = car_traj.q - car_traj.q_ref
    pos = np.hypot(e[:, 0], e[:, 1])
    assert m.position.iae == pytest.approx(np.trapezoid(pos, car_traj.t), rel=1e-12)
    assert m.position.final == pytest.approx(pos[-1], rel=1e-12)
    assert m.friction_needed is None
    with pytest.raises(ValueError, match="car"):
        nhtrack.friction_needed(car_traj, car)
    s = nhtrack.summary(car_traj, scenario=car)
    assert s.final_error.phi == pytest.approx(e[-1, 3], rel=1e-12)
    # the batch's streamed metrics are the same numbers
    table = nhtrack.run_batch([car, car], threads=2)
    assert list(table["diverged"]) == [False, False]
    assert table["position_iae"][0] == pytest.approx(m.position.iae, rel=1e-12)
    assert table["position_iae"][0] == table["position_iae"][1]


def test_a_car_batch_keeps_four_columns_and_pickles(car, car_traj):
    table = nhtrack.run_batch([car], keep="decimated", stride=10)
    (tr,) = table.trajectories
    n = len(car_traj)
    keep = [k for k in range(n) if k % 10 == 0 or k == n - 1]
    np.testing.assert_array_equal(tr.q, car_traj.q[keep])
    np.testing.assert_array_equal(tr.q_ref, car_traj.q_ref[keep])
    back = pickle.loads(pickle.dumps(car_traj))
    np.testing.assert_array_equal(back.q, car_traj.q)


def test_a_car_sweep_runs_each_point(car):
    table = nhtrack.sweep(car, grid={"robot.mass": [1.0, 4.0]})
    assert list(table["robot.mass"]) == [1.0, 4.0]
    assert not any(table["diverged"])
    assert all(np.isfinite(table["position_rms"]))
    # a heavier chassis is a different run
    assert table["control_energy"][0] != table["control_energy"][1]


@pytest.mark.parametrize(
    "values,field",
    [
        ({"reference": {"kind": "arc"}}, "reference.kind"),
        ({"reference": {"kind": "circle"}}, "reference"),  # the world chart: the path chart's
        ({"planner.q2": [1.0, 1.0]}, "planner.q2"),
        ({"controller.kind": "regressor"}, "controller.kind"),
        ({"robot.sensor.rate": 500.0}, "robot.sensor.rate"),
        ({"robot.half_axle": 0.3}, "robot.half_axle"),
        ({"initial.q": [0.0, 0.0, 0.0]}, "initial.q"),
    ],
)
def test_what_only_the_unicycle_has_is_refused_for_the_car(car, values, field):
    with pytest.raises(ValueError, match=f"^{field}"):
        car.with_values(values)


def test_the_simulator_steps_the_car_as_run_scenario_runs_it(car, car_traj):
    sim = nhtrack.Simulator(car)
    assert sim.state.q.shape == (4,) and sim.nodes == 9 and "car" in repr(sim)
    traj = sim.run()
    np.testing.assert_array_equal(traj.q, car_traj.q)
    np.testing.assert_array_equal(traj.tau, car_traj.tau)
    # stepping by hand reaches the same state as the run at t = 0.1 s
    sim.reset()
    for _ in range(100):
        sim.step()
    assert sim.time == pytest.approx(0.1, abs=1e-12)
    np.testing.assert_array_equal(sim.state.q, car_traj.q[10])
    e = sim.evaluate()
    assert e.x.shape == (4,) and e.q_ref.shape == (4,) and e.state_rate.shape == (6,)
    np.testing.assert_array_equal(e.q_ref, car_traj.q_ref[10])
    # a pickled simulator goes on where it was
    copy = pickle.loads(pickle.dumps(sim))
    copy.step()
    sim.step()
    np.testing.assert_array_equal(copy.state.q, sim.state.q)
    # set_state takes the car's four coordinates, and says so
    sim.set_state([0.0, 0.1, 0.0, 0.0], [1.0, 0.0], time=0.0)
    np.testing.assert_array_equal(sim.state.q, [0.0, 0.1, 0.0, 0.0])
    with pytest.raises(ValueError, match="q.*4"):
        sim.set_state([0.0, 0.1, 0.0], [1.0, 0.0])


def test_the_controller_runs_the_car_on_a_robot_loop(car, car_traj):
    # the first update at the start of the run is the continuous loop's torque, bit for bit
    c = nhtrack.Controller(car)
    assert c.nodes == 9 and "car" in repr(c)
    tau = c.update(0.0, car_traj.q[0], car_traj.v[0])
    np.testing.assert_array_equal(tau, car_traj.tau[0])
    assert c.last.q_ref.shape == (4,) and c.last.x.shape == (4,)
    with pytest.raises(ValueError, match="q.*4"):
        c.update(0.001, car_traj.q[0][:3], car_traj.v[0])
    copy = pickle.loads(pickle.dumps(c))
    np.testing.assert_array_equal(copy.update(0.001, car_traj.q[0], car_traj.v[0]),
                                  c.update(0.001, car_traj.q[0], car_traj.v[0]))


def test_the_cars_keys_are_refused_on_the_unicycle():
    with pytest.raises(ValueError, match="^robot.wheelbase.*car"):
        nhtrack.Scenario.paper().with_values({"robot.wheelbase": 0.5})


def test_cli_runs_the_shipped_car_scenario_and_draws_its_path(tmp_path):
    pytest.importorskip("matplotlib")
    r = subprocess.run(
        [sys.executable, "-m", "nhtrack", "run", "car_lane_change", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stderr
    for f in ("fig1.png", "fig2.png", "fig3.png", "fig4.png", "xy.png", "trajectory.npz"):
        assert (tmp_path / f).stat().st_size > 1000, f
    result = json.loads((tmp_path / "metrics.json").read_text())
    assert result["scenario"]["robot"]["kind"] == "car"
    assert result["metrics"]["position"]["final"] < 5e-3
    assert np.load(tmp_path / "trajectory.npz")["q"].shape[1] == 4


def test_the_readme_car_scenario_is_the_shipped_one(car_traj):
    text = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```toml\n")[1:]]
    (block,) = [b for b in blocks if 'kind = "car"' in b]
    traj = nhtrack.run_scenario(nhtrack.Scenario.from_toml_str(block))
    np.testing.assert_array_equal(traj.q, car_traj.q)
    # a car file holds the car's defaults for every key it leaves out: the README's is whole
    assert nhtrack.Scenario.from_toml_str(block) == nhtrack.Scenario.car()


def test_keywords_take_the_cars_lengths(car, car_traj):
    sim = nhtrack.Simulator(car, q0=[0.0, 0.3, 0.0, 0.0], q2=[2.0, 1.0, 1.0])
    np.testing.assert_array_equal(sim.state.q, [0.0, 0.3, 0.0, 0.0])
    assert sim.scenario.get("planner.q2") == [2.0, 1.0, 1.0]
    with pytest.raises(ValueError, match=r"q0 \(initial.q\): expected 4 values"):
        nhtrack.Simulator(car, q0=[0.0, 0.3, 0.0])
    with pytest.raises(ValueError, match=r"Q2 has 3 entries"):
        nhtrack.Controller(car, q2=[1.0, 1.0])


def test_the_controller_believes_its_nominal_wheelbase(car, car_traj):
    wrong = nhtrack.run_scenario(car.with_values({"nominal.wheelbase": 0.6}))
    assert not np.array_equal(wrong.q, car_traj.q)
    # believing the true wheelbase is the run itself
    right = nhtrack.run_scenario(car.with_values({"nominal.wheelbase": 0.5}))
    np.testing.assert_array_equal(right.q, car_traj.q)


def test_a_new_robot_kind_drops_the_cars_keys(car):
    s = car.with_values({"robot.kind": "unicycle", "reference.kind": "circle",
                         "initial.q": [2.0, -1.0, 0.5], "planner.q2": [1.0, 1.0]})
    assert s.get("robot.kind") == "unicycle"
    assert np.isfinite(nhtrack.metrics(nhtrack.run_scenario(s.with_values({"simulation.t_end": 1.0})))
                       .position.final)


def test_a_start_outside_the_cars_chart_is_refused_naming_initial_q(car):
    with pytest.raises(ValueError, match=r"^initial.q.*phi"):
        car.with_values({"initial.q": [0.0, 0.2, 0.1, 1.6]})
    with pytest.raises(ValueError, match=r"^initial.q.*theta"):
        car.with_values({"initial.q": [0.0, 0.2, 1.6, 0.0]})


def test_car_results_do_not_mix_with_the_unicycles(car, car_traj):
    with pytest.raises(ValueError, match="columns"):
        nhtrack.metrics(car_traj, scenario=nhtrack.Scenario.paper())
    # the run's summary and metrics agree on the settling times (the same norm for both robots)
    m, s = nhtrack.metrics(car_traj), nhtrack.summary(car_traj)
    assert m.settling_time == pytest.approx(s.settling_time)


def test_the_cars_reference_runs_past_the_scenarios_end(car, car_traj):
    sim = nhtrack.Simulator(car)
    traj = sim.run(t_end=12.0)
    assert traj.t[-1] == pytest.approx(12.0)
    # the lane is straight at y = 1 after the manoeuvre, for ever
    assert abs(traj.q_ref[-1, 1] - 1.0) < 1e-12
    c = nhtrack.Controller(car)
    tau = c.update(50.0, [50.0, 1.0, 0.0, 0.0], [1.0, 0.0])
    assert np.all(np.isfinite(tau))


def test_cli_writes_what_a_diverging_run_recorded(tmp_path):
    # the paper's k1 = 10 on the light steering channel: out of the chart within the lane change
    stiff = tmp_path / "stiff.toml"
    stiff.write_text('[robot]\nkind = "car"\n[controller]\nk1 = 10.0\n')
    out = tmp_path / "out"
    ran = subprocess.run([sys.executable, "-m", "nhtrack", "run", str(stiff), "--out", str(out)],
                         capture_output=True, text=True)
    assert ran.returncode == 2 and "diverged at t = " in ran.stderr, ran.stderr
    result = json.loads((out / "metrics.json").read_text())
    assert 2.0 < result["diverged"]["time"] < 10.0
    with np.load(out / "trajectory.npz") as z:
        assert z["t"][-1] <= result["diverged"]["time"] and np.isfinite(z["q"]).all()
