"""Section 4 of the paper: run it, summarise it, draw Figures 1-4."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from ._core import Simulator
from .measures import summary


def reproduce(out: Path, t_end: float = 10.0, dt: float = 1e-3, figures: bool = True) -> dict[str, Any]:
    """Run the paper preset to ``t_end`` and write summary.json (and fig1-4.png) into ``out``."""
    if not t_end > 0:
        raise ValueError(f"t_end must be > 0, got {t_end}")
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    if t_end / dt > 2e7:
        raise ValueError(
            f"--t-end: {t_end:g} s at dt = {dt:g} s is {t_end / dt:.3g} steps; reproduce records "
            "every step (it draws Figures 1-4), so it stops at 2e7: for longer runs use "
            "`python -m nhtrack run FILE` with simulation.log_every in the scenario"
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sim = Simulator.paper()
    start = time.perf_counter()
    traj = sim.run(t_end=t_end, dt=dt, log_every=1)
    elapsed = time.perf_counter() - start
    result: dict[str, Any] = summary(traj, scenario=sim.scenario).to_dict()
    result["dt"] = dt
    result["integrator"] = "rk4"
    result["wall_time_s"] = elapsed
    result["scenario"] = sim.scenario.to_dict()
    (out / "summary.json").write_text(json.dumps(result, indent=2) + "\n")
    files = [out / "summary.json"]
    if figures:
        from .plotting import write_figures

        files += write_figures(traj, out)
    result["files"] = [str(f) for f in files]
    return result


def format_table(s: dict[str, Any]) -> str:
    """The summary as a short text table."""
    fe = s["final_error"]
    lines = [
        f"paper preset, RK4, dt = {s['dt']} s, t in [0, {s['t_end']:g}] s "
        f"({s['records']} records, {s['wall_time_s'] * 1e3:.1f} ms)",
        "",
        f"  final |x - q_d1|        {abs(fe['x']):.3e} m",
        f"  final |y - q_d2|        {abs(fe['y']):.3e} m",
        f"  final |theta - q_d3|    {abs(fe['theta']):.3e} rad",
        f"  final ||q - q_d||       {fe['norm']:.3e}",
    ]
    for thr, ts in s["settling_time"].items():
        txt = "not reached" if ts is None else f"{ts:.3f} s"
        lines.append(f"  ||q - q_d|| < {thr:<5} after {txt}")
    lines += [
        f"  max |tau|               {s['max_abs_tau']:.3f} N m",
        f"  largest RBF activation  {s['max_rbf_activation']:.3e}",
        f"  max |W|                 {s['max_abs_weight']:.3e}",
    ]
    if "friction_needed" in s:
        f = s["friction_needed"]
        wheel = max(range(2), key=lambda i: f["wheels"][i]["peak"])
        lines.append(f"  tyre friction needed    {f['peak']:.1f} (wheel {wheel + 1} at "
                     f"t = {f['wheels'][wheel]['time']:.3f} s)")
    return "\n".join(lines)
