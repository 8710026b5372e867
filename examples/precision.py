"""When does the network help, by precision: the tail RMS position error of the tuned network
against the same law without it (same boundary layer), over robust gains k2 and planner weights.

    python examples/precision.py

Plants: true (mass, inertia) = (1, 1), (1, 4), (4, 1), (2, 2), (4, 4), (8, 8) times what the
controllers believe; references: the ablation's circle and profile, 15 s; with and without its
disturbance (1 N sin 2t, 0.5 N m sin 3t). For each case it prints the median over the plants of
the improvement factor = tail RMS without the network / tail RMS with it (last third of the run;
> 1: the network buys precision), its range, and the median ratio of control energy. This is
a first step of the ablation's second take; the full study (tables, heatmaps, classical
adaptive baselines) is not done yet.
"""

from __future__ import annotations

import collections
import time

import numpy as np

import nhtrack
from nhtrack.ablation import DISTURBANCE, TUNED, references

WITHOUT = {"controller.kind": "robust", "controller.switching": "boundary", "controller.boundary": 0.05}
PLANTS = [(1, 1), (1, 4), (4, 1), (2, 2), (4, 4), (8, 8)]


def main() -> None:
    keys, scenarios = [], []
    for ref_name, ref in references().items():
        for disturbed in (False, True):
            for r in (0.01, 0.1):
                for k2 in (10.0, 1.0, 0.1):
                    for mx, ix in PLANTS:
                        for name, values in (("network", TUNED), ("without", WITHOUT)):
                            v = {"simulation.t_end": 15.0, "robot.mass": 0.5 * mx, "robot.inertia": 0.5 * ix,
                                 "nominal.mass": 0.5, "nominal.inertia": 0.5, "planner.r1": r, "planner.r2": r,
                                 **values, "controller.k2": k2}
                            if disturbed:
                                v.update(DISTURBANCE)
                            keys.append((ref_name, disturbed, r, k2, (mx, ix), name))
                            scenarios.append(ref.with_values(v))
    start = time.perf_counter()
    rows = nhtrack.run_batch(scenarios)
    elapsed = time.perf_counter() - start
    tail = np.where(rows["diverged"], np.inf, rows["tail_position_rms"])
    energy = rows["control_energy"]
    by_case: dict = collections.defaultdict(dict)
    for i, (ref_name, disturbed, r, k2, plant, name) in enumerate(keys):
        by_case[(ref_name, disturbed, r, k2)].setdefault(plant, {})[name] = (tail[i], energy[i])
    print(f"{len(scenarios)} runs in {elapsed:.1f} s")
    print(f"{'reference':9} {'dist':>5} {'r':>5} {'k2':>5} | {'median factor':>13} {'range':>16} "
          f"{'energy ratio':>12} | tail RMS with / without (median)")
    for (ref_name, disturbed, r, k2), plants in by_case.items():
        f = np.array([p["without"][0] / p["network"][0] for p in plants.values()])
        e = np.array([p["network"][1] / p["without"][1] for p in plants.values()])
        w = np.median([p["network"][0] for p in plants.values()])
        wo = np.median([p["without"][0] for p in plants.values()])
        print(f"{ref_name:9} {str(disturbed):>5} {r:5g} {k2:5g} | {np.median(f):13.2f} "
              f"{f'{f.min():.2f}-{f.max():.1f}':>16} {np.median(e):12.2f} | {w:.1e} / {wo:.1e}")


if __name__ == "__main__":
    main()
