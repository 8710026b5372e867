"""nhtrack's controller on a robot it does not simulate: the paper's robot in MuJoCo."""

import numpy as np
import pytest

pytest.importorskip("mujoco")

import nhtrack  # noqa: E402
from nhtrack import mujoco_robot  # noqa: E402

FEASIBLE = nhtrack.Scenario.from_toml(mujoco_robot.FEASIBLE)


def test_the_model_is_the_papers_robot():
    import mujoco

    model = mujoco_robot.load_model(friction=0.8)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert sum(model.body_mass) == pytest.approx(0.5)
    # open loop: equal torques accelerate along the heading at 2 tau / (R m0) (plus ~2 % for the
    # wheels' spin inertia), opposite torques turn it at 2 L tau / (R I0)
    for tau, index, expected in (([0.05, 0.05], 0, 2 * 0.05 / (0.1 * 0.5)),
                                 ([0.05, -0.05], 1, 2 * 0.05 / (0.1 * 0.5))):
        mujoco_robot.place(model, data, [0, 0, 0.3])
        data.ctrl[:] = tau
        for _ in range(200):
            mujoco.mj_step(model, data)
        _, v = mujoco_robot.measure(data)
        assert v[index] / 0.2 == pytest.approx(expected, rel=0.04)
        assert abs(v[1 - index]) < 1e-2 * abs(v[index])


@pytest.mark.parametrize("friction, rate", [(0.8, 200.0), (0.8, 1000.0), (2.0, 200.0), (2.0, 1000.0)])
def test_feasible_scenario_tracks_on_mujoco(friction, rate):
    log = mujoco_robot.run(FEASIBLE, friction=friction, rate=rate, t_end=10.0)
    assert len(log["t"]) == round(10.0 * rate) + 1  # ran to the end
    late = log["error"][log["t"] >= 5.0]
    assert late.max() <= 0.1, late.max()
    assert log["tilt"].max() < 2.0 and abs(log["height"] - 0.1).max() < 5e-3
    assert np.abs(log["tau"]).max() <= FEASIBLE.get("robot.torque_limit")
    # the heading wrapped on the way (q is reported wrapped, the controller lifts it)
    assert log["q"][-1, 2] > np.pi


def test_another_reasonable_model_of_the_robot_also_tracks():
    # casters closer in and touching the floor, heavier wheels: the same robot, built otherwise
    xml = mujoco_robot.MODEL.read_text()
    xml = xml.replace('pos="0.6 0 -0.048"', 'pos="0.3 0 -0.05"').replace(
        'pos="-0.6 0 -0.048"', 'pos="-0.3 0 -0.05"')
    xml = xml.replace('mass="0.01" diaginertia="2.5e-5 5e-5 2.5e-5"',
                      'mass="0.05" diaginertia="1.25e-4 2.5e-4 1.25e-4"').replace(
        'mass="0.48" diaginertia="0.24 0.24 0.47995"', 'mass="0.4" diaginertia="0.2 0.2 0.39975"')
    assert xml != mujoco_robot.MODEL.read_text()
    log = mujoco_robot.run(FEASIBLE, friction=0.8, rate=500.0, t_end=10.0, xml=xml)
    assert log["error"][log["t"] >= 5.0].max() <= 0.1


def test_the_papers_gains_tip_the_physical_robot_over():
    log = mujoco_robot.run(nhtrack.Scenario.paper(), friction=1.0, rate=1000.0, t_end=2.0)
    assert np.abs(log["tau"][0]).max() > 70.0  # the law asks for ~78 N m at t = 0
    assert log["tilt"].max() > 45.0 and log["t"][-1] < 0.5  # over in a fraction of a second


def test_bad_arguments():
    with pytest.raises(ValueError, match="friction"):
        mujoco_robot.load_model(friction=0.0)
    with pytest.raises(ValueError, match="rate"):
        mujoco_robot.run(FEASIBLE, rate=3000.0)  # 1/3000 s is not a multiple of 1 ms
