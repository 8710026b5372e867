"""nhtrack: adaptive neural-network tracking control of uncertain nonholonomic robots.

The closed loop of Wang, Qu, Obeng and Wu ("Approximation Based Adaptive Tracking Control of
Uncertain Nonholonomic Mechanical Systems") in Rust, driven from Python with numpy::

    import nhtrack
    sim = nhtrack.Simulator.paper()
    traj = sim.run(t_end=10.0, dt=1e-3, log_every=1)
"""

from ._core import (
    PAPER_CENTERS,
    Controller,
    DivergenceError,
    Plant,
    PlantBatch,
    Reference,
    Scenario,
    Simulator,
    State,
    Trajectory,
    __version__,
    memory_budget,
    run_scenario,
    set_memory_budget,
)
import logging as _logging
from pathlib import Path as _Path

# The library logs what it decides on its own (a default it picks, a step it snaps, a figure it
# skips) to the "nhtrack" logger; silent unless the application configures logging.
_logging.getLogger(__name__).addHandler(_logging.NullHandler())

from . import results
from .animate import animate
from .batch import run_batch, sweep
from .measures import friction_needed, improvement_factor, metrics, settling_time, summary, tracking_error
from .results import Metrics, Summary
from .table import Table

SCENARIOS = _Path(__file__).with_name("scenarios")
"""The folder of the shipped scenario files: ``Scenario.from_toml(nhtrack.SCENARIOS / "feasible.toml")``."""
SWEEPS = _Path(__file__).with_name("sweeps")
"""The folder of the shipped sweep files (``python -m nhtrack sweep mass_inertia``)."""

__all__ = [
    "PAPER_CENTERS",
    "SCENARIOS",
    "SWEEPS",
    "Controller",
    "DivergenceError",
    "Metrics",
    "Plant",
    "PlantBatch",
    "Reference",
    "Scenario",
    "Simulator",
    "Table",
    "State",
    "Summary",
    "Trajectory",
    "__version__",
    "animate",
    "friction_needed",
    "improvement_factor",
    "memory_budget",
    "metrics",
    "results",
    "run_batch",
    "run_scenario",
    "set_memory_budget",
    "sweep",
    "settling_time",
    "summary",
    "tracking_error",
]
