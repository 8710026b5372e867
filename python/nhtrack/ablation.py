"""When does the network help? ``python -m nhtrack ablation --out DIR [--quick]``.

Eight controllers on the same plants and references, every one believing the nominal robot
(m0 = I0 = 0.5) and sharing the law's gains k1, k2:

- ``paper``: the network exactly as Section 4 sets it (inputs [X, X', u*, u*'], nine diagonal
  centers in [-0.8, 0.8], width 1, Gamma = 10 I, sgn switching), and ``robust``: the same law
  with the network off (sgn switching): the pair that says what the paper's network adds;
- ``tuned``: a network configured to work (see TUNED), with a boundary layer of 0.05;
- ``regressor``: the classical certainty-equivalence adaptive law, which estimates the mass,
  inertia and friction that h = M2 u*' + C2 u* + D2 u is linear in (see REGRESSOR);
- ``integral``: integral action on u_e (see INTEGRAL);
- ``robust_boundary``: the law without any adaptation and with the same boundary layer: the
  pair of ``tuned``, ``regressor`` and ``integral``;
- ``computed_torque``: the exact h of (19) from the true model (the upper bound);
- ``kanayama``: Kanayama's kinematic law driving the same torque loop (no network).

Axes: the true mass and inertia as multiples of the nominal ones (varied separately, a grid);
a bounded disturbance off and on; the paper's circle and a time-varying speed/turn-rate
profile; the robust gain k2; the law's k1 and the planner weights r1 = r2.

Per run: the tail (last third) RMS and max of the position and heading errors, the control
energy, the torque's total variation (over the whole run and the tail: chattering), the peak
torque, divergence; per adaptive controller its improvement factor over its pair
(:func:`nhtrack.improvement_factor`). Success: the position error stays below THRESHOLD over the
last third. Every number comes from one call of :func:`nhtrack.run_batch`.
"""

from __future__ import annotations

import itertools
import json
import logging
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ._core import Scenario
from .batch import run_batch
from .measures import improvement_factor

logger = logging.getLogger(__name__)

THRESHOLD = 0.05  # [m], max position error over the last third of the run
T_END = 15.0
QUICK_T_END = 7.5
FULL_GRID = (1.0, 2.0, 4.0, 8.0)
QUICK_GRID = (1.0, 4.0)
FULL_K2 = (10.0, 1.0, 0.1)
QUICK_K2 = (10.0, 0.1)
# (k1, r1 = r2): the paper's, a softer planner, a weaker damping
FULL_GAINS = ((10.0, 0.01), (10.0, 0.1), (3.0, 0.01))
QUICK_GAINS = ((10.0, 0.01),)
BOUNDARY = 0.05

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
    "controller.boundary": BOUNDARY,
}

# The textbook gradient law theta' = -Gamma^-1 Y^T u_e from the nominal parameters, Gamma =
# 100 I (adaptation gain 0.01). Its regressor Y holds u*', which the planner makes large in
# the first transient, so a larger gain makes the weight equation stiff: Gamma = I diverges in
# 23 ms at dt = 1e-3 on the circle, Gamma = 10 I costs 5-6 times this one's control energy.
REGRESSOR: dict[str, Any] = {
    "controller.kind": "regressor",
    "controller.gamma": 100.0,
    "controller.switching": "boundary",
    "controller.boundary": BOUNDARY,
}

# Integral action with ki = 5 and a leakage of 0.1 1/s (anti-windup). With the paper's planner
# (r = 0.01, kinematic gains of 30-100 1/s, faster than the torque loop) ki = 25 or more
# destabilises the cascade within 2-7 s on the circle.
INTEGRAL: dict[str, Any] = {
    "controller.kind": "integral",
    "controller.ki": 5.0,
    "controller.leakage": 0.1,
    "controller.switching": "boundary",
    "controller.boundary": BOUNDARY,
}

CONTROLLERS: dict[str, dict[str, Any]] = {
    "paper": {},
    "robust": {"controller.kind": "robust"},
    "tuned": TUNED,
    "regressor": REGRESSOR,
    "integral": INTEGRAL,
    "robust_boundary": {"controller.kind": "robust", "controller.switching": "boundary",
                        "controller.boundary": BOUNDARY},
    "computed_torque": {"controller.kind": "computed_torque", "controller.model": "true"},
    "kanayama": {"controller.kind": "robust", "planner.kind": "kanayama"},
}

# each adaptive controller and the same law without its adaptation (same switching, boundary)
PAIRS = {"paper": "robust", "tuned": "robust_boundary", "regressor": "robust_boundary",
         "integral": "robust_boundary"}

DISTURBANCE = {"robot.disturbance.amplitude": [1.0, 0.5], "robot.disturbance.frequency": [2.0, 3.0]}

# the numbers of a run the study keeps (columns of run_batch)
COLUMNS = ("tail_position_rms", "tail_position_max", "tail_heading_rms", "tail_heading_max",
           "control_energy", "torque_variation", "tail_torque_variation", "peak_torque",
           "max_activation", "max_abs_weight", "diverged")
# what identifies a case (everything but the controller and the plant)
CASE = ("reference", "disturbance", "k1", "r", "k2")


def references() -> dict[str, Scenario]:
    circle = Scenario.paper()
    profile = Scenario.paper().with_values({
        "reference.kind": "profile",
        "reference.v": {"offset": 1.5, "amplitude": [0.3], "frequency": [0.8]},
        "reference.w": {"offset": 0.6, "amplitude": [0.2], "frequency": [0.5], "phase": [1.0]},
        "reference.horizon": max(T_END, QUICK_T_END),
        "initial.q": [0.5, -1.5, 0.2],
    })
    return {"circle": circle, "profile": profile}


def axes(quick: bool) -> dict[str, Any]:
    """The study's axes."""
    return {
        "t_end": QUICK_T_END if quick else T_END,
        "plants": QUICK_GRID if quick else FULL_GRID,
        "k2": QUICK_K2 if quick else FULL_K2,
        "gains": QUICK_GAINS if quick else FULL_GAINS,
    }


def build_runs(quick: bool) -> list[dict[str, Any]]:
    """Every run of the study: its labels and its scenario."""
    ax = axes(quick)
    runs = []
    for (ref_name, ref), disturbed, (k1, r), k2, (cname, cvals), mx, ix in itertools.product(
            references().items(), (False, True), ax["gains"], ax["k2"], CONTROLLERS.items(),
            ax["plants"], ax["plants"]):
        values = {
            "simulation.t_end": ax["t_end"],
            "simulation.log_every": 1,
            "robot.mass": 0.5 * mx,
            "robot.inertia": 0.5 * ix,
            "nominal.mass": 0.5,
            "nominal.inertia": 0.5,
            **({} if cvals.get("planner.kind") == "kanayama" else {"planner.r1": r, "planner.r2": r}),
            **cvals,
            "controller.k1": k1,
            "controller.k2": k2,
        }
        if disturbed:
            values.update(DISTURBANCE)
        runs.append({"controller": cname, "reference": ref_name, "disturbance": disturbed, "k1": k1,
                     "r": r, "k2": k2, "mass_x": mx, "inertia_x": ix, "scenario": ref.with_values(values)})
    return runs


def _key(rec: dict[str, Any], controller: str) -> tuple[Any, ...]:
    return (controller, *(rec[c] for c in CASE), rec["mass_x"], rec["inertia_x"])


def run_ablation(out: Path, quick: bool = False, threads: int | None = None, progress: bool = True,
                 lanes: str | int | None = "auto") -> dict[str, Any]:
    """Run the study; write ablation.csv, ablation.json and the heatmaps into ``out``.
    ``threads`` and ``lanes`` are :func:`nhtrack.run_batch`'s (the numbers are the same for
    every ``lanes``).

    Without matplotlib there are no heatmaps: ``result["figures"]`` is empty and
    ``result["figures_skipped"]`` says what to install (also logged to the ``nhtrack`` logger)."""
    # the batch's settings checked before anything is written (an empty batch checks them)
    run_batch([], threads=threads, lanes=lanes)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = build_runs(quick)
    start = time.perf_counter()
    table = run_batch([r["scenario"] for r in runs], threads=threads, progress=progress, lanes=lanes)
    elapsed = time.perf_counter() - start
    records = []
    for i, r in enumerate(runs):
        rec = {k: v for k, v in r.items() if k != "scenario"}
        for c in COLUMNS:
            v = table[c][i]
            rec[c] = bool(v) if c == "diverged" else float(v)
        rec["success"] = bool(not rec["diverged"] and rec["tail_position_max"] < THRESHOLD)
        records.append(rec)
    index = {_key(rec, rec["controller"]): rec for rec in records}
    for rec in records:
        pair = PAIRS.get(rec["controller"])
        if pair is not None:
            without = index[_key(rec, pair)]
            rec["improvement"] = improvement_factor(without["tail_position_rms"], rec["tail_position_rms"],
                                                    without["diverged"], rec["diverged"])
            rec["energy_ratio"] = rec["control_energy"] / without["control_energy"]
        else:
            rec["improvement"] = float("nan")
            rec["energy_ratio"] = float("nan")
    result = {
        "threshold_m": THRESHOLD,
        "success": "max position error over the last third of the run below threshold_m",
        "improvement": "tail RMS position error of the pair without adaptation / the controller's "
                       "(last third; > 1: the adaptation buys precision)",
        "axes": {k: (list(v) if isinstance(v, tuple) else v) for k, v in axes(quick).items()},
        "pairs": PAIRS,
        "settings": {"tuned": TUNED, "regressor": REGRESSOR, "integral": INTEGRAL},
        "quick": quick,
        "runs": len(records),
        "wall_time_s": elapsed,
        "paper_network": _network_extremes(records, "paper"),
        "tuned_network": _network_extremes(records, "tuned"),
        "summary": summarize(records),
        "records": records,
    }
    (out / "ablation.json").write_text(json.dumps(result, indent=1) + "\n")
    names = list(records[0].keys())
    with open(out / "ablation.csv", "w") as f:
        f.write(",".join(names) + "\n")
        for rec in records:
            f.write(",".join(str(rec[k]) for k in names) + "\n")
    try:
        result["figures"] = [str(p) for p in write_heatmaps(records, out, tails=not quick)]
    except ImportError as exc:
        logger.warning("ablation: no heatmaps: %s", exc)
        result["figures"] = []
        result["figures_skipped"] = str(exc)
    return result


def _network_extremes(records: list[dict[str, Any]], controller: str) -> dict[str, float]:
    mine = [r for r in records if r["controller"] == controller]
    return {"max_activation": max(r["max_activation"] for r in mine),
            "max_abs_weight": max(r["max_abs_weight"] for r in mine)}


def summarize(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per case and controller: successes, medians over the plants of the tail RMS position and
    heading errors, the tail torque variation, the improvement factor and the energy ratio, and
    the range of the improvement factor."""
    cases: dict[tuple[Any, ...], dict[str, list[dict[str, Any]]]] = {}
    for rec in records:
        cases.setdefault(tuple(rec[c] for c in CASE), {}).setdefault(rec["controller"], []).append(rec)
    rows = []
    for case, per in cases.items():
        row: dict[str, Any] = dict(zip(CASE, case))
        for c, recs in per.items():
            finite = [r for r in recs if not r["diverged"]]
            entry = {
                "successes": sum(r["success"] for r in recs),
                "plants": len(recs),
                "diverged": sum(r["diverged"] for r in recs),
                "median_tail_rms": _median([r["tail_position_rms"] for r in finite]),
                "median_tail_heading_rms": _median([r["tail_heading_rms"] for r in finite]),
                "median_tail_torque_variation": _median([r["tail_torque_variation"] for r in finite]),
                "median_energy": _median([r["control_energy"] for r in finite]),
            }
            if c in PAIRS:
                f = np.array([r["improvement"] for r in recs])
                entry["median_improvement"] = _median(f)
                known = f[~np.isnan(f)]
                entry["min_improvement"] = float(known.min()) if known.size else float("nan")
                entry["max_improvement"] = float(known.max()) if known.size else float("nan")
                entry["median_energy_ratio"] = _median([r["energy_ratio"] for r in finite])
            row[c] = entry
        rows.append(row)
    return rows


def _median(values: Any) -> float:
    a = np.asarray(list(values), dtype=float)
    a = a[~np.isnan(a)]
    return float(np.median(a)) if a.size else float("nan")


def write_heatmaps(records: list[dict[str, Any]], out: Path, tails: bool = True) -> list[Path]:
    """Per reference and disturbance, at the paper's k1 and r: log10 of each adaptive
    controller's improvement factor over (mass, inertia) for every k2 (improvement_*.png), and
    with ``tails``, log10 of every controller's tail RMS position error (tail_*.png)."""
    from .plotting import new_figure

    paths: list[Path] = []
    grid = sorted({r["mass_x"] for r in records})
    k2s = sorted({r["k2"] for r in records}, reverse=True)
    k1, r_w = records[0]["k1"], records[0]["r"]

    Record = dict[str, Any]

    def panel(ax: Any, recs: list[Record], value: Callable[[Record], float], vmin: float, vmax: float,
              cmap: str, mark: Callable[[Record], str]) -> Any:
        z = np.full((len(grid), len(grid)), np.nan)
        labels: dict[tuple[int, int], str] = {}
        for rec in recs:
            i, j = grid.index(rec["inertia_x"]), grid.index(rec["mass_x"])
            z[i, j] = value(rec)
            labels[i, j] = mark(rec)
        im = ax.imshow(z, origin="lower", cmap=cmap, vmin=vmin, vmax=vmax)
        for (i, j), text in labels.items():
            ax.text(j, i, text, ha="center", va="center", fontsize=6)
        ax.set_xticks(range(len(grid)), [f"{g:g}" for g in grid], fontsize=7)
        ax.set_yticks(range(len(grid)), [f"{g:g}" for g in grid], fontsize=7)
        return im

    def figure(rows: list[str], cols: list[str], cell: Callable[[Any, str, str], Any], colorbar: str,
               title: str, path: Path) -> None:
        fig = new_figure(figsize=(1.9 * len(cols) + 1.5, 1.9 * len(rows) + 0.8), dpi=90)
        axes = fig.subplots(len(rows), len(cols), squeeze=False)
        for i, row in enumerate(rows):
            for j, col in enumerate(cols):
                im = cell(axes[i][j], row, col)
                if i == 0:
                    axes[i][j].set_title(str(col), fontsize=8)
            axes[i][0].set_ylabel(f"{row}\ninertia / nominal", fontsize=7)
        for ax in axes[-1]:
            ax.set_xlabel("mass / nominal", fontsize=7)
        fig.colorbar(im, ax=axes.ravel().tolist(), label=colorbar, shrink=0.7)
        fig.suptitle(title, fontsize=9)
        fig.savefig(path)
        paths.append(path)

    for ref in sorted({r["reference"] for r in records}):
        for dist in (False, True):
            suffix = f"{ref}{'_disturbed' if dist else ''}"
            where = f"{ref}{' with disturbance' if dist else ''}, k1 = {k1:g}, r = {r_w:g}"

            def pick(c: str, k2: float) -> list[Record]:
                return [rec for rec in records if rec["reference"] == ref and rec["disturbance"] == dist
                        and rec["k1"] == k1 and rec["r"] == r_w and rec["k2"] == k2 and rec["controller"] == c]

            figure([f"{c} / {PAIRS[c]}" for c in PAIRS], [f"k2 = {k2:g}" for k2 in k2s],
                   lambda ax, row, col: panel(
                       ax, pick(row.split(" / ")[0], float(col[5:])),
                       lambda rec: np.log10(np.clip(rec["improvement"], 1e-3, 1e3)), -3, 3, "RdBu",
                       lambda rec: "div" if rec["diverged"] else f"{rec['improvement']:.2g}"),
                   "log10 improvement factor (> 0: the adaptation helps)",
                   f"{where}\ntail RMS error without / with the adaptation", out / f"improvement_{suffix}.png")
            if tails:
                figure([f"k2 = {k2:g}" for k2 in k2s], list(CONTROLLERS),
                       lambda ax, row, col: panel(
                           ax, pick(col, float(row[5:])),
                           lambda rec: 0.0 if rec["diverged"] else np.log10(max(rec["tail_position_rms"], 1e-9)),
                           -6, 0, "viridis_r", lambda rec: "div" if rec["diverged"] else ""),
                       "log10 tail RMS position error [m]", f"{where}: tail RMS position error",
                       out / f"tail_{suffix}.png")
    return paths


def format_summary(result: dict[str, Any]) -> str:
    """One line per case: median tail RMS position error per controller [m], and per adaptive
    controller its median improvement factor over its pair (in brackets)."""
    names = list(CONTROLLERS)
    head = f"{'reference':9} {'dist':>5} {'k1':>4} {'r':>5} {'k2':>5} |" + "".join(f"{c[:18]:>19}" for c in names)
    lines = [head]
    for row in result["summary"]:
        cells = []
        for c in names:
            e = row[c]
            cell = f"{e['median_tail_rms']:.1e}"
            if "median_improvement" in e:
                cell += f" [{e['median_improvement']:.3g}]"
            if e["diverged"]:
                cell += f" {e['diverged']}x"
            cells.append(f"{cell:>19}")
        lines.append(f"{row['reference']:9} {str(row['disturbance']):>5} {row['k1']:4g} {row['r']:5g} "
                     f"{row['k2']:5g} |" + "".join(cells))
    lines.append("")
    lines.append(f"(median over the plants of the tail RMS position error [m]; [median improvement factor over "
                 f"the pair without adaptation]; Nx: N runs diverged; {result['runs']} runs in "
                 f"{result['wall_time_s']:.1f} s)")
    pn, tn = result["paper_network"], result["tuned_network"]
    lines.append(f"paper network: largest activation {pn['max_activation']:.3e}, largest |W| {pn['max_abs_weight']:.3e}")
    lines.append(f"tuned network: largest activation {tn['max_activation']:.3e}, largest |W| {tn['max_abs_weight']:.3e}")
    return "\n".join(lines)
