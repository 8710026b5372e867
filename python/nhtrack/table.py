"""``Table``: the results of many runs, one row per run (``run_batch``, ``sweep``, the ablation)."""

from __future__ import annotations

import csv
import json
from collections.abc import Iterator, Mapping
from typing import Any, Optional, Sequence

import numpy as np
import numpy.typing as npt

from ._core import Trajectory

__all__ = ["Table", "TRAJECTORY_FIELDS"]

TRAJECTORY_FIELDS = ("t", "q", "q_ref", "v", "u", "u_star", "tau", "tau_applied", "weights", "psi_max")
"""The Trajectory fields that ``Table.arrays`` stacks and ``to_xarray`` holds."""

# each stacked field's dimensions after (run, record); the trailing ones by their meaning
_DIMS = {
    "t": (),
    "q": ("coordinate",),
    "q_ref": ("coordinate",),
    "v": ("velocity",),
    "u": ("input",),
    "u_star": ("input",),
    "tau": ("wheel",),
    "tau_applied": ("wheel",),
    "weights": ("node", "wheel"),
    "psi_max": (),
}


class Table(Mapping[str, npt.NDArray[Any]]):
    """Columns of equal length, one row per run: a read-only mapping of column name to numpy
    array (``table["position_rms"]``, a read-only array), in the order of the runs.

    ``len(table)`` and iteration are over the columns, as for any mapping; ``table.rows`` is
    the number of runs. ``trajectories``: the runs' trajectories when :func:`nhtrack.run_batch`
    kept them (``keep="decimated"`` or ``"full"``), else None; ``arrays``: each trajectory field
    stacked into one (runs, records, ...) array when every run has the same shapes, else None.
    """

    __slots__ = ("_columns", "_rows", "_trajectories", "_arrays")

    def __init__(
        self,
        columns: Optional[Mapping[str, Any]] = None,
        trajectories: Optional[Sequence[Trajectory]] = None,
        arrays: Optional[Mapping[str, npt.NDArray[Any]]] = None,
    ) -> None:
        cols = {str(k): _column_array(k, v) for k, v in (columns or {}).items()}
        lengths = {k: (len(v) if v.ndim else -1) for k, v in cols.items()}
        for k, n in lengths.items():
            if n < 0:
                raise ValueError(f"columns[{k!r}]: a column is a sequence of one value per run, got a scalar")
        if len(set(lengths.values())) > 1:
            raise ValueError(f"columns: every column needs one value per run, got lengths {lengths}")
        for v in cols.values():
            v.flags.writeable = False
        self._columns: dict[str, npt.NDArray[Any]] = cols
        self._rows = next(iter(lengths.values()), 0)
        self._trajectories: Optional[tuple[Trajectory, ...]] = None if trajectories is None else tuple(trajectories)
        self._arrays: Optional[dict[str, npt.NDArray[Any]]] = None
        if arrays is not None:
            self._arrays = {k: np.asarray(v) for k, v in arrays.items()}
            for v in self._arrays.values():
                v.flags.writeable = False

    @property
    def trajectories(self) -> Optional[tuple[Trajectory, ...]]:
        """The runs' trajectories when :func:`nhtrack.run_batch` kept them, else None."""
        return self._trajectories

    @property
    def arrays(self) -> Optional[Mapping[str, npt.NDArray[Any]]]:
        """Each kept trajectory field stacked into one read-only (runs, records, ...) array
        when every run has the same shapes, else None."""
        return None if self._arrays is None else dict(self._arrays)

    def __getitem__(self, name: str) -> npt.NDArray[Any]:
        try:
            return self._columns[name]
        except KeyError:
            raise KeyError(f"{name!r}: no such column; the columns are {self.columns}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)

    @property
    def rows(self) -> int:
        """The number of runs."""
        return self._rows

    @property
    def columns(self) -> list[str]:
        """The column names, in order."""
        return list(self._columns)

    def row(self, i: int) -> dict[str, Any]:
        """Run ``i``'s values, as Python scalars (lists for a list-valued column)."""
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)):
            raise TypeError(f"row index must be an integer, got {type(i).__name__}")
        if not -self._rows <= i < self._rows:
            raise IndexError(f"row {i}: the table has {self._rows} rows")
        return {k: _python(v[i]) for k, v in self._columns.items()}

    def to_dict(self) -> dict[str, npt.NDArray[Any]]:
        """A plain dict of the columns (the arrays themselves, not copies)."""
        return dict(self._columns)

    def __repr__(self) -> str:
        shown = ", ".join(self.columns[:6]) + (", ..." if len(self) > 6 else "")
        return f"Table({self._rows} rows x {len(self)} columns: {shown})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Table):
            return NotImplemented
        return self.columns == other.columns and all(
            np.array_equal(self[k], other[k], equal_nan=self[k].dtype.kind == "f") for k in self
        )

    __hash__ = None  # type: ignore[assignment]  # mutable arrays inside

    def to_pandas(self) -> Any:
        """A pandas DataFrame, one row per run (needs pandas)."""
        try:
            import pandas as pd  # type: ignore[import-untyped, unused-ignore]
        except ImportError as exc:
            raise ImportError("to_pandas() needs pandas: pip install pandas") from exc
        # a column of lists (a grid over initial.q or over gains per channel) as one object each
        return pd.DataFrame({k: (list(v) if np.ndim(v) != 1 else v) for k, v in self.items()})

    def to_csv(self, path: Any) -> None:
        """Write the table as CSV (csv module quoting): a header line, then one row per run;
        numbers in their shortest round-trip form, strings as they are, list values (a grid
        over ``initial.q``, say) as JSON lists."""

        def cell(v: Any) -> Any:
            if np.ndim(v) > 0:
                return json.dumps(np.asarray(v).tolist())
            v = v.item() if hasattr(v, "item") else v
            return repr(v) if isinstance(v, float) else v

        names = self.columns
        cols = [self[k] for k in names]
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(names)
            for i in range(self._rows):
                w.writerow([cell(c[i]) for c in cols])

    def to_xarray(self) -> Any:
        """The kept trajectories and the metrics as one ``xarray.Dataset`` (needs xarray):
        each trajectory field a variable over (run, record, ...), the time ``t`` a coordinate
        over (run, record), and each one-number-per-run column a variable over ``run``.
        Needs ``arrays`` (``run_batch(..., keep="decimated"`` or ``"full")`` with runs of one
        shape)."""
        try:
            import xarray as xr  # type: ignore[import-untyped, unused-ignore]
        except ImportError as exc:
            raise ImportError("to_xarray() needs xarray: pip install xarray") from exc
        if self._arrays is None:
            if self._trajectories is None:
                why = 'no trajectories were kept: run_batch(..., keep="decimated") or keep="full"'
            elif not self._trajectories:
                why = "the batch was empty: there are no trajectories"
            else:
                why = "the runs' trajectories differ in shape (records or network nodes)"
            raise ValueError(f"to_xarray: {why}; to_pandas() gives the metrics alone")
        data: dict[str, Any] = {}
        for name, a in self._arrays.items():
            if name == "t":
                continue
            data[name] = (("run", "record") + _DIMS.get(name, tuple(f"{name}_{i}" for i in range(a.ndim - 2))), a)
        for name, col in self._columns.items():
            if col.ndim == 1 and col.dtype != object:
                data[name] = (("run",), col)
        coords = {"run": np.arange(self._rows), "t": (("run", "record"), self._arrays["t"])}
        return xr.Dataset(data, coords=coords)


def _column_array(name: Any, values: Any) -> npt.NDArray[Any]:
    """A column as an array: numbers as numbers, lists of one length as rows, a mix of lengths
    (``[[10, 1], 5]``: a gain per channel or not) as an object array of the values."""
    try:
        a = np.asarray(values)
        if a.dtype != object:
            return a.copy() if a is values else a
    except ValueError:
        pass
    if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
        raise ValueError(f"columns[{name!r}]: a column is a sequence of one value per run, got {values!r}")
    out = np.empty(len(values), dtype=object)
    out[:] = [np.asarray(v).tolist() for v in values]
    return out


def _python(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    return v.item() if hasattr(v, "item") else v
