"""``python -m nhtrack run FILE --out DIR``: a scenario file to a trajectory, figures, metrics."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from ._core import DivergenceError, Scenario, Trajectory, run_scenario
from .measures import metrics, summary

FIELDS = ("t", "q", "q_ref", "v", "u", "u_star", "tau", "tau_applied", "weights", "psi_max")


def save_npz(traj: Trajectory, path: Path) -> None:
    """Every Trajectory field into one .npz file."""
    arrays: dict[str, Any] = {f: np.asarray(getattr(traj, f)) for f in FIELDS}
    np.savez_compressed(path, **arrays)


def run_file(path: Path, out: Path, figures: bool = True) -> dict[str, Any]:
    """Run the scenario in ``path``; write trajectory.npz, metrics.json (and fig1-4.png).

    A run that diverges writes what it recorded before (``result["diverged"]`` says when and
    why; None for a run that did not); one that diverges before its first record raises
    ``DivergenceError``."""
    scenario = Scenario.from_toml(path)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    diverged: dict[str, Any] | None = None
    try:
        traj = run_scenario(scenario)
    except DivergenceError as exc:
        if exc.trajectory is None or len(exc.trajectory) < 2:
            raise
        traj = exc.trajectory
        diverged = {"time": exc.time, "step": exc.step, "message": str(exc)}
    elapsed = time.perf_counter() - start
    result: dict[str, Any] = {
        "scenario_file": str(path),
        "wall_time_s": elapsed,
        "diverged": diverged,
        "metrics": metrics(traj, scenario=scenario).to_dict(),
        "summary": summary(traj, scenario=scenario).to_dict(),
        "scenario": scenario.to_dict(),
    }
    save_npz(traj, out / "trajectory.npz")
    (out / "metrics.json").write_text(json.dumps(result, indent=2) + "\n")
    files = [out / "trajectory.npz", out / "metrics.json"]
    if figures:
        from .plotting import write_figures, write_xy_figure

        files += write_figures(traj, out)
        files.append(write_xy_figure(traj, out))
    result["files"] = [str(f) for f in files]
    return result


def format_metrics(m: dict[str, Any]) -> str:
    """A short table of the metrics."""
    p, h = m["position"], m["heading"]
    lines = [
        f"{'':24}{'position [m]':>16}{'heading [rad]':>16}",
        f"{'IAE':24}{p['iae']:>16.4e}{h['iae']:>16.4e}",
        f"{'ISE':24}{p['ise']:>16.4e}{h['ise']:>16.4e}",
        f"{'ITAE':24}{p['itae']:>16.4e}{h['itae']:>16.4e}",
        f"{'RMS':24}{p['rms']:>16.4e}{h['rms']:>16.4e}",
        f"{'final':24}{p['final']:>16.4e}{h['final']:>16.4e}",
    ]
    for thr, ts in m["settling_time"].items():
        lines.append(f"settles below {thr:<10} {'never' if ts is None else f'{ts:.3f} s'}")
    lines.append(f"peak torque             {m['peak_torque']:.3f} N m")
    lines.append(f"control energy          {m['control_energy']:.4e} N^2 m^2 s")
    if "friction_needed" in m:
        f = m["friction_needed"]
        lines.append(f"tyre friction needed    {f['peak']:.3g} (wheels: "
                     + ", ".join(f"{w['peak']:.3g} at {w['time']:.3g} s" for w in f["wheels"]) + ")")
    return "\n".join(lines)
