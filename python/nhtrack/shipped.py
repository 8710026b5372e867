"""The scenario files shipped with the package, found by name."""

from __future__ import annotations

import logging
from pathlib import Path

from . import SCENARIOS

__all__ = ["shipped_or_given"]


def shipped_or_given(file: str) -> Path:
    """The scenario file ``file`` names: the path itself when it exists, else the shipped
    scenario of that name (``waypoints``, ``waypoints.toml`` or ``scenarios/waypoints.toml``, from
    ``nhtrack.SCENARIOS``), so the README's commands work outside a checkout."""
    path = Path(file)
    if path.exists():
        return path
    name = path.name if path.suffix == ".toml" else f"{path.name}.toml"
    if path.parent in (Path("."), Path("scenarios")) and (SCENARIOS / name).is_file():
        logging.getLogger("nhtrack").info("%s: no such file, using the shipped scenario %s", file,
                                          SCENARIOS / name)
        return SCENARIOS / name
    shipped = ", ".join(sorted(p.stem for p in SCENARIOS.glob("*.toml")))
    raise ValueError(f"{file}: no such file, and no shipped scenario of that name (shipped: {shipped})")
