"""Property-based fuzzing of every public entry point: only ValueError, TypeError or
nhtrack.DivergenceError may come out, never a crash or a PanicException.

Profiles: the default ("ci", about 2,400 examples over the tests here) runs in CI;
``NHTRACK_HYPOTHESIS_PROFILE=slow python -m pytest tests/python/test_fuzz.py`` runs
about 12,000.
"""

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nhtrack

settings.register_profile("ci", max_examples=400, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("slow", max_examples=2000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("NHTRACK_HYPOTHESIS_PROFILE", "ci"))

ALLOWED = (ValueError, TypeError, nhtrack.DivergenceError)

floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e3, max_value=1e3),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, 0.5, 1.0, 10.0]),
)
anything = st.one_of(
    floats,
    st.integers(min_value=-(2**70), max_value=2**70),
    st.text(max_size=5),
    st.booleans(),
    st.none(),
    st.lists(floats, max_size=4),
    st.lists(st.text(max_size=3), max_size=3),
)

KWARGS = ["mass", "inertia", "wheel_radius", "half_axle", "radius", "rate", "q1", "q2", "r1", "r2", "k1",
          "k2", "gamma", "leakage", "boundary", "centers", "width", "input_map", "q0", "v0",
          "integrator", "disturbance_amplitude", "disturbance_frequency", "disturbance_phase"]


def short(sim, t_end, dt, log_every):
    sim.run(t_end=t_end, dt=dt, log_every=log_every)


@given(st.dictionaries(st.sampled_from(KWARGS), anything, max_size=3),
       st.one_of(st.floats(allow_nan=True), st.floats(min_value=0.0, max_value=0.05)),
       # finite positive steps no smaller than 1e-4, so one example never runs millions of steps
       st.one_of(st.floats(min_value=1e-4, max_value=10.0), st.floats(max_value=0.0),
                 st.sampled_from([1e-3, 5e-3, 1e-2, 0.0, -1e-3, math.nan, math.inf, -math.inf])),
       st.one_of(st.integers(min_value=-3, max_value=2**65), st.floats(), st.none()))
def test_simulator_constructor_and_run(kwargs, t_end, dt, log_every):
    try:
        sim = nhtrack.Simulator(**kwargs)
        short(sim, t_end, dt, log_every)
        traj = sim.run(t_end=sim.time + 0.01, dt=1e-3)
        assert np.isfinite(traj.q).all()
    except ALLOWED:
        pass


@given(st.lists(st.one_of(floats, st.sampled_from([1e-3, 1e-2])), min_size=1, max_size=5))
def test_step(dts):
    sim = nhtrack.Simulator.paper()
    for dt in dts:
        try:
            sim.step(dt)
        except ALLOWED:
            pass
    s = sim.state
    assert np.isfinite(s.q).all() and np.isfinite(s.v).all()


KEYS = ["robot.mass", "robot.inertia", "robot.friction", "robot.torque_limit", "robot.disturbance.amplitude",
        "robot.disturbance.noise_amplitude", "robot.sensor.q_std", "nominal.mass", "reference.kind",
        "reference.radius", "reference.rate", "planner.kind", "planner.q1", "controller.kind", "controller.k2",
        "controller.boundary", "controller.switching", "controller.network.width",
        "controller.network.grid_points", "controller.network.signals", "simulation.dt", "simulation.t_end",
        "simulation.seed", "simulation.mode", "simulation.log_every", "robot.nonsense", "nothing"]


@given(st.dictionaries(st.sampled_from(KEYS), anything, max_size=4))
def test_scenario_values_and_run(values):
    try:
        s = nhtrack.Scenario.paper().with_values(
            {**values, "simulation.t_end": 0.02} if "simulation.t_end" not in values else values)
        s.validate()
        if isinstance(s.get("simulation.t_end"), (int, float)) and s.get("simulation.t_end") <= 0.05:
            traj = nhtrack.run_scenario(s)
            assert len(traj) >= 1
    except ALLOWED:
        pass


toml_line = st.one_of(
    st.sampled_from(["[robot]", "[controller]", "[reference]", "[simulation]", "[controller.network]",
                     "kind = \"arc\"", "kind = \"path\"", "mass = 0.0", "mass = -1", "t = [0.0, 1.0]",
                     "rate = 0", "x = [1]", "y = \"a\"", "dt = 1e-3", "t_end = 0.01", "seed = -1",
                     "grid_points = 99", "layout = \"grid\"", "input = \"bogus\""]),
    st.text(max_size=20),
)


@given(st.lists(toml_line, max_size=8))
def test_scenario_from_toml_text(lines):
    try:
        s = nhtrack.Scenario.from_toml_str("\n".join(lines))
        s.validate()
        assert nhtrack.Scenario.from_toml_str(s.to_toml()) == s
    except ALLOWED:
        pass


@given(st.lists(st.dictionaries(st.sampled_from(["robot.mass", "controller.k1", "simulation.seed"]), floats,
                                max_size=2), min_size=0, max_size=4),
       st.one_of(st.none(), st.integers(min_value=-2, max_value=4), st.floats()),
       st.sampled_from(["metrics", "decimated", "full", "bogus"]))
def test_run_batch(points, threads, keep):
    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.02})
    try:
        ss = [base.with_values(p) for p in points]
        table = nhtrack.run_batch(ss, threads=threads, keep=keep)
        assert table.rows == len(ss) or len(ss) == 0
    except ALLOWED:
        pass


@given(st.lists(floats, min_size=0, max_size=8), st.lists(floats, min_size=0, max_size=8))
def test_path_reference(xs, ys):
    n = min(len(xs), len(ys))
    t = list(np.linspace(0.0, 1.0, n)) if n else []
    try:
        s = nhtrack.Scenario.paper().with_values(
            {"reference.kind": "path", "reference.t": t, "reference.x": xs[:n], "reference.y": ys[:n],
             "simulation.t_end": 0.5})
        s.validate()
    except ALLOWED:
        pass


def test_profiles_are_registered():
    assert settings.get_profile("ci").max_examples * 6 >= 2000
    assert settings.get_profile("slow").max_examples * 6 >= 10_000
