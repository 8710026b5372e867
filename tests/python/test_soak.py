"""Soak and threads: long runs stay finite and bounded; simulators in several threads at once
give exactly the sequential results. CI runs 1e5 steps; NHTRACK_SOAK_STEPS=1000000 runs 1e6."""

import os
import threading

import numpy as np

import nhtrack


def test_long_run_stays_finite_and_bounded():
    steps = int(os.environ.get("NHTRACK_SOAK_STEPS", "100000"))
    traj = nhtrack.Simulator.paper().run(t_end=steps * 1e-3, dt=1e-3, log_every=100)
    assert np.isfinite(traj.q).all() and np.isfinite(traj.weights).all()
    late = traj.t > 10.0
    err = np.hypot(*(traj.q[late, :2] - traj.q_ref[late, :2]).T)
    assert err.max() < 1e-3
    assert np.abs(traj.tau_applied[late][:-1]).max() < 1.0  # the last record has no step after it
    assert np.abs(traj.weights).max() < 1e-3


def test_simulators_in_threads_match_sequential_runs():
    configs = [dict(mass=0.5 + 0.2 * i, k1=8.0 + i) for i in range(6)]
    sequential = [nhtrack.Simulator(**c).run(t_end=3.0, log_every=10) for c in configs]
    results = [None] * len(configs)

    def work(i):
        results[i] = nhtrack.Simulator(**configs[i]).run(t_end=3.0, log_every=10)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(configs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(sequential, results):
        assert np.array_equal(a.q, b.q) and np.array_equal(a.weights, b.weights)
