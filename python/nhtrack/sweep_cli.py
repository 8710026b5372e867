"""``python -m nhtrack sweep FILE --out DIR``: a sweep described in a TOML file.

    base = "../scenarios/paper.toml"   # optional, relative to this file (default: the paper)
    metric = "position_rms"            # the column to plot (default position_rms)
    threads = 2                        # optional (the local engine's)
    lanes = "auto"                     # optional: "off", 1, 4 or 8 (run_batch's lanes; "4" too)
    engine = "local"                   # or "dask", with scheduler = "host:port", chunk = 16
    [grid]                             # every combination ...
    "robot.mass" = [0.5, 1.0, 2.0]
    "robot.inertia" = [0.5, 1.0, 2.0]
    # ... or random points:  [sample] "robot.mass" = [0.5, 4.0]  with  n = 100, seed = 0
"""

from __future__ import annotations

import difflib
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._core import Scenario
from .batch import sweep
from .table import Table

KNOWN = {"base", "metric", "threads", "grid", "sample", "n", "seed", "engine", "scheduler", "chunk", "lanes"}


def load_sweep(path: Path) -> dict[str, Any]:
    """Parse and check a sweep file."""
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - older Pythons
        import tomli as tomllib
    try:
        spec = tomllib.loads(Path(path).read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: {exc}") from None
    unknown = set(spec) - KNOWN
    if unknown:
        raise ValueError(f"{path}: unknown key(s) {sorted(unknown)}; known: {sorted(KNOWN)}")
    if ("grid" in spec) == ("sample" in spec):
        raise ValueError(f"{path}: give exactly one of [grid] or [sample]")
    return spec


def run_sweep_file(path: Path, out: Path, progress: bool = True, engine: str | None = None,
                   scheduler: str | None = None,
                   lanes: str | int | None = None) -> tuple[Table, list[Path], float]:
    """Run the sweep in ``path``; write results.csv, results.npz and sweep.png into ``out``.
    ``engine``, ``scheduler`` and ``lanes`` override the file's. A file may hold the settings
    of both engines: ``threads`` is read by the local engine, ``scheduler`` and ``chunk`` by
    the Dask engine. Returns the table, the files written and the seconds the runs took
    (without writing the files)."""
    path = Path(path)
    spec = load_sweep(path)
    base = Scenario.paper()
    if "base" in spec:
        base = Scenario.from_toml(path.parent / spec["base"])
    params = list(spec["grid"] if "grid" in spec else spec["sample"])
    metric = spec.get("metric", "position_rms")
    # the columns a sweep gives: its keys and the batch's metrics (an empty batch lists them)
    known = params + [k for k in _core.run_batch([], 1, "metrics", None, (0.1, 0.01), None) if k != "n"]
    if metric not in known:
        close = difflib.get_close_matches(str(metric), known, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"metric: unknown column {metric!r}{hint}; columns: {known}")
    engine = engine or spec.get("engine", "local")
    # each engine reads its own settings (a file may hold both)
    chunk = _integer(spec, "chunk", 16) if engine == "dask" else None
    start = time.perf_counter()
    table = sweep(
        base,
        grid=spec.get("grid"),
        sample=spec.get("sample"),
        n=spec.get("n"),
        seed=_integer(spec, "seed", 0),
        threads=spec.get("threads") if engine == "local" else None,
        progress=progress,
        engine=engine,
        scheduler=scheduler or (spec.get("scheduler") if engine == "dask" else None),
        chunk=chunk,
        lanes=spec.get("lanes", "auto") if lanes is None else lanes,
    )
    seconds = time.perf_counter() - start
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "results.csv", out / "results.npz"]
    table.to_csv(files[0])
    # a column of values of different lengths (a gain per channel or one) as JSON text, so
    # that np.load reads the file without allow_pickle
    arrays: dict[str, Any] = {
        k: (np.array([json.dumps(x) for x in v]) if v.dtype == object else v) for k, v in table.items()
    }
    np.savez_compressed(files[1], **arrays)
    try:
        files.append(plot_sweep(table, params, metric, out / "sweep.png", grid="grid" in spec))
    except ImportError as exc:
        print(exc, file=sys.stderr)
    return table, files, seconds


def plot_sweep(table: Table, params: list[str], metric: str, path: Path, grid: bool) -> Path:
    """A line plot over one swept parameter, a heatmap over two (grid), else a scatter."""
    from .plotting import new_figure

    fig = new_figure(figsize=(6.5, 4.5), dpi=120)
    ax = fig.subplots()
    y = np.asarray(table[metric], dtype=float)
    axes = [_axis(table[p]) for p in params]
    if len(params) == 2 and grid:
        (x0, xs), (y0, ys) = axes
        z = np.full((len(ys), len(xs)), np.nan)
        for a, b, v in zip(x0, y0, y):
            z[int(np.searchsorted(ys, b)), int(np.searchsorted(xs, a))] = v
        im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(xs)), _labels(table[params[0]], x0, xs))
        ax.set_yticks(range(len(ys)), _labels(table[params[1]], y0, ys))
        ax.set_xlabel(params[0])
        ax.set_ylabel(params[1])
        fig.colorbar(im, ax=ax, label=metric)
    else:
        x, xs = axes[0]
        order = np.argsort(x, kind="stable")
        ax.plot(x[order], y[order], "o-" if grid and len(params) == 1 else "o", ms=3)
        if not _numeric(table[params[0]]):
            ax.set_xticks(xs, _labels(table[params[0]], x, xs))
        ax.set_xlabel(params[0])
        ax.set_ylabel(metric)
        ax.grid(True, alpha=0.3)
    ax.set_title(f"{metric} over {', '.join(params)}")
    fig.savefig(path, bbox_inches="tight")
    return path


def _numeric(column: Any) -> bool:
    return np.ndim(column) == 1 and np.asarray(column).dtype.kind in "biuf"


def _axis(column: Any) -> tuple[np.ndarray, np.ndarray]:
    """A swept key's values as positions on an axis and the sorted distinct positions: the
    numbers themselves, or for list values (initial.q, a gain per channel) the index of each
    distinct value in order of appearance."""
    if _numeric(column):
        x = np.asarray(column, dtype=float)
        return x, np.unique(x)
    keys = [repr(np.asarray(v).tolist()) for v in column]
    index = {k: i for i, k in enumerate(dict.fromkeys(keys))}
    x = np.array([index[k] for k in keys], dtype=float)
    return x, np.unique(x)


def _labels(column: Any, x: np.ndarray, distinct: np.ndarray) -> list[str]:
    """Tick labels for the distinct positions of an axis from :func:`_axis`."""
    if _numeric(column):
        return [f"{v:g}" for v in distinct]
    first = {float(p): i for i, p in reversed(list(enumerate(x)))}
    return [str(np.asarray(column[first[float(p)]]).tolist()) for p in distinct]


def _integer(spec: dict[str, Any], key: str, default: int) -> int:
    """An integer setting of a sweep file, or a TypeError naming it."""
    value = spec.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{key} must be an integer, got {type(value).__name__} {value!r}")
    return value
