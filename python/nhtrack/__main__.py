"""Command line: ``python -m nhtrack reproduce --out DIR`` and ``python -m nhtrack run FILE --out DIR``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, Optional, Sequence

from .shipped import shipped_or_given


def _reproduce(args: argparse.Namespace) -> int:
    from .reproduce import format_table, reproduce

    figures = _have_matplotlib()
    result = reproduce(Path(args.out), t_end=args.t_end, dt=args.dt, figures=figures)
    print(format_table(result))
    _warn_traction(result)
    print()
    print("wrote:")
    for f in result["files"]:
        print(f"  {f}")
    return 0


def _warn_traction(m: dict[str, Any]) -> None:
    from .measures import traction_warning

    warning = traction_warning(m)
    if warning:
        print(warning, file=sys.stderr)


def _have_matplotlib() -> bool:
    """Whether the figures can be drawn; if not, say on stderr what to install. The numbers are
    written either way and the command succeeds (exit 0): the figures are optional."""
    try:
        import matplotlib  # noqa: F401

        return True
    except ImportError:
        from .plotting import INSTALL_HINT

        print(f"note: {INSTALL_HINT}; writing the numbers without them", file=sys.stderr)
        return False


def _run(args: argparse.Namespace) -> int:
    from .run import format_metrics, run_file

    figures = _have_matplotlib()
    result = run_file(shipped_or_given(args.file), Path(args.out), figures=figures)
    print(f"{args.file}: {result['wall_time_s'] * 1e3:.1f} ms")
    print(format_metrics(result["metrics"]))
    _warn_traction(result["metrics"])
    print()
    print("wrote:")
    for f in result["files"]:
        print(f"  {f}")
    if result["diverged"] is not None:
        print(f"error: the run diverged at t = {result['diverged']['time']:.6g} s (the files hold "
              f"the records before): {result['diverged']['message']}", file=sys.stderr)
        return 2
    return 0


def _lanes_argument(parser: argparse.ArgumentParser, default: str | None, also: str) -> None:
    """``--lanes``: run_batch's ``lanes`` (a width as a number)."""
    parser.add_argument("--lanes", choices=["auto", "off", "1", "4", "8"], default=default,
                        type=str, help=f"robots per SIMD pass: off runs one at a time ({also}; "
                        "the numbers are the same for every choice)")


def _sweep(args: argparse.Namespace) -> int:
    from .sweep_cli import run_sweep_file

    table, files, elapsed = run_sweep_file(shipped_or_given(args.file, sweep=True), Path(args.out),
                                           progress=not args.quiet, engine=args.engine,
                                           scheduler=args.scheduler, lanes=args.lanes)
    # the runs alone: writing the files and drawing the figure are not counted
    print(f"{table.rows} runs in {elapsed:.2f} s ({table.rows / elapsed:.1f} runs/s)")
    print("wrote:")
    for f in files:
        print(f"  {f}")
    return 0


def _ablation(args: argparse.Namespace) -> int:
    from .ablation import format_summary, run_ablation

    result = run_ablation(Path(args.out), quick=args.quick, threads=args.threads, progress=not args.quiet,
                          lanes=args.lanes)
    if "figures_skipped" in result:
        print(result["figures_skipped"])
    print(format_summary(result))
    print()
    print("wrote:")
    for f in ["ablation.csv", "ablation.json"]:
        print(f"  {Path(args.out) / f}")
    for f in result["figures"]:
        print(f"  {f}")
    return 0


def _animate(args: argparse.Namespace) -> int:
    from . import Scenario, animate, run_scenario

    scenario = Scenario.from_toml(shipped_or_given(args.file))
    traj = run_scenario(scenario)
    out = animate(traj, Path(args.out), scenario=scenario, fps=args.fps, speed=args.speed)
    print(f"wrote {out}")
    return 0


def _first_sentence(text: str, width: int = 100) -> str:
    """The first sentence of a file's leading comment block, shortened to ``width``."""
    words: list[str] = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        words += line[1:].split()
    sentence = " ".join(words)
    end = sentence.find(". ")
    sentence = sentence if end < 0 else sentence[: end + 1]
    return sentence if len(sentence) <= width else sentence[: width - 3].rstrip() + "..."


def _scenarios(args: argparse.Namespace) -> int:
    from . import SCENARIOS, SWEEPS

    for p in sorted(SCENARIOS.glob("*.toml")):
        print(f"{p.stem:<22} {_first_sentence(p.read_text())}")
    print(f"(in {SCENARIOS}; `python -m nhtrack run NAME --out DIR` runs one)")
    print()
    for p in sorted(SWEEPS.glob("*.toml")):
        print(f"{p.stem:<22} {_first_sentence(p.read_text())}")
    print(f"(sweeps, in {SWEEPS}; `python -m nhtrack sweep NAME --out DIR` runs one)")
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nhtrack", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="run Section 4 and write Figures 1-4 and summary.json")
    rep.add_argument("--out", required=True, help="output directory")
    rep.add_argument("--t-end", type=float, default=10.0, help="end time [s] (default 10)")
    rep.add_argument("--dt", type=float, default=1e-3, help="RK4 step [s] (default 1e-3)")
    rep.set_defaults(func=_reproduce)
    run = sub.add_parser("run", help="run a scenario file; write trajectory.npz, metrics.json, figures")
    run.add_argument("file", help="scenario TOML file, or the name of a shipped one (see `scenarios`)")
    run.add_argument("--out", required=True, help="output directory")
    run.set_defaults(func=_run)
    an = sub.add_parser("animate", help="run a scenario file and write a GIF of the robot")
    an.add_argument("file", help="scenario TOML file, or the name of a shipped one (see `scenarios`)")
    an.add_argument("--out", default="run.gif", help="GIF file (default run.gif)")
    an.add_argument("--fps", type=float, default=25.0, help="frames per second (default 25)")
    an.add_argument("--speed", type=float, default=1.0, help="times real time (default 1)")
    an.set_defaults(func=_animate)
    sc = sub.add_parser("scenarios", help="list the shipped scenario files")
    sc.set_defaults(func=_scenarios)
    sw = sub.add_parser("sweep", help="run a sweep file; write results.csv, results.npz, sweep.png")
    sw.add_argument("file", help="sweep TOML file, or the name of a shipped one (see `scenarios`)")
    sw.add_argument("--out", required=True, help="output directory")
    sw.add_argument("--engine", choices=["local", "dask"], default=None, help="default: local")
    sw.add_argument("--scheduler", default=None, help="dask scheduler address (default: a LocalCluster)")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    _lanes_argument(sw, default=None, also="default: the file's lanes, else auto")
    sw.set_defaults(func=_sweep)
    ab = sub.add_parser("ablation", help="when does the network help? controllers x plants x references")
    ab.add_argument("--out", required=True, help="output directory")
    ab.add_argument("--quick", action="store_true", help="2 x 2 plants, k2 = 10 and 0.1, the paper's k1 and r (seconds)")
    ab.add_argument("--threads", type=int, default=None)
    ab.add_argument("--quiet", action="store_true", help="no progress bar")
    _lanes_argument(ab, default="auto", also="default auto")
    ab.set_defaults(func=_ablation)
    args = parser.parse_args(argv)
    from . import DivergenceError

    try:
        return int(args.func(args))
    except (ValueError, TypeError, DivergenceError, OSError, ImportError) as exc:
        # bad settings (of the wrong value or type), a run that diverged, a missing file, an
        # output directory that cannot be made or an optional package not installed (Pillow
        # for animate): a message, not a traceback
        parser.exit(2, f"error: {exc}\n")
    return 1


if __name__ == "__main__":
    sys.exit(main())
