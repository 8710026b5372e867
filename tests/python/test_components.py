"""nhtrack.Plant and nhtrack.Controller: the robot and the controller as separate components."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pytest

import nhtrack

ROOT = Path(__file__).resolve().parents[2]


def uncertain(**extra):
    """The uncertain robot (noise, friction, disturbance), sampled at 1 kHz, a binding limit."""
    values = {
        "simulation.mode": "sampled",
        "simulation.control_period": 1e-3,
        "simulation.dt": 1e-3,
        "simulation.t_end": 2.0,
        "simulation.log_every": 1,
        "robot.torque_limit": 20.0,
        # a network that adapts (the paper's is inert), so the weights are part of the check
        "controller.network.input": "error",
        "controller.network.width": 5.0,
    }
    values.update(extra)
    return nhtrack.Scenario.from_toml(ROOT / "scenarios" / "uncertain_robot.toml").with_values(values)


def loop(scenario, n, period):
    """A user's loop of Plant and Controller; records what the sampled log records."""
    plant, ctrl = nhtrack.Plant(scenario), nhtrack.Controller(scenario)
    rec = {"q": [], "v": [], "tau": [], "tau_applied": [], "weights": [], "u_star": []}
    for k in range(n + 1):
        t = k * period
        q, v = plant.measure()
        tau = ctrl.update(t, q, v)
        last = ctrl.last
        state = plant.state
        rec["q"].append(state[0])
        rec["v"].append(state[1])
        rec["tau"].append(last.tau_law)
        rec["tau_applied"].append(plant.applied_torque(tau))
        rec["weights"].append(ctrl.weights)
        rec["u_star"].append(last.u_star)
        if k < n:
            plant.step(tau, period)
    return {k: np.array(v) for k, v in rec.items()}, plant, ctrl


def test_plant_and_controller_reproduce_sampled_mode_bit_for_bit():
    s = uncertain()
    traj = nhtrack.run_scenario(s)
    rec, _, ctrl = loop(s, 2000, 1e-3)
    assert len(traj) == 2001
    for field in rec:
        np.testing.assert_array_equal(rec[field], getattr(traj, field), err_msg=field)
    # the check is not empty: the limit binds, noise and adaptation act
    assert np.abs(traj.tau).max() > 20.0
    assert np.abs(traj.tau_applied).max() == 20.0
    assert np.abs(traj.weights[-1]).max() > 0.0
    assert ctrl.last.tau.tolist() == np.clip(ctrl.last.tau_law, -20, 20).tolist()


@pytest.mark.parametrize("kind", ["regressor", "integral"])
def test_the_classical_baselines_run_as_components_too(kind):
    s = uncertain(**{"controller.kind": kind, "controller.switching": "boundary", "simulation.t_end": 0.5})
    traj = nhtrack.run_scenario(s)
    rec, _, ctrl = loop(s, 500, 1e-3)
    for field in rec:
        np.testing.assert_array_equal(rec[field], getattr(traj, field), err_msg=field)
    # the regressor's weights are its estimate [m, I, d1, d2], from the nominal model; the
    # integral's are the integral of u_e, from zero
    start = traj.weights[0].ravel()
    if kind == "regressor":
        nominal = s.to_dict()["nominal"]
        robot = s.to_dict()["robot"]
        expected = [nominal.get("mass", robot["mass"]), nominal.get("inertia", robot["inertia"]),
                    *nominal.get("friction", robot["friction"])]
        np.testing.assert_array_equal(start, expected)
    else:
        np.testing.assert_array_equal(start, [0.0, 0.0])
    assert np.abs(traj.weights[-1].ravel() - start).max() > 1e-6  # it adapts
    assert ctrl.weights.size == start.size


def test_substeps_reproduce_sampled_mode_with_a_finer_plant_step():
    s = uncertain(**{"simulation.dt": 2.5e-4, "simulation.t_end": 0.5})
    traj = nhtrack.run_scenario(s)
    plant, ctrl = nhtrack.Plant(s), nhtrack.Controller(s)
    for k in range(501):
        tau = ctrl.update(k * 1e-3, *plant.measure())
        np.testing.assert_array_equal(plant.state[0], traj.q[k])
        if k < 500:
            plant.step(tau, 1e-3, substeps=4)


def test_the_plant_clock_keeps_to_its_grid_and_pickles():
    p = nhtrack.Plant()
    for _ in range(1000):
        p.step((0.1, -0.1), 1e-3)
    assert p.time == 1000 * 1e-3  # not the rounded sum of 1000 increments
    total = 0.0
    for _ in range(1000):
        total += 1e-3
    assert total != 1.0  # the check means something
    copy = pickle.loads(pickle.dumps(p))
    for plant in (p, copy):
        for _ in range(500):
            plant.step((0.2, 0.1), 1e-3)
    assert copy.time == p.time == 1000 * 1e-3 + 500 * 1e-3 or copy.time == p.time
    np.testing.assert_array_equal(copy.state[0], p.state[0])


def test_plant_matches_an_independent_rk4_of_the_unicycle():
    # the paper's robot (29) under a held torque, integrated in numpy
    m0, i0, r, half = 0.5, 0.5, 0.1, 1.0

    def f(x, tau):
        th = x[2]
        return np.array([x[3] * math.cos(th), x[3] * math.sin(th), x[4],
                         (tau[0] + tau[1]) / (r * m0), half * (tau[0] - tau[1]) / (r * i0)])

    p = nhtrack.Plant()
    x = np.array([3.0, 0.0, 0.5, 0.0, 0.0])
    h = 1e-3
    for k in range(300):
        tau = np.array([0.3 * math.sin(0.01 * k), 0.2])
        k1 = f(x, tau)
        k2 = f(x + h / 2 * k1, tau)
        k3 = f(x + h / 2 * k2, tau)
        k4 = f(x + h * k3, tau)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        p.step(tau, h)
    q, v = p.state
    np.testing.assert_allclose(np.concatenate([q, v]), x, rtol=0, atol=1e-12)
    dq, dv = p.derivative(q, v, [0.3, 0.2])
    np.testing.assert_allclose(np.concatenate([dq, dv]), f(x, [0.3, 0.2]), atol=1e-12)


def test_torque_limit_derivative_and_reset():
    p = nhtrack.Plant(mass=2.0)
    assert p.torque_limit is None
    lim = nhtrack.Plant(nhtrack.Scenario.paper().with_values({"robot.torque_limit": 1.5}))
    np.testing.assert_array_equal(lim.applied_torque([3.0, -0.5]), [1.5, -0.5])
    _, dv = lim.derivative([0, 0, 0], [0, 0], [3.0, 3.0])
    assert dv[0] == pytest.approx(2 * 1.5 / (0.1 * 0.5))  # the limit applies
    _, dv = p.derivative([0, 0, 0], [0, 0], [1.0, 1.0])
    assert dv[0] == pytest.approx(2 * 1.0 / (0.1 * 2.0))  # mass override
    p.step([1.0, 1.0], 0.01)
    assert p.state[1][0] > 0
    p.set_state([1, 2, 3], [0.5, 0.1], time=4.0)
    assert p.time == 4.0 and p.state[0].tolist() == [1, 2, 3]
    p.reset()
    assert p.time == 0.0 and p.state[0].tolist() == [3.0, 0.0, 0.5]
    np.testing.assert_array_equal(p.held_torque, [0.0, 0.0])


def test_a_wrapped_heading_is_never_a_two_pi_error():
    # the paper's circle turns at 1 rad/s: by t = 7 s the heading has wrapped once
    s = nhtrack.Scenario.paper().with_values({"controller.switching": "boundary",
                                              "controller.boundary": 0.2})
    plant, lifted, raw = nhtrack.Plant(s), nhtrack.Controller(s), nhtrack.Controller(s)
    worst = 0.0
    for k in range(9001):
        t = k * 1e-3
        q, v = plant.measure()
        wrapped = q.copy()
        wrapped[2] = math.atan2(math.sin(q[2]), math.cos(q[2]))
        tau = raw.update(t, q, v)
        tau_w = lifted.update(t, wrapped, v)
        worst = max(worst, float(np.abs(tau_w - tau).max()))
        assert abs(lifted.last.q[2] - q[2]) < 1e-9
        if k < 9000:
            plant.step(tau, 1e-3)
    assert worst < 1e-6
    assert plant.state[0][2] > math.pi + 1.0  # the heading did wrap
    # the first update lifts towards the reference's heading (0 at t = 0), not 2 pi away
    c = nhtrack.Controller()
    c.update(0.0, [3.0, 0.0, 0.5 + 2 * math.pi], [0, 0])
    assert c.last.q[2] == pytest.approx(0.5)


def test_controller_weights_advance_over_the_elapsed_time():
    s = nhtrack.Scenario.paper().with_values({"controller.network.input": "error",
                                              "controller.network.width": 20.0})
    c = nhtrack.Controller(s)
    q, v = np.array([0.1, -1.9, 0.05]), np.array([2.0, 1.0])
    c.update(0.0, q, v)
    assert np.all(c.weights == 0.0)  # the first update only evaluates
    rate = c.last.weight_rate
    assert np.abs(rate).max() > 1e-6
    c.update(0.0037, q, v)  # a jittering clock
    np.testing.assert_array_equal(c.weights, 0.0037 * rate)
    before = c.weights
    c.update(0.0037, q, v)  # the same time again changes nothing
    np.testing.assert_array_equal(c.weights, before)
    with pytest.raises(ValueError, match="^t: time went backwards"):
        c.update(0.001, q, v)
    np.testing.assert_array_equal(c.weights, before)
    copy = pickle.loads(pickle.dumps(c))
    np.testing.assert_array_equal(copy.update(0.01, q, v), c.update(0.01, q, v))
    np.testing.assert_array_equal(copy.weights, c.weights)
    c.reset()
    assert c.last is None and c.time is None and np.all(c.weights == 0.0)


@pytest.mark.parametrize(
    "args, message",
    [
        ((0.0, [1.0, float("nan"), 0.0], [0, 0]), r"^q\[1\] must be finite"),
        ((0.0, [1.0, 0.0, 0.0], [0, float("inf")]), r"^v\[1\] must be finite"),
        ((0.0, [1.0, 0.0], [0, 0]), r"^q must have length 3, got 2"),
        ((0.0, np.zeros(4), [0, 0]), r"^q must have length 3, got 4"),
        ((float("nan"), [1.0, 0.0, 0.0], [0, 0]), r"^t must be finite"),
    ],
)
def test_controller_bad_measurements_name_the_argument(args, message):
    c = nhtrack.Controller()
    c.update(0.0, [3.0, 0.0, 0.5], [0.0, 0.0])
    last = c.last
    with pytest.raises(ValueError, match=message):
        c.update(*args)
    np.testing.assert_array_equal(c.last.tau, last.tau)
    assert c.time == 0.0


def test_bad_types_and_plant_inputs():
    c, p = nhtrack.Controller(), nhtrack.Plant()
    with pytest.raises(TypeError, match="^t must be a real number, got str"):
        c.update("1", [3, 0, 0.5], [0, 0])
    with pytest.raises(TypeError, match="^q must be a 1-d sequence"):
        c.update(0.0, "abc", [0, 0])
    with pytest.raises(ValueError, match="^dt must be > 0"):
        p.step([0, 0], 0.0)
    with pytest.raises(ValueError, match=r"^tau\[0\] must be finite"):
        p.step([float("nan"), 0], 1e-3)
    with pytest.raises(ValueError, match="^tau must have length 2, got 3"):
        p.step([0, 0, 0], 1e-3)
    with pytest.raises(ValueError, match="^substeps must be >= 1, got 0"):
        p.step([0, 0], 1e-3, substeps=0)
    with pytest.raises(ValueError, match="^time must be finite"):
        p.set_state([0, 0, 0], [0, 0], time=float("inf"))
    with pytest.raises(TypeError, match="Plant\\(\\) got an unexpected keyword argument 'mas'"):
        nhtrack.Plant(mas=1.0)
    with pytest.raises(ValueError, match="mass"):
        nhtrack.Controller(mass=-1.0)
    assert p.time == 0.0


def test_a_blow_up_is_a_divergence_error_and_leaves_the_plant():
    p = nhtrack.Plant()
    with pytest.raises(nhtrack.DivergenceError):
        p.step([1e12, -1e12], 1.0)
    assert p.state[0].tolist() == [3.0, 0.0, 0.5] and p.time == 0.0


def test_a_users_pd_controller_drives_the_plant_around_the_circle():
    """A Kanayama-style kinematic law on the error in the reference's frame, and a PD on
    the velocities: a user's own controller, nhtrack only simulates."""
    plant, ref = nhtrack.Plant(), nhtrack.Reference()
    m0, i0, r, half = 0.5, 0.5, 0.1, 1.0
    dt, errors = 1e-3, []
    for k in range(10001):
        t = k * dt
        (x, y, th), (v1, v2) = plant.measure()
        qd, vd, _ = ref.sample(t)
        c, s = math.cos(th), math.sin(th)
        ex, ey = c * (qd[0] - x) + s * (qd[1] - y), -s * (qd[0] - x) + c * (qd[1] - y)
        eth = math.atan2(math.sin(qd[2] - th), math.cos(qd[2] - th))
        v_cmd = vd[0] * math.cos(eth) + 1.0 * ex
        w_cmd = vd[1] + vd[0] * (4.0 * ey + 4.0 * math.sin(eth))
        force, torque = m0 * 20.0 * (v_cmd - v1), i0 * 20.0 * (w_cmd - v2)
        tau1 = r / 2 * (force + torque / half)
        tau2 = r / 2 * (force - torque / half)
        errors.append(math.hypot(qd[0] - x, qd[1] - y))
        if k < 10000:
            plant.step((tau1, tau2), dt)
    assert errors[0] > 3.0
    assert max(errors[-2000:]) < 0.02, max(errors[-2000:])


def test_reference_samples_the_circle():
    ref = nhtrack.Reference(radius=3.0)
    q, v, vdot = ref.sample(1.0)
    np.testing.assert_allclose(q, [3 * math.sin(1), -3 * math.cos(1), 1.0], atol=1e-14)
    np.testing.assert_allclose(v, [3.0, 1.0])
    np.testing.assert_allclose(vdot, [0.0, 0.0])
    poses = ref.poses(np.array([0.0, 1.0]))
    np.testing.assert_allclose(poses[1], q)
    assert ref.horizon == math.inf


def short_path(t_last=4.0):
    t = np.linspace(0, t_last, 41)
    return nhtrack.Scenario.paper().with_values({
        "reference.kind": "path", "reference.t": t, "reference.x": 3 * np.sin(0.6 * t),
        "reference.y": -1.5 * np.cos(0.6 * t), "initial.q": [0.5, -2, 0],
        "controller.switching": "boundary", "simulation.t_end": t_last})


def test_a_finite_reference_refuses_times_outside_its_range():
    s = short_path()
    with pytest.raises(ValueError, match=r"^simulation.t_end: 10.0 is beyond the reference's horizon t = 4.0"):
        s.with_values({"simulation.t_end": 10.0}).validate()
    ref, ctrl = nhtrack.Reference(s), nhtrack.Controller(s)
    with pytest.raises(ValueError, match=r"^t: 6.0 is outside the reference's time range \[0, 4.0\]"):
        ref.sample(6.0)
    with pytest.raises(ValueError, match=r"^t\[1\]: -1.0 is outside"):
        ref.poses([0.0, -1.0])
    np.testing.assert_allclose(ref.poses([0, 1])[1], ref.sample(1.0)[0])  # lists of ints too
    with pytest.raises(ValueError, match=r"^t: 6.0 is outside the reference's time range"):
        ctrl.update(6.0, [0, -2, 0], [0, 0])
    with pytest.raises(ValueError, match=r"^t: -0.5 is outside"):
        ctrl.update(-0.5, [0, -2, 0], [0, 0])
    assert ctrl.time is None
    with pytest.raises(ValueError, match=r"^time: -3.0 is outside"):
        nhtrack.Simulator().set_state([3, 0, 0.5], [0, 0], time=-3.0)
    late = np.linspace(2.0, 6.0, 41)
    with pytest.raises(ValueError, match=r"^reference.t: the path must start at t <= 0"):
        nhtrack.Scenario.paper().with_values({
            "reference.kind": "path", "reference.t": late, "reference.x": np.sin(late),
            "reference.y": -np.cos(late)}).validate()


def test_components_take_a_path_and_check_the_whole_scenario():
    path = ROOT / "scenarios" / "feasible.toml"
    for cls in (nhtrack.Plant, nhtrack.Controller, nhtrack.Reference, nhtrack.Simulator):
        assert cls(str(path)).scenario == nhtrack.Scenario.from_toml(path)
        with pytest.raises(TypeError, match="^scenario must be a Scenario, the path of a TOML file"):
            cls(5)
        with pytest.raises(ValueError, match="integrator"):
            cls(integrator="bogus")  # not this part's key, still checked
        with pytest.raises(ValueError, match="width"):
            cls(width=0.0)


def test_plant_pickles_its_held_torque_and_names_bad_substeps():
    p = nhtrack.Plant()
    p.step([0.7, -0.2], 1e-3)
    copy = pickle.loads(pickle.dumps(p))
    np.testing.assert_array_equal(copy.held_torque, [0.7, -0.2])
    for bad, exc in ((-1, ValueError), (10**20, ValueError), (1.5, TypeError), (True, TypeError)):
        with pytest.raises(exc, match="^substeps must be"):
            p.step([0, 0], 1e-3, substeps=bad)
    ref = nhtrack.Reference(radius=3.0)
    again = pickle.loads(pickle.dumps(ref))
    np.testing.assert_array_equal(again.sample(1.0)[0], ref.sample(1.0)[0])


def test_a_sampled_divergence_keeps_its_whole_error():
    s = nhtrack.Scenario.from_toml(ROOT / "scenarios" / "kanayama.toml").with_values({
        "simulation.mode": "sampled", "simulation.control_period": 0.2, "simulation.dt": 0.001,
        "simulation.t_end": 50.0})
    with pytest.raises(nhtrack.DivergenceError) as info:
        nhtrack.run_scenario(s)
    e = info.value
    assert "(step " in str(e) and ": " in str(e).split("(step")[1]  # the reason, not only the time
    assert e.step == round(e.time / 0.2)  # ticks, not plant substeps
    assert np.all(np.isfinite(e.last_state)) and len(e.last_state) == 5
    assert len(e.trajectory) > 0


def test_friction_needed_of_a_non_finite_run_is_unknown_not_zero():
    traj = nhtrack.run_scenario(nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.01}))
    v = np.asarray(traj.v).ravel()
    tau = np.full(2 * len(traj), np.nan)
    f = nhtrack._core.friction_needed(np.asarray(traj.t), v, tau, 0.5, 0.1)
    assert math.isnan(f["peak"])
    with pytest.raises(TypeError, match="^scenario must be the run's Scenario"):
        nhtrack.friction_needed(traj, "paper")


@pytest.mark.parametrize("kind, rows", [("regressor", 2), ("integral", 1)])
def test_a_simulator_of_a_classical_baseline_has_state_pickles_and_resumes(kind, rows):
    s = nhtrack.Scenario.paper().with_values({"controller.kind": kind, "controller.gamma": 100.0})
    sim = nhtrack.Simulator(s)
    assert sim.state.weights.shape == (rows, 2) == nhtrack.Controller(s).weights.shape
    sim.run(t_end=0.5)
    again = pickle.loads(pickle.dumps(sim))
    np.testing.assert_array_equal(again.state.weights, sim.state.weights)
    assert np.isfinite(sim.evaluate().tau).all()
    fresh = nhtrack.Simulator(s)
    st = sim.state
    fresh.set_state(st.q, st.v, weights=st.weights, time=sim.time)
    sim.run(t_end=1.0)
    fresh.run(t_end=1.0)
    np.testing.assert_array_equal(fresh.state.q, sim.state.q)


def test_a_sampled_divergence_points_to_the_control_period():
    s = nhtrack.Scenario.paper().with_values({"controller.kind": "regressor", "simulation.mode": "sampled",
                                              "controller.gamma": 1.0})
    with pytest.raises(nhtrack.DivergenceError, match="a shorter simulation.control_period may help"):
        nhtrack.run_scenario(s)
