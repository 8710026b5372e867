"""When does the neural network help? ``python -m nhtrack ablation --out DIR [--quick]``.

Five controllers on the same plants and references, the controller always believing the
nominal robot (m0 = I0 = 0.5):

- ``paper``: the network exactly as Section 4 sets it (inputs [X, X', u*, u*'], nine diagonal
  centers in [-0.8, 0.8], width 1, Gamma = 10 I, sgn switching);
- ``tuned``: a network configured to work (see TUNED);
- ``robust``: the same law with the network off (and ``robust_boundary``: also with tuned's
  boundary layer, the fair comparison for ``tuned``);
- ``computed_torque``: the exact h of (19) from the true model (the upper bound);
- ``kanayama``: Kanayama's kinematic law driving the same torque loop (no network).

Plants: a grid of true mass x inertia multipliers; with and without a bounded disturbance.
References: the paper's circle and a time-varying speed/turn-rate profile. Success: the
position error stays below THRESHOLD over the last third of the run.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from ._core import Scenario
from .batch import run_batch

THRESHOLD = 0.05  # [m], max position error over the last third of the run
T_END = 15.0
FULL_GRID = (0.5, 1.0, 2.0, 4.0, 8.0)
QUICK_GRID = (1.0, 8.0)

# The network "configured to work": its inputs are the signals h = M2 u*' + C2 u* depends on
# (x2 through M2 and C2, u*, u*'), shifted and scaled so that they lie in about [-1, 1] on the
# references used here; a tensor grid of 3 points per input on [-1, 1] (3^5 = 243 nodes); width 2
# so that neighbouring nodes overlap; Gamma = 0.01 I (adaptation gain 100); a small leakage; and
# a boundary layer, so that W^T psi is not drowned by a switching term that already cancels
# everything it can.
TUNED: dict[str, Any] = {
    "controller.kind": "neural",
    "controller.network.input": "paper",
    "controller.network.signals": ["x2", "u1_star", "u2_star", "u1_star_dot", "u2_star_dot"],
    "controller.network.offset": [2.0, 0.0, 0.0, 0.0, 0.0],
    "controller.network.scale": [0.5, 1.0, 0.5, 0.5, 0.5],
    "controller.network.layout": "grid",
    "controller.network.grid_points": 3,
    "controller.network.grid_min": -1.0,
    "controller.network.grid_max": 1.0,
    "controller.network.width": 2.0,
    "controller.gamma": 0.01,
    "controller.leakage": 0.001,
    "controller.switching": "boundary",
    "controller.boundary": 0.05,
}

CONTROLLERS: dict[str, dict[str, Any]] = {
    "paper": {},
    "tuned": TUNED,
    "robust": {"controller.kind": "robust"},
    # the fair comparison for `tuned`: the same boundary layer, no network
    "robust_boundary": {"controller.kind": "robust", "controller.switching": "boundary", "controller.boundary": 0.05},
    "computed_torque": {"controller.kind": "computed_torque", "controller.model": "true"},
    "kanayama": {"controller.kind": "robust", "planner.kind": "kanayama"},
}

DISTURBANCE = {"robot.disturbance.amplitude": [1.0, 0.5], "robot.disturbance.frequency": [2.0, 3.0]}


def references() -> dict[str, Scenario]:
    circle = Scenario.paper()
    profile = Scenario.paper().with_values({
        "reference.kind": "profile",
        "reference.v": {"offset": 1.5, "amplitude": [0.3], "frequency": [0.8]},
        "reference.w": {"offset": 0.6, "amplitude": [0.2], "frequency": [0.5], "phase": [1.0]},
        "reference.horizon": T_END,
        "initial.q": [0.5, -1.5, 0.2],
    })
    return {"circle": circle, "profile": profile}


def build_runs(quick: bool) -> list[dict[str, Any]]:
    grid = QUICK_GRID if quick else FULL_GRID
    runs = []
    for ref_name, ref in references().items():
        for disturbed in (False, True):
            for cname, cvals in CONTROLLERS.items():
                for mx in grid:
                    for ix in grid:
                        values = {
                            "simulation.t_end": T_END,
                            "simulation.log_every": 1,
                            "robot.mass": 0.5 * mx,
                            "robot.inertia": 0.5 * ix,
                            "nominal.mass": 0.5,
                            "nominal.inertia": 0.5,
                        }
                        values.update(cvals)
                        if disturbed:
                            values.update(DISTURBANCE)
                        runs.append({
                            "controller": cname,
                            "reference": ref_name,
                            "disturbance": disturbed,
                            "mass_x": mx,
                            "inertia_x": ix,
                            "scenario": ref.with_values(values),
                        })
    return runs


COLUMNS = ("tail_position_max", "tail_position_rms", "position_rms", "peak_torque", "control_energy",
           "max_activation", "max_abs_weight", "diverged")


def run_ablation(out: Path, quick: bool = False, threads: int | None = None, progress: bool = True) -> dict[str, Any]:
    """Run the study; write ablation.csv, ablation.json and heatmap_*.png into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = build_runs(quick)
    start = time.perf_counter()
    table = run_batch([r["scenario"] for r in runs], threads=threads, progress=progress)
    elapsed = time.perf_counter() - start
    records = []
    for i, r in enumerate(runs):
        rec = {k: r[k] for k in ("controller", "reference", "disturbance", "mass_x", "inertia_x")}
        for c in COLUMNS:
            v = table[c][i]
            rec[c] = bool(v) if c == "diverged" else float(v)
        rec["success"] = bool(not rec["diverged"] and rec["tail_position_max"] < THRESHOLD)
        records.append(rec)
    paper = [r for r in records if r["controller"] == "paper"]
    tuned = [r for r in records if r["controller"] == "tuned"]
    summary = {}
    for ref in references():
        for dist in (False, True):
            key = f"{ref}{'+disturbance' if dist else ''}"
            summary[key] = {
                c: {
                    "successes": sum(r["success"] for r in records
                                     if r["controller"] == c and r["reference"] == ref and r["disturbance"] == dist),
                    "plants": sum(1 for r in records
                                  if r["controller"] == c and r["reference"] == ref and r["disturbance"] == dist),
                    "median_tail_rms": float(np.median([r["tail_position_rms"] for r in records
                                                        if r["controller"] == c and r["reference"] == ref
                                                        and r["disturbance"] == dist])),
                }
                for c in CONTROLLERS
            }
    result = {
        "threshold_m": THRESHOLD,
        "success": "max position error over the last third of the run below threshold_m",
        "colour": "RMS position error over the last third of the run [m]",
        "t_end": T_END,
        "grid": list(QUICK_GRID if quick else FULL_GRID),
        "quick": quick,
        "runs": len(records),
        "wall_time_s": elapsed,
        "paper_network": {
            "max_activation": max(r["max_activation"] for r in paper),
            "max_abs_weight": max(r["max_abs_weight"] for r in paper),
        },
        "tuned_network": {
            "max_activation": max(r["max_activation"] for r in tuned),
            "max_abs_weight": max(r["max_abs_weight"] for r in tuned),
            "settings": TUNED,
        },
        "summary": summary,
        "records": records,
    }
    (out / "ablation.json").write_text(json.dumps(result, indent=2) + "\n")
    names = list(records[0].keys())
    with open(out / "ablation.csv", "w") as f:
        f.write(",".join(names) + "\n")
        for r in records:
            f.write(",".join(str(r[k]) for k in names) + "\n")
    try:
        result["figures"] = [str(p) for p in write_heatmaps(records, out)]
    except ImportError as exc:
        print(exc)
        result["figures"] = []
    return result


def write_heatmaps(records: list[dict[str, Any]], out: Path) -> list[Path]:
    """One figure per reference and disturbance, one heatmap per controller."""
    from .plotting import _pyplot

    plt = _pyplot()
    paths = []
    grid = sorted({r["mass_x"] for r in records})
    for ref in sorted({r["reference"] for r in records}):
        for dist in (False, True):
            fig, axes = plt.subplots(1, len(CONTROLLERS), figsize=(3.2 * len(CONTROLLERS), 3.4), dpi=110,
                                     sharey=True)
            for ax, c in zip(axes, CONTROLLERS):
                z = np.full((len(grid), len(grid)), np.nan)
                ok = np.zeros_like(z, dtype=bool)
                for r in records:
                    if r["controller"] == c and r["reference"] == ref and r["disturbance"] == dist:
                        i, j = grid.index(r["inertia_x"]), grid.index(r["mass_x"])
                        z[i, j] = np.log10(max(r["tail_position_rms"], 1e-9))
                        ok[i, j] = r["success"]
                im = ax.imshow(z, origin="lower", cmap="viridis_r", vmin=-6, vmax=1)
                for i in range(len(grid)):
                    for j in range(len(grid)):
                        ax.text(j, i, "ok" if ok[i, j] else "fail", ha="center", va="center", fontsize=7,
                                color="white" if ok[i, j] else "red")
                ax.set_xticks(range(len(grid)), [f"{g:g}" for g in grid])
                ax.set_yticks(range(len(grid)), [f"{g:g}" for g in grid])
                ax.set_xlabel("true mass / nominal")
                ax.set_title(c)
            axes[0].set_ylabel("true inertia / nominal")
            fig.colorbar(im, ax=list(axes), label="log10 RMS position error, last third [m]", shrink=0.8)
            fig.suptitle(f"{ref}{' with disturbance' if dist else ''}: success = max error < {THRESHOLD} m "
                         "over the last third")
            p = out / f"heatmap_{ref}{'_disturbed' if dist else ''}.png"
            fig.savefig(p, bbox_inches="tight")
            plt.close(fig)
            paths.append(p)
    return paths


def format_summary(result: dict[str, Any]) -> str:
    """Successes per controller and case, and the median tail RMS."""
    lines = [f"{'case':<20}" + "".join(f"{c:>17}" for c in CONTROLLERS)]
    for case, per in result["summary"].items():
        lines.append(f"{case:<20}" + "".join(
            f"{per[c]['successes']:>4}/{per[c]['plants']:<3}{per[c]['median_tail_rms']:>9.1e} " for c in CONTROLLERS))
    lines.append("")
    lines.append(f"(successes/plants, median RMS position error over the last third [m]; {result['runs']} runs in "
                 f"{result['wall_time_s']:.1f} s)")
    pn = result["paper_network"]
    tn = result["tuned_network"]
    lines.append(f"paper network: largest activation {pn['max_activation']:.3e}, largest |W| {pn['max_abs_weight']:.3e}")
    lines.append(f"tuned network: largest activation {tn['max_activation']:.3e}, largest |W| {tn['max_abs_weight']:.3e}")
    return "\n".join(lines)
