"""The scenario and sweep files shipped with the package, found by name."""

from __future__ import annotations

import logging
from pathlib import Path

from . import SCENARIOS, SWEEPS

__all__ = ["shipped_or_given"]


def shipped_or_given(file: str, sweep: bool = False) -> Path:
    """The scenario file (or with ``sweep``, the sweep file) ``file`` names: the path itself when
    it exists, else the shipped one of that name (``waypoints``, ``waypoints.toml`` or
    ``scenarios/waypoints.toml`` from ``nhtrack.SCENARIOS``; ``mass_inertia`` or
    ``sweeps/mass_inertia.toml`` from ``nhtrack.SWEEPS``), so the README's commands work outside
    a checkout."""
    folder, what = (SWEEPS, "sweep") if sweep else (SCENARIOS, "scenario")
    path = Path(file)
    if path.exists():
        return path
    name = path.name if path.suffix == ".toml" else f"{path.name}.toml"
    if path.parent in (Path("."), Path(folder.name)) and (folder / name).is_file():
        logging.getLogger("nhtrack").info("%s: no such file, using the shipped %s %s", file, what,
                                          folder / name)
        return folder / name
    shipped = ", ".join(sorted(p.stem for p in folder.glob("*.toml")))
    raise ValueError(f"{file}: no such file, and no shipped {what} of that name (shipped: {shipped})")
