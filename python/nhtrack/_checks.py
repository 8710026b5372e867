"""Checks of arguments that more than one entry point takes."""

from __future__ import annotations

import decimal
import numbers
from typing import Any, Iterable

import numpy as np
import numpy.typing as npt

from ._core import Scenario


def scenario_list(scenarios: Iterable[Scenario]) -> list[Scenario]:
    """The scenarios as a list, or a TypeError naming the first item that is not one."""
    if isinstance(scenarios, Scenario):
        raise TypeError("scenarios must be a list of nhtrack.Scenario, got one Scenario (pass [scenario])")
    try:
        items = list(scenarios)
    except TypeError:
        raise TypeError(f"scenarios must be a list of nhtrack.Scenario, got {type(scenarios).__name__}") from None
    for i, s in enumerate(items):
        if not isinstance(s, Scenario):
            raise TypeError(f"scenarios[{i}]: expected nhtrack.Scenario, got {type(s).__name__}")
    return items


def _is_real(x: Any) -> bool:
    """Whether an element of an object array is a real number (those are cast)."""
    return isinstance(x, (numbers.Real, decimal.Decimal))


def real_array(value: Any, name: str, expected: str) -> npt.NDArray[np.float64]:
    """``value`` as a float64 array, or a TypeError naming ``name`` when it is not real numbers:
    complex numbers, strings, None and masked arrays are refused, not cast (numpy's cast would
    drop an imaginary part with a warning, read "1.5" as 1.5, None as NaN and a masked
    element's hidden value as a number). Real numbers of any type are cast, also in an object
    array (Python ints past 2^63, fractions, decimals). ``expected`` says what ``name`` must
    be, with ``{kind}`` where "numbers" or "real numbers" goes (the crate's check of a
    PlantBatch's arrays calls this one)."""
    if type(value) is np.ndarray and value.dtype == np.float64:
        return value
    what = type(value).__name__
    if isinstance(value, np.ma.MaskedArray):
        raise TypeError(f"{name} must be {expected.format(kind='numbers')}, got a masked array "
                        "(a masked element has no value; pass value.filled(...) or the data)")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as e:  # a ragged list
        raise TypeError(f"{name} must be {expected.format(kind='numbers')}, got {what}") from e
    if raw.dtype.kind == "O":
        odd = next((x for x in raw.flat if not _is_real(x)), raw)
        if odd is not raw:
            raise TypeError(f"{name} must be {expected.format(kind='real numbers')}, got {what} "
                            f"holding {type(odd).__name__}")
        return raw.astype(np.float64)
    if raw.dtype.kind not in "biuf":
        raise TypeError(f"{name} must be {expected.format(kind='real numbers')}, got {what} "
                        f"of dtype {raw.dtype}")
    return raw.astype(np.float64, copy=False)

