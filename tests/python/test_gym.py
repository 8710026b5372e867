"""The Gymnasium environment: the checker, reproducibility, the paper's policy, pictures."""

import math

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import nhtrack  # noqa: E402
import nhtrack.gym  # noqa: E402


def short(**values):
    base = {"simulation.t_end": 2.0}
    base.update(values)
    return nhtrack.Scenario.paper().with_values(base)


def test_env_checker_passes():
    env = gymnasium.make("nhtrack/Tracking-v0", scenario=short(), render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)
    assert env.observation_space.shape == (7,)
    assert env.action_space.dtype == np.float64
    assert env.action_space.high.tolist() == [100.0, 100.0]


def test_the_module_path_form_and_the_torque_limit_bound_the_action():
    env = gymnasium.make("nhtrack.gym:nhtrack/Tracking-v0",
                         scenario=short(**{"robot.torque_limit": 2.5}))
    assert env.action_space.high.tolist() == [2.5, 2.5]
    env.reset(seed=1)
    _, reward, *_ = env.step(np.array([50.0, 50.0]))  # clipped to 2.5
    assert env.unwrapped.plant.held_torque.tolist() == [2.5, 2.5]
    assert reward < 0


def test_observation_is_the_error_in_the_reference_frame():
    env = nhtrack.gym.TrackingEnv(short())
    obs, _ = env.reset()
    # t = 0: q_d = [0, -2, 0] (heading along +x), q = [3, 0, 0.5]
    np.testing.assert_allclose(obs[:3], [-3.0, -2.0, -0.5], atol=1e-12)
    np.testing.assert_allclose(obs[3:], [0.0, 0.0, 2.0, 1.0], atol=1e-12)


def test_reset_with_a_seed_is_reproducible():
    noisy = short(**{"robot.sensor.q_std": [0.01, 0.01, 0.01]})
    runs = []
    for _ in range(2):
        env = nhtrack.gym.TrackingEnv(noisy, initial_noise=0.2)
        obs, _ = env.reset(seed=42)
        trace = [obs]
        for _ in range(50):
            trace.append(env.step(np.array([1.0, -0.5]))[0])
        runs.append(np.array(trace))
    np.testing.assert_array_equal(runs[0], runs[1])
    other, _ = nhtrack.gym.TrackingEnv(noisy, initial_noise=0.2).reset(seed=43)
    assert np.abs(other - runs[0][0]).max() > 1e-3


def test_the_paper_policy_tracks_in_the_env_as_run_scenario_does():
    s = short(**{"simulation.t_end": 6.0})
    env = gymnasium.make("nhtrack/Tracking-v0", scenario=s)
    policy = nhtrack.gym.PaperPolicy(env)
    obs, _ = env.reset(seed=0)
    steps, total = 0, 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        steps, total = steps + 1, total + reward
        if terminated or truncated:
            break
    assert truncated and not terminated and steps == 6000
    assert info["position_error"] < 1e-2
    # the same as the sampled-data simulation of the scenario
    traj = nhtrack.run_scenario(s.with_values({"simulation.mode": "sampled"}))
    q_final = env.unwrapped.plant.state[0]
    np.testing.assert_allclose(q_final, traj.q[-1], atol=1e-12)
    # a policy doing nothing is much worse
    env.reset(seed=0)
    idle = sum(env.step(np.zeros(2))[1] for _ in range(6000))
    assert idle < 10 * total


def test_rgb_frames_show_the_robot_and_the_path():
    env = nhtrack.gym.TrackingEnv(short(), render_mode="rgb_array")
    env.reset()
    frame = env.render()
    assert frame.shape == (400, 400, 3) and frame.dtype == np.uint8
    blue = np.all(frame == (70, 110, 200), axis=-1).sum()
    black = np.all(frame == (20, 20, 20), axis=-1).sum()
    grey = np.all(frame == (150, 150, 150), axis=-1).sum()
    assert blue > 100 and black > 20 and grey > 300
    env.step(np.array([30.0, 30.0]))
    for _ in range(300):
        env.step(np.array([30.0, 30.0]))
    assert np.abs(env.render().astype(int) - frame.astype(int)).sum() > 0  # the robot moved


@pytest.mark.parametrize("kwargs, message", [
    ({"max_error": 0.0}, "max_error"),
    ({"torque_limit": -1.0}, "torque_limit"),
    ({"initial_noise": math.nan}, "initial_noise"),
    ({"render_mode": "video"}, "render_mode"),
])
def test_bad_env_arguments_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        nhtrack.gym.TrackingEnv(short(), **kwargs)


def test_unseeded_resets_draw_new_noise_and_a_seed_fixes_the_sequence():
    import copy
    import pickle

    noisy = short(**{"robot.sensor.q_std": [0.01, 0.01, 0.01]})

    def episodes(env, seed):
        out = [env.reset(seed=seed)[0]]
        out += [env.reset()[0] for _ in range(2)]
        return np.array(out)

    env = nhtrack.gym.TrackingEnv(noisy)
    a = episodes(env, 5)
    assert np.abs(a[1] - a[0]).max() > 1e-4 and np.abs(a[2] - a[1]).max() > 1e-4
    np.testing.assert_array_equal(episodes(nhtrack.gym.TrackingEnv(noisy), 5), a)
    # the env and the policy copy and pickle
    env.reset(seed=1)
    env.step(np.array([1.0, 1.0]))
    for clone in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        np.testing.assert_array_equal(clone.step(np.array([0.5, 0.0]))[0], copy.deepcopy(env).step(np.array([0.5, 0.0]))[0])
    copy.deepcopy(nhtrack.gym.PaperPolicy(env))


def test_bad_actions_and_a_blow_up():
    env = nhtrack.gym.TrackingEnv(short())
    env.reset()
    for bad in (np.zeros((1, 2)), np.zeros(3), 1.0):
        with pytest.raises(ValueError, match="^action must have shape"):
            env.step(bad)
    # not real numbers: refused, not cast (numpy would drop the imaginary part with a warning,
    # read the text "1.5" as a number and None as NaN)
    for bad in ("ab", None, np.zeros(2, complex), np.array([0.0, None], dtype=object), ["1.5", "2"], [[1.0], [1.0, 2.0]],
                np.ma.masked_array([1.0, 2.0], mask=[False, True])):
        with pytest.raises(TypeError, match="^action must be two wheel torques"):
            env.step(bad)
    # real numbers of any type are torques: a Python int past 2^63, a fraction, an object array
    from fractions import Fraction

    for good, value in (([2**70, 0], [2.0**70, 0.0]), ([Fraction(1, 2), 1], [0.5, 1.0]),
                        (np.array([0.25, 1], dtype=object), [0.25, 1.0])):
        a, b = nhtrack.gym.TrackingEnv(short(), torque_limit=1e30), nhtrack.gym.TrackingEnv(short(), torque_limit=1e30)
        a.reset(seed=1)
        b.reset(seed=1)
        np.testing.assert_array_equal(a.step(good)[0], b.step(np.array(value))[0])
    for kwargs, exc in (({"torque_limit": True}, TypeError), ({"initial_noise": "a"}, TypeError),
                        ({"reward_weights": 5}, TypeError), ({"scenario": 5}, TypeError)):
        with pytest.raises(exc, match=next(iter(kwargs))):
            nhtrack.gym.TrackingEnv(**({"scenario": short()} | kwargs))
    assert nhtrack.gym.TrackingEnv(short(), torque_limit=np.float32(5)).torque_limit == 5.0
    light = nhtrack.gym.TrackingEnv(short(**{"robot.mass": 1e-9, "robot.inertia": 1e-9}))
    light.reset()
    for _ in range(100):
        _, _, terminated, _, info = light.step(light.action_space.high)
        if terminated:
            break
    assert terminated and info["diverged"]
