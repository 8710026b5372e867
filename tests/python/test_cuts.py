"""A run is a function of the scenario and the absolute time, however it is cut."""

import pickle
from pathlib import Path

import numpy as np
import pytest

import nhtrack

ROOT = Path(__file__).resolve().parents[2]


def noisy(mode="continuous"):
    # sensor noise redrawn at 1 kHz with dt = 1 ms: a sample index that moved by one step
    # would change the noise, and the run
    return nhtrack.Scenario.from_toml(ROOT / "scenarios" / "uncertain_robot.toml").with_values(
        {"simulation.mode": mode, "simulation.t_end": 2.0, "simulation.log_every": 1})


def final(sim):
    s = sim.state
    return np.concatenate([s.q, s.v, s.weights.ravel()])


def test_split_runs_steps_and_a_pickled_resume_equal_one_run():
    one = nhtrack.Simulator(noisy())
    one.run(t_end=2.0)
    split = nhtrack.Simulator(noisy())
    split.run(t_end=1.0)
    split.run(t_end=2.0)
    np.testing.assert_array_equal(final(split), final(one))
    stepped = nhtrack.Simulator(noisy())
    for _ in range(2000):
        stepped.step(1e-3)
    np.testing.assert_array_equal(final(stepped), final(one))
    assert stepped.time == 2000 * 1e-3
    half = nhtrack.Simulator(noisy())
    half.run(t_end=0.7)
    resumed = pickle.loads(pickle.dumps(half))
    resumed.run(t_end=2.0)
    np.testing.assert_array_equal(final(resumed), final(one))
    # after the steps a run to an absolute time needs no step of its own
    stepped.run(t_end=2.0)
    np.testing.assert_array_equal(final(stepped), final(one))


def test_runs_to_rounded_times_are_not_refused():
    sim = nhtrack.Simulator()
    refused = 0
    for k in range(300):
        try:
            sim.run(t_end=(k + 1) * 1e-3, dt=1e-3)
        except ValueError:
            refused += 1
    assert refused == 0
    whole = nhtrack.Simulator()
    whole.run(t_end=0.3, dt=1e-3)
    np.testing.assert_array_equal(final(sim), final(whole))


def test_sampled_split_runs_equal_one_run():
    s = noisy("sampled")
    one = nhtrack.run_scenario(s)
    first = nhtrack.run_scenario(s.with_values({"simulation.t_end": 1.0}))
    np.testing.assert_array_equal(first.q, one.q[: len(first)])
    np.testing.assert_array_equal(first.weights, one.weights[: len(first)])
