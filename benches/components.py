"""Python-side cost of one `Controller.update` and one `Plant.step` for the paper preset.

    python benches/components.py [--calls 200000] [--repeat 5]

Prints the best of `repeat` rounds, per call, for numpy arrays and for tuples as input, and
checks first that a loop of the two reproduces the sampled-data simulation (so what is timed is
the real thing). Benchmarks are not tests: the machine is shared and timings move.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import nhtrack


def best(fn, calls: int, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn(calls)
        times.append((time.perf_counter() - start) / calls)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    s = nhtrack.Scenario.paper().with_values({"simulation.mode": "sampled", "simulation.t_end": 1.0})
    traj = nhtrack.run_scenario(s)
    plant, ctrl = nhtrack.Plant(s), nhtrack.Controller(s)
    for k in range(1001):
        tau = ctrl.update(k * 1e-3, *plant.measure())
        if k < 1000:
            plant.step(tau, 1e-3)
    assert np.array_equal(plant.state[0], traj.q[-1]), "the loop does not reproduce sampled mode"

    q, v, tau = np.array([3.0, 0.0, 0.5]), np.zeros(2), np.zeros(2)
    qt, vt, taut = (3.0, 0.0, 0.5), (0.0, 0.0), (0.0, 0.0)

    def updates(n: int, q=q, v=v) -> None:
        c = nhtrack.Controller()
        for k in range(n):
            c.update(k * 1e-3, q, v)

    def steps(n: int, tau=tau) -> None:
        p = nhtrack.Plant()
        for _ in range(n):
            p.step(tau, 1e-3)

    def loop(n: int) -> None:
        p, c = nhtrack.Plant(), nhtrack.Controller()
        for k in range(n):
            p.step(c.update(k * 1e-3, *p.measure()), 1e-3)

    rows = [
        ("Controller.update(t, q, v), numpy in", best(updates, args.calls, args.repeat)),
        ("Controller.update(t, q, v), tuples in", best(lambda n: updates(n, qt, vt), args.calls, args.repeat)),
        ("Plant.step(tau, dt), numpy in", best(steps, args.calls, args.repeat)),
        ("Plant.step(tau, dt), tuple in", best(lambda n: steps(n, taut), args.calls, args.repeat)),
        ("measure + update + step (a 1 kHz loop)", best(loop, args.calls // 2, args.repeat)),
    ]
    print(f"paper preset, best of {args.repeat} rounds of {args.calls} calls")
    for name, t in rows:
        print(f"{name:44s} {t * 1e6:8.3f} us")


if __name__ == "__main__":
    main()
