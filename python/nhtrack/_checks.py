"""Checks of arguments that more than one entry point takes."""

from __future__ import annotations

from typing import Any, Iterable

import numpy as np
import numpy.typing as npt

from ._core import Scenario


def scenario_list(scenarios: Iterable[Scenario]) -> list[Scenario]:
    """The scenarios as a list, or a TypeError naming the first item that is not one."""
    items = list(scenarios)
    for i, s in enumerate(items):
        if not isinstance(s, Scenario):
            raise TypeError(f"scenarios[{i}]: expected nhtrack.Scenario, got {type(s).__name__}")
    return items


def real_array(value: Any, name: str, expected: str) -> npt.NDArray[np.float64]:
    """``value`` as a float64 array, or a TypeError naming ``name`` when it is not real numbers:
    complex numbers, strings, None and other objects are refused, not cast (numpy's cast would
    drop an imaginary part with a warning, read "1.5" as 1.5 and None as NaN). ``expected``
    says what ``name`` must be, with ``{kind}`` where "numbers" or "real numbers" goes (the
    messages of the crate's check of a PlantBatch's arrays)."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64:
        return value
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as e:  # a ragged list
        raise TypeError(f"{name} must be {expected.format(kind='numbers')}, got {type(value).__name__}") from e
    if raw.dtype.kind not in "biuf":
        raise TypeError(f"{name} must be {expected.format(kind='real numbers')}, got {type(value).__name__} "
                        f"of dtype {raw.dtype}")
    return raw.astype(np.float64, copy=False)
