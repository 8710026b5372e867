"""Command line: ``python -m nhtrack reproduce --out DIR``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Optional, Sequence


def _reproduce(args: argparse.Namespace) -> int:
    from .reproduce import format_table, reproduce

    try:
        import matplotlib  # noqa: F401

        figures = True
    except ImportError:
        from .plotting import INSTALL_HINT

        print(INSTALL_HINT, file=sys.stderr)
        figures = False
    result = reproduce(Path(args.out), t_end=args.t_end, dt=args.dt, figures=figures)
    print(format_table(result))
    print()
    print("wrote:")
    for f in result["files"]:
        print(f"  {f}")
    return 0 if figures else 2


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nhtrack", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="run Section 4 and write Figures 1-4 and summary.json")
    rep.add_argument("--out", required=True, help="output directory")
    rep.add_argument("--t-end", type=float, default=10.0, help="end time [s] (default 10)")
    rep.add_argument("--dt", type=float, default=1e-3, help="RK4 step [s] (default 1e-3)")
    rep.set_defaults(func=_reproduce)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ValueError as exc:
        parser.exit(2, f"error: {exc}\n")
    return 1


if __name__ == "__main__":
    sys.exit(main())
