"""Every bad argument raises ValueError naming it."""

import math

import numpy as np
import pytest

import nhtrack

CONSTRUCTOR_CASES = [
    ("mass", 0.0),
    ("mass", -1.0),
    ("mass", math.nan),
    ("inertia", 0.0),
    ("inertia", math.inf),
    ("wheel_radius", 0.0),
    ("half_axle", -0.5),
    ("radius", 0.0),
    ("rate", 0.0),
    ("q1", 0.0),
    ("r1", -1.0),
    ("r2", 0.0),
    ("k1", 0.0),
    ("k2", -1.0),
    ("gamma", 0.0),
    ("leakage", -1.0),
    ("boundary", 0.0),
    ("width", 0.0),
    ("width", math.nan),
]


@pytest.mark.parametrize("field,value", CONSTRUCTOR_CASES)
def test_constructor_rejects(field, value):
    with pytest.raises(ValueError, match=field):
        nhtrack.Simulator(**{field: value})


@pytest.mark.parametrize(
    "field,value",
    [
        ("q2", [10.0]),
        ("q2", [10.0, 0.0]),
        ("q0", [1.0, 2.0]),
        ("q0", [1.0, math.nan, 0.0]),
        ("v0", [1.0, 2.0, 3.0]),
        ("centers", []),
        ("centers", [0.0, math.inf]),
        ("input_map", "nonsense"),
        ("integrator", "rk45"),
        ("disturbance_amplitude", [1.0]),
        ("disturbance_amplitude", [-1.0, 0.0]),
    ],
)
def test_constructor_rejects_arrays_and_names(field, value):
    # the core names the disturbance "disturbance.amplitude[i]"; "." matches either spelling
    with pytest.raises(ValueError, match=field.replace("_", ".", 1) if "disturbance" in field else field):
        nhtrack.Simulator(**{field: value})


@pytest.mark.parametrize(
    "kwargs,field",
    [
        (dict(t_end=1.0, dt=0.0), "dt"),
        (dict(t_end=1.0, dt=-1e-3), "dt"),
        (dict(t_end=1.0, dt=math.nan), "dt"),
        (dict(t_end=-1.0), "t_end"),
        (dict(t_end=math.inf), "t_end"),
        (dict(t_end=1.0, log_every=0), "log_every"),
        (dict(t_end=1.0, log_every=-3), "log_every"),
    ],
)
def test_run_rejects(kwargs, field):
    sim = nhtrack.Simulator.paper()
    with pytest.raises(ValueError, match=field):
        sim.run(**kwargs)
    assert sim.time == 0.0


@pytest.mark.parametrize("dt", [0.0, -1.0, math.nan, math.inf])
def test_step_rejects(dt):
    sim = nhtrack.Simulator.paper()
    with pytest.raises(ValueError, match="dt"):
        sim.step(dt)


def test_set_state_rejects():
    sim = nhtrack.Simulator.paper()
    with pytest.raises(ValueError, match=r"^q must have length 3, got 2"):
        sim.set_state(q=[1.0, 2.0], v=[0.0, 0.0])
    with pytest.raises(ValueError, match="weights"):
        sim.set_state(q=[1.0, 2.0, 3.0], v=[0.0, 0.0], weights=[[0.0, 0.0]])
    with pytest.raises(ValueError, match=r"^v\[0\] must be finite, got NaN"):
        sim.set_state(q=[1.0, 2.0, 3.0], v=[math.nan, 0.0])


def test_divergence_is_an_error_not_nan():
    sim = nhtrack.Simulator(k1=1e6)
    with pytest.raises(nhtrack.DivergenceError, match="diverged") as info:
        sim.run(t_end=5.0, dt=1e-2)
    s = sim.state
    assert all(math.isfinite(x) for x in [*s.q, *s.v])
    e = info.value
    assert 0.0 <= e.time < 5.0 and e.step >= 0
    assert e.last_state.shape == (5 + 18,) and np.isfinite(e.last_state).all()
    assert np.array_equal(e.last_state[:3], s.q) and sim.time == e.time
    traj = e.trajectory
    assert len(traj) >= 1 and np.isfinite(traj.q).all() and traj.t[-1] <= e.time


def test_dt_longer_than_the_run_is_refused():
    with pytest.raises(ValueError, match="dt"):
        nhtrack.Simulator.paper().run(t_end=0.5, dt=1.0)


@pytest.mark.parametrize("value,exc", [(2**70, ValueError), (0, ValueError), (1.5, TypeError), (True, TypeError)])
def test_log_every_must_be_a_positive_integer(value, exc):
    with pytest.raises(exc, match="log_every"):
        nhtrack.Simulator.paper().run(t_end=0.01, log_every=value)


@pytest.mark.parametrize("value", [np.array([1.0, 2.0, 3.0], dtype=np.float32), np.array([1, 2, 3]), (1.0, 2, 3.0),
                                   [1.0, 2.0, 3.0]])
def test_real_sequences_of_any_real_dtype_are_accepted(value):
    assert np.array_equal(nhtrack.Simulator(q0=value).state.q, [1.0, 2.0, 3.0])


@pytest.mark.parametrize("value,what", [
    (np.zeros((3, 1)), "2 dimensions"),
    (np.array([1 + 1j, 2, 3]), "complex128"),
    (np.array(["a", "b", "c"]), "dtype"),
    ("abc", "str"),
    ([1.0, "a", 2.0], "index 1"),
    ([1.0, 2.0, 1j], "index 2"),
])
def test_other_arrays_are_rejected_naming_the_field(value, what):
    with pytest.raises(TypeError, match=f"q0 must be a 1-d sequence of real numbers.*{what}"):
        nhtrack.Simulator(q0=value)
