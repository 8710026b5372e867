"""Many closed-loop runs at native speed: ``run_batch`` and ``sweep``."""

from __future__ import annotations

import itertools
import logging
import math
import numbers
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core
from ._checks import scenario_list
from ._core import Scenario
from .table import TRAJECTORY_FIELDS, Table

logger = logging.getLogger(__name__)


def _progress_bar(total: int, enabled: bool) -> tuple[Optional[Callable[[int, int], None]], Any]:
    if not enabled:
        return None, None
    try:
        from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        import sys

        logger.info('progress: tqdm is not installed, counting runs on stderr instead '
                    '(pip install "nhtrack[progress]" for a progress bar)')

        def report(done: int, n: int) -> None:
            print(f"\r{done}/{n} runs", end="" if done < n else "\n", file=sys.stderr, flush=True)

        return report, None
    bar = tqdm(total=total, unit="run", smoothing=0.1)

    def update(done: int, n: int) -> None:
        bar.update(done - bar.n)

    return update, bar


def run_batch(
    scenarios: Iterable[Scenario],
    threads: Optional[int] = None,
    keep: str = "metrics",
    stride: Optional[int] = None,
    thresholds: Sequence[float] = (0.1, 0.01),
    progress: bool = False,
    lanes: Union[str, int, None] = "auto",
) -> Table:
    """Run independent scenarios on ``threads`` threads (None: all cores; at most 1024, and
    never more than there are scenarios), GIL released.

    Returns a :class:`Table` with one row of metrics per scenario (``position_rms``,
    ``heading_iae``, ``settling_0.1``, ``peak_torque``, ``control_energy``, ``diverged``, ...).
    ``keep="decimated"`` (every ``stride``-th record, default 10; ``stride`` with any other
    ``keep`` is a ValueError) or ``"full"`` adds a ``trajectories`` list
    (not a column) and, when all runs have the same number of records and network nodes,
    ``arrays``: each trajectory field stacked into one (runs, records, ...) numpy array (else
    ``arrays`` is None). Results are bit-identical to running the scenarios one by one, whatever the
    thread count. A bad scenario raises ValueError naming its index before any work starts;
    Ctrl-C stops the batch.

    ``lanes``: with ``"auto"`` (default), metrics-only runs of the paper's kind of loop go
    through SIMD lanes, 4 robots per instruction on a CPU with AVX2 (one by one without it):
    continuous mode, RK4, the unicycle with exact sensors (friction, torque limit and
    disturbances allowed), a circle in the world chart (no ``planner.frame``), the Riccati
    planner, the neural controller with the diagonal network and the full, unscaled ten-signal
    input. Runs that share ``dt``, ``t_end``, ``log_every`` and the number of nodes are grouped,
    four at a time; leftovers that fill at most half the lanes, and every other run, go one by
    one. ``"off"`` runs every scenario one by one; 4 or 8 set the robots per pass (one per
    pass without AVX2); 1 is one robot per pass through the lanes, slower than ``"off"``, for
    checking; None is ``"auto"``. Every choice gives the same numbers, bit for bit.
    """
    items = scenario_list(scenarios)
    callback, bar = _progress_bar(len(items), progress)
    try:
        raw = _core.run_batch(items, threads, keep, stride, thresholds, callback, lanes)
    finally:
        if bar is not None:
            bar.close()
    trajectories = raw.pop("trajectories", None)
    raw.pop("n", None)
    if trajectories is None:
        return Table(raw)
    # stacked (runs, records, ...) arrays when every run has the same shape of every field
    # (the same number of records and of network nodes); otherwise None, and the
    # trajectories are still there
    shapes = {tuple(np.shape(getattr(tr, f)) for f in TRAJECTORY_FIELDS) for tr in trajectories}
    arrays = None
    if trajectories and len(shapes) == 1:
        arrays = {f: np.stack([np.asarray(getattr(tr, f)) for tr in trajectories]) for f in TRAJECTORY_FIELDS}
    elif trajectories:
        logger.info("run_batch: the runs' trajectories differ in shape (records or network "
                    "nodes), so table.arrays is None; table.trajectories holds them")
    return Table(raw, trajectories=trajectories, arrays=arrays)


Value = Union[float, int, str, bool, Sequence[float]]  # a list: per-channel gains, a pose


def _is_list_of_values(values: Any) -> bool:
    """A list, tuple, numpy array, pandas Series, ...: not a string, a mapping or a scalar."""
    if isinstance(values, (str, bytes, Mapping)):
        return False
    try:
        len(values)
        iter(values)
    except TypeError:
        return False
    return True


def _grid_points(grid: Mapping[str, Sequence[Value]]) -> list[dict[str, Value]]:
    keys = list(grid)
    for k in keys:
        values = grid[k]
        if not _is_list_of_values(values):
            raise ValueError(f"grid[{k!r}] must be a list of values, got {values!r}")
        if len(values) == 0:
            raise ValueError(f"grid[{k!r}] is empty")
    return [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]


def _holds_integer(base: Scenario, key: str) -> bool:
    try:
        v = base.get(key)
    except ValueError:
        return False
    return isinstance(v, int) and not isinstance(v, bool)


def _sample_points(sample: Mapping[str, Any], n: int, seed: int, base: Scenario) -> list[dict[str, Value]]:
    if n is None or n < 1:
        raise ValueError(f"n must be >= 1 for sampling, got {n!r}")
    rng = np.random.default_rng(seed)
    cols: dict[str, Any] = {}
    for k, spec in sample.items():
        if (isinstance(spec, (tuple, list)) and len(spec) == 2
                and all(isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_)) for x in spec)):
            lo, hi = float(spec[0]), float(spec[1])
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ValueError(f"sample[{k!r}]: the range must be finite, got {spec!r}")
            if not hi >= lo:
                raise ValueError(f"sample[{k!r}]: range must be (low, high), got {spec!r}")
            if _holds_integer(base, k):
                # an integer setting (a seed, log_every): integers in [low, high]
                if not (lo.is_integer() and hi.is_integer()):
                    raise ValueError(f"sample[{k!r}]: {k} is an integer; give integer bounds, got {spec!r}")
                logger.info("sample[%r]: the base scenario holds an integer there, so the points are "
                            "integers in [%d, %d]", k, int(lo), int(hi))
                cols[k] = [int(x) for x in rng.integers(int(lo), int(hi), n, endpoint=True)]
            else:
                cols[k] = rng.uniform(lo, hi, n)
        elif isinstance(spec, dict) and "choices" in spec:
            choices = list(spec["choices"])
            if not choices:
                raise ValueError(f"sample[{k!r}]: choices is empty")
            cols[k] = [choices[i] for i in rng.integers(0, len(choices), n)]
        else:
            raise ValueError(f"sample[{k!r}]: expected (low, high) or {{'choices': [...]}}, got {spec!r}")
    return [{k: (float(cols[k][i]) if isinstance(cols[k], np.ndarray) else cols[k][i]) for k in cols} for i in range(n)]


def sweep_scenarios(
    base: Scenario,
    grid: Optional[Mapping[str, Sequence[Value]]] = None,
    sample: Optional[Mapping[str, Any]] = None,
    n: Optional[int] = None,
    seed: int = 0,
) -> tuple[list[dict[str, Value]], list[Scenario]]:
    """The parameter points and scenarios of a sweep (see :func:`sweep`)."""
    if not isinstance(base, Scenario):
        raise TypeError(f"base must be an nhtrack.Scenario, got {type(base).__name__}")
    if n is not None and (isinstance(n, bool) or not isinstance(n, (int, np.integer))):
        raise TypeError(f"n must be an integer, got {type(n).__name__}")
    if (grid is None) == (sample is None):
        raise ValueError("give exactly one of grid= or sample=")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed must be an integer, got {type(seed).__name__}")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    if grid is not None and n is not None:
        raise ValueError("n: the number of random points applies to sample= only (a grid runs "
                         "every combination)")
    if grid is not None and len(grid) == 0:
        raise ValueError("grid: give at least one key to vary (an empty grid would run the base once)")
    if sample is not None and len(sample) == 0:
        raise ValueError("sample: give at least one key to vary")
    points = _grid_points(grid) if grid is not None else _sample_points(sample, n, seed, base)  # type: ignore[arg-type]
    scenarios = []
    for i, p in enumerate(points):
        try:
            scenarios.append(base.with_values(p))
        except ValueError as exc:
            raise ValueError(f"point {i} {p}: {exc}") from None
    return points, scenarios


def sweep(
    base: Scenario,
    grid: Optional[Mapping[str, Sequence[Value]]] = None,
    sample: Optional[Mapping[str, Any]] = None,
    n: Optional[int] = None,
    seed: int = 0,
    threads: Optional[int] = None,
    thresholds: Sequence[float] = (0.1, 0.01),
    progress: bool = False,
    engine: str = "local",
    scheduler: Optional[str] = None,
    chunk: Optional[int] = None,
    lanes: Union[str, int, None] = "auto",
) -> Table:
    """Run ``base`` over a grid (``grid={"robot.mass": [0.5, 1, 2], ...}``: every combination) or
    a random sample (``sample={"robot.mass": (0.5, 4.0)}, n=100, seed=0``: uniform in each
    range, integers in it for an integer setting such as ``simulation.seed``, or
    ``{"choices": [...]}``). Returns a :class:`Table` with one column per swept key
    and one per metric. ``engine="dask"`` sends chunks of scenarios to a dask.distributed
    cluster (``scheduler`` address, or a LocalCluster), ``chunk`` scenarios per task (default
    16); results are identical. ``threads`` is the local engine's, ``scheduler`` and ``chunk``
    the Dask engine's: one given to the other engine is a ValueError. ``lanes`` is
    :func:`run_batch`'s (for the Dask engine, applied to each chunk on its worker).
    """
    if engine not in ("local", "dask"):
        raise ValueError(f"engine must be 'local' or 'dask', got {engine!r}")
    unused: dict[str, Any] = {"scheduler": scheduler, "chunk": chunk} if engine == "local" else {"threads": threads}
    for name, value in unused.items():
        if value is not None:
            raise ValueError(f"{name}: applies to engine={'dask' if engine == 'local' else 'local'!r}, "
                             f"not engine={engine!r} (got {value!r})")
    points, scenarios = sweep_scenarios(base, grid, sample, n, seed)
    result: Mapping[str, Any]
    if engine == "local":
        result = run_batch(scenarios, threads=threads, thresholds=thresholds, progress=progress, lanes=lanes)
    else:
        from .dask_engine import run_batch_dask

        result = run_batch_dask(scenarios, scheduler=scheduler, chunk=16 if chunk is None else chunk,
                                thresholds=thresholds, progress=progress, lanes=lanes)
    columns: dict[str, Any] = {k: [p[k] for p in points] for k in points[0]}
    columns.update(result)
    return Table(columns)
