"""The car-like robot as components: Plant, Controller, Reference, sampled mode, the Gymnasium
environment, the car's defaults, its path chart and the shipped scenarios by name."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import nhtrack

CAR = nhtrack.SCENARIOS / "car_lane_change.toml"


@pytest.fixture(scope="module")
def car():
    return nhtrack.Scenario.from_toml(CAR)


def sampled(car, t_end=2.0):
    return car.with_values({"simulation.mode": "sampled", "simulation.t_end": t_end,
                            "simulation.log_every": 1})


def test_a_users_loop_of_plant_and_controller_is_sampled_mode_bit_for_bit(car):
    s = sampled(car)
    traj = nhtrack.run_scenario(s)
    plant, ctrl = nhtrack.Plant(s), nhtrack.Controller(s)
    assert plant.state[0].shape == (4,) and "q=[0, 0.2, 0.1, 0]" in repr(plant)
    q_log, tau_log = [], []
    for k in range(2001):
        t = k * 1e-3
        q, v = plant.measure()
        tau = ctrl.update(t, q, v)
        q_log.append(plant.state[0])
        tau_log.append(ctrl.last.tau_law)
        if k < 2000:
            plant.step(tau, 1e-3)
    np.testing.assert_array_equal(np.array(q_log), traj.q)
    np.testing.assert_array_equal(np.array(tau_log), traj.tau)
    # it tracks: after the lane change the offset of 0.2 m is gone
    whole = nhtrack.metrics(nhtrack.run_scenario(sampled(car, 10.0)))
    assert whole.position.final < 5e-3
    # and it is not the continuous run: the torque is held between ticks
    continuous = nhtrack.run_scenario(s.with_values({"simulation.mode": "continuous"}))
    assert not np.array_equal(continuous.q, traj.q)
    assert np.abs(continuous.q - traj.q).max() < 1e-3


def test_the_car_plant_steps_pickles_and_names_bad_input(car):
    p = nhtrack.Plant(car)
    q0, v0 = p.state
    np.testing.assert_array_equal(q0, car.get("initial.q"))
    # the car's kinematics: x' = v cos(theta), theta' = v tan(phi) / l
    dq, dv = p.derivative([0.0, 0.0, 0.3, 0.2], [1.5, 0.1], [0.0, 0.0])
    np.testing.assert_allclose(dq, [1.5 * math.cos(0.3), 1.5 * math.sin(0.3), 1.5 * math.tan(0.2) / 0.5, 0.1],
                               rtol=1e-14)
    p.step([1.0, 0.1], 1e-3)
    copy = pickle.loads(pickle.dumps(p))
    for plant in (p, copy):
        plant.step([1.0, 0.1], 1e-3)
    np.testing.assert_array_equal(copy.state[0], p.state[0])
    np.testing.assert_array_equal(copy.held_torque, [1.0, 0.1])
    with pytest.raises(ValueError, match="q.*4"):
        p.set_state([0.0, 0.0, 0.0], [1.0, 0.0])
    p.set_state([1.0, 2.0, 0.1, 0.05], [1.0, 0.0], time=0.5)
    assert p.time == 0.5 and p.state[0].tolist() == [1.0, 2.0, 0.1, 0.05]
    p.reset()
    np.testing.assert_array_equal(p.state[0], q0)


def test_the_cars_reference_is_the_runs(car):
    traj = nhtrack.run_scenario(car.with_values({"simulation.t_end": 3.0}))
    r = nhtrack.Reference(car)
    assert r.horizon == math.inf
    poses = r.poses(traj.t)
    assert poses.shape == (len(traj), 4)
    np.testing.assert_array_equal(poses, traj.q_ref)
    q, v, v_dot = r.sample(2.5)
    assert q.shape == (4,) and v.shape == (2,) and v_dot.shape == (2,)
    # phi_d = atan(l kappa) in the manoeuvre, and the speed is the lane change's
    assert q[3] != 0.0 and abs(v[0] - 1.0) < 1e-3


def test_the_gym_env_drives_the_car_and_the_papers_law_tracks(car):
    pytest.importorskip("gymnasium")
    import nhtrack.gym as ng

    env = ng.TrackingEnv(car, render_mode="rgb_array")
    assert env.observation_space.shape == (8,)
    obs, info = env.reset(seed=1)
    assert obs.shape == (8,) and info["q"].shape == (4,)
    # e_lat is the 0.2 m offset to the right of the lane, e_theta the 0.1 rad
    assert obs[1] == pytest.approx(-0.2, abs=1e-12) and obs[2] == pytest.approx(-0.1, abs=1e-12)
    policy = ng.PaperPolicy(env)
    for _ in range(env.steps_per_episode):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        assert not terminated
    assert truncated and info["position_error"] < 5e-3 and abs(obs[3]) < 1e-2
    frame = env.render()
    assert frame.shape == (400, 400, 3)
    # the car is drawn: chassis blue and wheels black pixels
    assert ((frame == (70, 110, 200)).all(axis=2)).sum() > 50
    assert ((frame == (20, 20, 20)).all(axis=2)).sum() > 10


def test_the_cars_defaults_fill_what_a_car_scenario_leaves_out(car):
    assert nhtrack.Scenario.car() == car
    assert nhtrack.Scenario.from_dict({"robot": {"kind": "car"}}) == car
    assert nhtrack.Scenario.paper().with_values({"robot.kind": "car"}) == car
    short = nhtrack.Scenario.from_toml_str('[robot]\nkind = "car"\n[reference]\nwidth = 2.0\n')
    assert short.get("reference.kind") == "lane_change" and short.get("reference.width") == 2.0
    assert short.get("controller.k1") == [5.0, 2.0] and short.get("planner.q2") == [1.0, 1.0, 1.0]
    # and back: a unicycle from a car starts from the paper
    assert car.with_values({"robot.kind": "unicycle"}) == nhtrack.Scenario.paper()
    assert nhtrack.Simulator(nhtrack.Scenario.car()).state.q.shape == (4,)


def test_the_car_follows_a_circle_in_its_path_chart():
    s = nhtrack.Scenario.from_toml("car_circle")
    assert s == nhtrack.Scenario.from_toml(nhtrack.SCENARIOS / "car_circle.toml")
    assert s.get("planner.chart") == "path"
    traj = nhtrack.run_scenario(s)
    assert traj.q[-1, 2] > 2 * math.pi  # once round
    m = nhtrack.metrics(traj)
    assert m.position.final < 1e-3 and m.heading.final < 1e-3
    # the world chart cannot hold it, and says which chart can
    with pytest.raises(ValueError, match='^reference.*theta_d.*chart = "path"'):
        s.with_values({"planner.chart": "world"})


def test_components_take_a_shipped_scenario_by_name():
    for cls in (nhtrack.Simulator, nhtrack.Plant, nhtrack.Controller, nhtrack.Reference):
        assert cls("car_circle").scenario == nhtrack.Scenario.from_toml("car_circle")
    with pytest.raises(ValueError, match="no shipped scenario of that name.*car_circle"):
        nhtrack.Scenario.from_toml("nosuch")
    with pytest.raises(ValueError, match="no shipped scenario of that name"):
        nhtrack.Simulator("nosuch")


def test_the_circles_heading_winds_with_the_robots():
    traj = nhtrack.run_scenario(nhtrack.Scenario.from_toml("car_circle"))
    assert traj.q_ref[-1, 2] > 2 * math.pi  # not atan2's (-pi, pi]
    assert abs(nhtrack.summary(traj).final_error.theta) < 1e-3
    assert nhtrack.summary(traj).settling_time[0.01] is not None
    np.testing.assert_allclose(nhtrack.Reference("car_circle").poses([0.0, 10.0])[:, 2], [0.0, 4.0])


def test_the_unicycles_keys_are_refused_on_a_car_whatever_their_value(car):
    for values in ({"robot.half_axle": 1.0}, {"robot.sensor.rate": 1000.0}, {"robot": {"half_axle": 0.5}}):
        with pytest.raises(ValueError, match="^robot.(half_axle|sensor).*unicycle"):
            car.with_values(values)
    with pytest.raises(ValueError, match="^robot.half_axle"):
        nhtrack.Scenario.from_toml_str('[robot]\nkind = "car"\nhalf_axle = 1.0\n')
    # and the car's keyword overrides
    s = nhtrack.Simulator(car, wheelbase=0.6, steering_inertia=0.03).scenario
    assert s.get("robot.wheelbase") == 0.6 and s.get("robot.steering_inertia") == 0.03
    assert nhtrack.Simulator.car().scenario == car


def test_a_heading_a_whole_turn_on_is_the_same_start_and_set_state_checks_the_chart(car):
    turned = car.with_values({"initial.q": [0.0, 0.2, 0.1 + 2 * math.pi, 0.0]})
    a = nhtrack.run_scenario(turned.with_values({"simulation.t_end": 1.0}))
    b = nhtrack.run_scenario(car.with_values({"simulation.t_end": 1.0}))
    np.testing.assert_allclose(a.q[:, :2], b.q[:, :2], atol=1e-9)
    sim = nhtrack.Simulator(car)
    with pytest.raises(ValueError, match="^q: .*robot.phi"):
        sim.set_state([0.0, 0.2, 0.1, 1.6], [1.0, 0.0])
    sim.step()  # the failed set_state left the simulator as it was
    assert sim.time == pytest.approx(1e-3)
