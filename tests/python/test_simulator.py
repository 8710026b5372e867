"""The stepping simulator from Python: shapes, run vs step, convergence, state handling."""

import sys
import threading
import time

import numpy as np
import pytest

import nhtrack

FIELDS = {
    "t": (1,),
    "q": (3,),
    "q_ref": (3,),
    "v": (2,),
    "u": (2,),
    "u_star": (2,),
    "tau": (2,),
    "tau_applied": (2,),
    "weights": (9, 2),
    "psi_max": (1,),
}


def test_trajectory_shapes_and_dtypes(paper_traj):
    n = len(paper_traj)
    assert n == 10_001
    for name, tail in FIELDS.items():
        a = getattr(paper_traj, name)
        assert isinstance(a, np.ndarray), name
        assert a.dtype == np.float64, name
        expect = (n,) if tail == (1,) else (n, *tail)
        assert a.shape == expect, name
        assert a.flags["C_CONTIGUOUS"], name
    assert paper_traj.t[0] == 0.0 and paper_traj.t[-1] == pytest.approx(10.0, abs=1e-12)
    assert np.allclose(np.diff(paper_traj.t), 1e-3, atol=1e-12)


def test_reference_is_the_papers_circle(paper_traj):
    t = paper_traj.t
    expect = np.stack([2 * np.sin(t), -2 * np.cos(t), t], axis=1)
    assert np.max(np.abs(paper_traj.q_ref - expect)) < 1e-12


def test_paper_preset_converges(paper_traj):
    err = np.linalg.norm(paper_traj.q[-1] - paper_traj.q_ref[-1])
    assert err < 1e-3
    start = np.linalg.norm(paper_traj.q[0] - paper_traj.q_ref[0])
    assert start == pytest.approx(np.sqrt(9 + 4 + 0.25))


def test_run_equals_the_same_number_of_steps():
    a = nhtrack.Simulator.paper()
    traj = a.run(t_end=0.5, dt=1e-3, log_every=1)
    b = nhtrack.Simulator.paper()
    for _ in range(500):
        b.step(1e-3)
    assert b.time == pytest.approx(0.5, abs=1e-12)
    sa, sb = a.state, b.state
    assert np.max(np.abs(sa.q - sb.q)) < 1e-10
    assert np.max(np.abs(sa.v - sb.v)) < 1e-10
    assert np.max(np.abs(sa.weights - sb.weights)) < 1e-14
    assert np.max(np.abs(traj.q[-1] - sb.q)) < 1e-10
    assert np.array_equal(traj.weights[-1], sa.weights)


def test_log_every_decimates():
    full = nhtrack.Simulator.paper().run(t_end=1.0, dt=1e-3, log_every=1)
    dec = nhtrack.Simulator.paper().run(t_end=1.0, dt=1e-3, log_every=10)
    assert len(dec) == 101
    assert np.array_equal(dec.q, full.q[::10])
    assert np.array_equal(dec.tau, full.tau[::10])


def test_reset_and_state():
    sim = nhtrack.Simulator.paper()
    sim.run(t_end=0.2)
    assert sim.time == pytest.approx(0.2)
    sim.reset()
    assert sim.time == 0.0
    s = sim.state
    assert np.array_equal(s.q, [3.0, 0.0, 0.5])
    assert np.array_equal(s.v, [0.0, 0.0])
    assert s.weights.shape == (9, 2) and not s.weights.any()


def test_run_continues_from_the_current_time():
    sim = nhtrack.Simulator.paper()
    first = sim.run(t_end=0.3)
    second = sim.run(t_end=0.6)
    whole = nhtrack.Simulator.paper().run(t_end=0.6)
    assert second.t[0] == pytest.approx(0.3)
    assert np.max(np.abs(second.q[-1] - whole.q[-1])) < 1e-10
    assert np.array_equal(first.q[-1], second.q[0])


def test_keyword_overrides_change_one_number():
    heavy = nhtrack.Simulator(mass=2.0)
    assert heavy.scenario.get("robot.mass") == 2.0
    assert heavy.scenario.get("robot.inertia") == 0.5
    assert heavy.scenario == nhtrack.Scenario.paper().with_values({"robot.mass": 2.0})
    a = nhtrack.Simulator.paper().run(t_end=0.5)
    b = heavy.run(t_end=0.5)
    assert np.max(np.abs(a.q[-1] - b.q[-1])) > 1e-3


def test_boundary_layer_gives_smooth_torque():
    traj = nhtrack.Simulator(boundary=0.05).run(t_end=10.0)
    assert np.linalg.norm(traj.q[-1] - traj.q_ref[-1]) < 1e-3
    # in steady state the stage-1 and applied torques agree when nothing switches
    late = slice(8000, -1)
    assert np.max(np.abs(traj.tau[late] - traj.tau_applied[late])) < 1e-3


def test_applied_torque_is_what_moved_the_robot(paper_traj):
    # with no disturbance: v[k+1] - v[k] = h M1^-1 B1 tau_applied[k]
    r, l, m0, i0, h = 0.1, 1.0, 0.5, 0.5, 1e-3
    tau = paper_traj.tau_applied[:-1]
    force = (tau[:, 0] + tau[:, 1]) / r
    torque = l * (tau[:, 0] - tau[:, 1]) / r
    dv = np.diff(paper_traj.v, axis=0)
    assert np.max(np.abs(dv[:, 0] - h * force / m0)) < 1e-12
    assert np.max(np.abs(dv[:, 1] - h * torque / i0)) < 1e-12


def test_activations_match_a_numpy_rbf(paper_traj):
    """psi_i = exp(-|z - c_i 1|^2 / eta^2) with z = [X, X', u*, u*'] (20) and the paper's
    diagonal centres, recomputed in numpy at several states of the run."""
    centres = np.array(nhtrack.PAPER_CENTERS)
    sim = nhtrack.Simulator.paper()
    for k in (0, 500, 2350, 4000):
        sim.set_state(paper_traj.q[k], paper_traj.v[k], weights=paper_traj.weights[k], time=paper_traj.t[k])
        e = sim.evaluate()
        z = np.concatenate([e.x, e.x_dot, e.u_star, e.u_star_dot])
        psi = np.exp(-np.sum((z[None, :] - centres[:, None]) ** 2, axis=1) / 1.0**2)
        np.testing.assert_allclose(e.psi, psi, rtol=1e-12, atol=1e-300)
        assert e.psi_max == pytest.approx(psi.max(), rel=1e-12, abs=1e-300)
        assert paper_traj.psi_max[k] == pytest.approx(psi.max(), rel=1e-12, abs=1e-300)
    # the summary's largest activation is the largest over the run (1.3e-3 at t = 2.35 s)
    s = nhtrack.summary(paper_traj)
    assert s.max_rbf_activation == pytest.approx(1.326e-3, rel=1e-3)


def test_ctrl_c_stops_a_long_run():
    import _thread

    sim = nhtrack.Simulator.paper()
    timer = threading.Timer(0.3, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sim.run(t_end=1e5, dt=1e-3, log_every=1_000_000)
    timer.cancel()
    assert time.perf_counter() - start < 30.0
    assert 0.0 < sim.time < 1e5


def test_run_releases_the_gil():
    sim = nhtrack.Simulator.paper()
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)
            time.sleep(0.001)

    th = threading.Thread(target=count)
    th.start()
    try:
        sim.run(t_end=500.0, dt=1e-3, log_every=1000)
    finally:
        stop.set()
        th.join()
    assert len(ticks) > 20


def test_trajectory_memory_outlives_the_trajectory_and_is_recycled_after():
    """The arrays are views of the run's log: a view kept after the trajectory is gone keeps its
    numbers through later runs; once every array is gone the memory serves the next run."""
    sim = nhtrack.Simulator.paper()
    traj = sim.run(t_end=1.0, dt=1e-3, log_every=1)
    q, weights = traj.q, traj.weights[:, 3, :]
    expected_q, expected_w = q.copy(), weights.copy()
    del traj
    for _ in range(3):
        sim.reset()
        other = sim.run(t_end=1.0, dt=1e-3, log_every=1)
        assert not np.shares_memory(other.q, q)
        other.q[:] = -1.0  # writing into a new run's arrays leaves the kept ones alone
        del other
    np.testing.assert_array_equal(q, expected_q)
    np.testing.assert_array_equal(weights, expected_w)
    assert q.base is not None and not q.flags["OWNDATA"]



@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="counts Linux page faults")
def test_a_finished_trajectorys_memory_serves_the_next_run():
    """Writing a fresh 10 s log into new memory costs ~700 page faults; once the previous
    trajectory is gone its memory is reused, and the next run of the same size faults far less."""
    import resource

    sim = nhtrack.Simulator.paper()

    def faults_of_one_run():
        sim.reset()
        before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        traj = sim.run(t_end=10.0, dt=1e-3, log_every=1)
        after = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        assert traj.t[-1] == pytest.approx(10.0)
        return after - before

    faults_of_one_run()  # whatever the pool held before, it now holds this run's log
    assert faults_of_one_run() < 200


def test_the_boundary_layer_has_the_scenarios_name():
    s = nhtrack.Simulator(boundary=0.05).scenario
    assert s.get("controller.boundary") == 0.05 and s.get("controller.switching") == "boundary"
    with pytest.raises(TypeError, match="unexpected keyword argument 'boundary_layer'.*`boundary`"):
        nhtrack.Simulator(boundary_layer=0.05)
