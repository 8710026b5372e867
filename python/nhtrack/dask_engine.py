"""Scale-out of batches on a dask.distributed cluster (``pip install "nhtrack[dask]"``)."""

from __future__ import annotations

import logging
import numbers
from typing import Any, Optional, Sequence, Union

import numpy as np

from . import _core
from ._checks import scenario_list
from ._core import Scenario
from .table import Table

logger = logging.getLogger(__name__)


def _run_chunk(tomls: list[str], thresholds: Sequence[float], lanes: Union[str, int] = "auto") -> dict[str, Any]:
    # runs on a worker: one thread per task, dask provides the parallelism
    scenarios = [_core.Scenario.from_toml_str(t) for t in tomls]
    raw = _core.run_batch(scenarios, 1, "metrics", None, thresholds, None, lanes)
    raw.pop("n", None)
    return raw


def run_batch_dask(
    scenarios: Sequence[Scenario],
    scheduler: Optional[str] = None,
    chunk: int = 16,
    thresholds: Sequence[float] = (0.1, 0.01),
    progress: bool = False,
    lanes: Union[str, int, None] = "auto",
) -> Table:
    """Like :func:`nhtrack.run_batch` (metrics only), with chunks of ``chunk`` scenarios sent to
    the dask scheduler at ``scheduler`` (None: a LocalCluster of 2 worker processes on this
    machine, which, as every process-based Dask cluster, needs a script's work under
    ``if __name__ == "__main__":``). ``lanes`` is :func:`nhtrack.run_batch`'s, applied on each
    worker to its chunk (so a chunk of ``chunk`` runs is grouped into lanes by itself). An
    empty list gives the empty table :func:`nhtrack.run_batch` gives, without a cluster."""
    # validate everything here first, so a bad argument or scenario is named before any work;
    # the batch of no scenarios is the table of no rows
    empty = _core.run_batch([], 1, "metrics", None, thresholds, None, lanes)
    empty.pop("n", None)
    if isinstance(chunk, bool) or not isinstance(chunk, numbers.Integral):
        raise TypeError(f"chunk must be an integer, got {type(chunk).__name__}")
    chunk = int(chunk)  # a numpy integer would slice in its own (overflowing) arithmetic
    if chunk < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk}")
    scenarios = scenario_list(scenarios)
    for i, s in enumerate(scenarios):
        try:
            s.validate()
        except ValueError as exc:
            raise ValueError(f"scenarios[{i}].{exc}") from None
    if not scenarios:
        return Table(empty)
    try:
        from dask import distributed
    except ImportError as exc:
        raise ImportError('engine="dask" needs dask.distributed: pip install "nhtrack[dask]"') from exc
    dd: Any = distributed  # untyped: its calls are Any to the type checker

    tomls = [s.to_toml() for s in scenarios]
    chunks = [tomls[i : i + chunk] for i in range(0, len(tomls), chunk)]
    cluster = None
    if scheduler is None:
        logger.info("run_batch_dask: no scheduler address, starting a LocalCluster of 2 worker "
                    "processes on this machine")
        cluster = dd.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        client = dd.Client(cluster)
    else:
        client = dd.Client(scheduler)
    try:
        futures = client.map(_run_chunk, chunks, thresholds=list(thresholds), lanes=lanes, pure=False)
        if progress:
            dd.progress(futures)
        parts = client.gather(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    keys = list(parts[0]) if parts else []
    return Table({k: np.concatenate([np.asarray(p[k]) for p in parts]) for k in keys})
