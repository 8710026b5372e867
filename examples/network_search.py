"""Is there a better network than the ablation's TUNED? A sweep over its adaptation gain,
width and leakage, and over its inputs and grid (which signals, their scaling, points per
input and the grid's range), scored like the ablation (improvement factor over the same law
without the network, same boundary layer), on the cases where TUNED is weakest and strongest:
both references, disturbance off and on, k2 = 10 and 0.1, the paper's k1 and r, plants (1, 1)
and (4, 4) x nominal. Score: the geometric mean of the factors (a diverged run counts as 1e-3).

    python examples/network_search.py             # the search (832 runs)
    python examples/network_search.py --validate  # the best against TUNED on 16 plants, 3 k2
"""

from __future__ import annotations

import itertools
import sys
import time

import numpy as np

import nhtrack
from nhtrack.ablation import DISTURBANCE, TUNED, references

WITHOUT = {"controller.kind": "robust", "controller.switching": "boundary", "controller.boundary": 0.05}
PLANTS = ((1.0, 1.0), (4.0, 4.0))
K2 = (10.0, 0.1)
T_END = 10.0


def cases(plants=PLANTS, k2s=K2):
    for (name, ref), dist, k2, (mx, ix) in itertools.product(references().items(), (False, True), k2s, plants):
        v = {"simulation.t_end": T_END, "robot.mass": 0.5 * mx, "robot.inertia": 0.5 * ix, "nominal.mass": 0.5,
             "nominal.inertia": 0.5, "controller.k2": k2, **(DISTURBANCE if dist else {})}
        yield (name, dist, k2, mx, ix), ref, v


# input sets: (input map, signals, offsets, scales); the first is TUNED's
U_STAR = ["u1_star", "u2_star", "u1_star_dot", "u2_star_dot"]
INPUTS = {
    "tuned": ("paper", ["x2", *U_STAR], [2.0, 0, 0, 0, 0], [0.5, 1.0, 0.5, 0.5, 0.5]),
    "u*, u*'": ("paper", U_STAR, [0, 0, 0, 0], [1.0, 0.5, 0.5, 0.5]),
    "+x3": ("paper", ["x2", "x3", *U_STAR], [2.0, 0, 0, 0, 0, 0], [0.5, 0.5, 1.0, 0.5, 0.5, 0.5]),
    "u* only": ("paper", ["u1_star", "u2_star"], [0, 0], [1.0, 0.5]),
    "errors": ("error", ["x2e", "x3e", *U_STAR], [0] * 6, [2.0, 2.0, 1.0, 0.5, 0.5, 0.5]),
    "raw x2": ("paper", ["x2", *U_STAR], [0] * 5, [1.0] * 5),
}


def network(inputs: str, points: int, span: float) -> dict:
    kind, signals, offset, scale = INPUTS[inputs]
    return {**TUNED, "controller.network.input": kind, "controller.network.signals": signals,
            "controller.network.offset": [float(o) for o in offset], "controller.network.scale": scale,
            "controller.network.grid_points": points, "controller.network.grid_min": -span,
            "controller.network.grid_max": span}


def label(c: dict) -> str:
    inputs = next(k for k, (kind, sig, off, sc) in INPUTS.items()
                  if sig == c["controller.network.signals"] and kind == c["controller.network.input"]
                  and [float(o) for o in off] == c["controller.network.offset"])
    return (f"inputs {inputs:<8} grid {c['controller.network.grid_points']}^"
            f"{len(c['controller.network.signals'])} on +-{c['controller.network.grid_max']:<3g} "
            f"gamma {c['controller.gamma']:<6g} width {c['controller.network.width']:<4g} "
            f"leakage {c['controller.leakage']:<6g}")


def main() -> None:
    if "--validate" in sys.argv:
        # the best of the search and the smallest as good as TUNED, against TUNED on cases the
        # search did not score: all 16 plants (mass and inertia 1, 2, 4, 8 x nominal), k2 = 1 too
        configs = [TUNED, network("raw x2", 4, 1.0), network("u*, u*'", 3, 1.0)]
        score(configs, cases(list(itertools.product((1.0, 2.0, 4.0, 8.0), repeat=2)), (10.0, 1.0, 0.1)))
        return
    configs = [{**TUNED, "controller.gamma": g, "controller.network.width": w, "controller.leakage": s}
               for g, w, s in itertools.product((0.003, 0.01, 0.03), (1.0, 2.0, 3.0), (0.001, 0.01))]
    configs += [network(i, p, span) for i, p, span in itertools.product(INPUTS, (2, 3, 4), (1.0, 2.0))
                if (i, p, span) != ("tuned", 3, 1.0) and (p < 4 or len(INPUTS[i][1]) <= 5)]
    configs += [network("u* only", p, 1.0) for p in (5, 7)]
    score(configs, cases())


def score(configs: list[dict], cases) -> None:
    labels, scenarios = [], []
    for key, ref, v in cases:
        labels.append((key, "without"))
        scenarios.append(ref.with_values({**WITHOUT, **v}))
        for i, c in enumerate(configs):
            labels.append((key, i))
            scenarios.append(ref.with_values({**c, **v}))
    start = time.perf_counter()
    rows = nhtrack.run_batch(scenarios)
    print(f"{len(scenarios)} runs in {time.perf_counter() - start:.1f} s")
    without = {key: (rows["tail_position_rms"][j], rows["diverged"][j]) for j, (key, c) in enumerate(labels)
               if c == "without"}
    factors: dict[int, list[float]] = {i: [] for i in range(len(configs))}
    for j, (key, c) in enumerate(labels):
        if c != "without":
            f = nhtrack.improvement_factor(float(without[key][0]), float(rows["tail_position_rms"][j]),
                                           bool(without[key][1]), bool(rows["diverged"][j]))
            factors[c].append(min(max(f, 1e-3), 1e3))
    scores = {i: float(np.exp(np.mean(np.log(f)))) for i, f in factors.items()}
    for i in sorted(scores, key=scores.get, reverse=True):
        c = configs[i]
        mark = " (TUNED)" if all(c[k] == TUNED[k] for k in c) else ""
        print(f"{label(c)} score {scores[i]:7.2f}  worst {min(factors[i]):.3g}{mark}")


if __name__ == "__main__":
    main()
