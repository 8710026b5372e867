"""Type stubs for the compiled module nhtrack._core."""

import os
from typing import Any, Callable, ClassVar, Optional, Sequence, TypedDict, Union, final

from typing_extensions import Unpack

import numpy as np
import numpy.typing as npt

from .results import ControlStep, Evaluation

__all__ = [
    "__version__",
    "PAPER_CENTERS",
    "DivergenceError",
    "Simulator",
    "Scenario",
    "metrics",
    "friction_needed",
    "set_memory_budget",
    "memory_budget",
    "run_scenario",
    "run_batch",
    "_restore_simulator",
    "Trajectory",
    "State",
    "Plant",
    "PlantBatch",
    "Controller",
    "Reference",
    "_restore_plant",
    "_restore_plant_batch",
    "tracking_observation",
    "_restore_controller",
    "_restore_trajectory",
    "_restore_state",
]

__version__: str
PAPER_CENTERS: list[float]

class DivergenceError(RuntimeError):
    """The closed loop produced a non-finite state or one beyond the divergence bound."""

    time: float
    step: int
    last_state: npt.NDArray[np.float64]
    """[q, v, W]: the last finite state (n + 2 numbers, then the weights row by row)."""
    trajectory: Optional["Trajectory"]

@final
class Trajectory:
    """A recorded run; one row per record (n = 3 entries of q for the unicycle, 4 for the car:
    x, y, theta, phi)."""

    def plot(self) -> Any:
        """One matplotlib ``Figure`` of the run: errors, torques, the x-y path, the weights."""
    @property
    def t(self) -> npt.NDArray[np.float64]:
        """(N,) time [s]"""
    @property
    def q(self) -> npt.NDArray[np.float64]:
        """(N, n) x, y, theta (and the car's phi)"""
    @property
    def q_ref(self) -> npt.NDArray[np.float64]:
        """(N, n) the reference q_d"""
    @property
    def v(self) -> npt.NDArray[np.float64]:
        """(N, 2) v1, v2"""
    @property
    def u(self) -> npt.NDArray[np.float64]:
        """(N, 2) chained inputs u = T2^-1 v"""
    @property
    def u_star(self) -> npt.NDArray[np.float64]:
        """(N, 2) planner output u*"""
    @property
    def tau(self) -> npt.NDArray[np.float64]:
        """(N, 2) wheel torques [N m]"""
    @property
    def tau_applied(self) -> npt.NDArray[np.float64]:
        """(N, 2) torque the wheels applied over the step starting at each record (RK4 stage
        mean, after the robot's torque limit); at the last record, where no step follows, the
        torque applied at that state (``tau`` clipped to the limit)"""
    @property
    def weights(self) -> npt.NDArray[np.float64]:
        """(N, l, 2) adaptive weights: the network's W; for ``kind = "regressor"`` the estimate
        [[m, I], [d1, d2]], for ``"integral"`` the integral [[z1, z2]] of u_e; (N, 0, 2) without"""
    @property
    def psi_max(self) -> npt.NDArray[np.float64]:
        """(N,) largest RBF activation at each record"""
    def __len__(self) -> int: ...

@final
class State:
    """q (n,: 3 for the unicycle, 4 for the car), v (2,), weights (l, 2)."""

    @property
    def q(self) -> npt.NDArray[np.float64]: ...
    @property
    def v(self) -> npt.NDArray[np.float64]: ...
    @property
    def weights(self) -> npt.NDArray[np.float64]: ...

@final
class Scenario:
    """Everything a run needs; the TOML schema of the README. ``Scenario()`` is the paper."""

    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __new__(cls) -> Scenario: ...
    @staticmethod
    def paper() -> "Scenario": ...
    @staticmethod
    def car() -> "Scenario":
        """The car-like robot's defaults: the shipped ``car_lane_change``."""
    @staticmethod
    def from_toml(path: Union[str, "os.PathLike[str]"]) -> "Scenario":
        """Read a TOML file, or the shipped scenario of that name (``"car_circle"``)."""
    @staticmethod
    def from_toml_str(text: str) -> "Scenario": ...
    @staticmethod
    def from_dict(d: dict[str, Any]) -> "Scenario":
        """From a nested dict with the TOML layout (``to_dict()``'s)."""
    def to_toml(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    def with_values(self, values: dict[str, Any]) -> "Scenario":
        """A copy with the dotted keys set ({"robot.mass": 2.0, ...}). A new ``reference.kind`` or
        ``planner.kind`` starts its section afresh (the other keys given are the new kind's; the
        planner keeps its chart and frame); a new ``controller.kind`` keeps the gains and drops
        ``ki`` and ``model``, a new ``controller.switching`` drops ``boundary``, a new
        ``simulation.integrator`` drops ``rtol`` and ``atol``, unless the call sets them. A whole
        table for a section is merged into it key by key."""
    def get(self, key: str) -> Any: ...
    def validate(self) -> None: ...
    def __eq__(self, other: object, /) -> bool: ...

class _Overrides(TypedDict, total=False):
    """Keyword overrides of single scenario numbers (None leaves the scenario's value)."""

    mass: Optional[float]
    inertia: Optional[float]
    wheel_radius: Optional[float]
    half_axle: Optional[float]
    wheelbase: Optional[float]
    steering_inertia: Optional[float]
    radius: Optional[float]
    rate: Optional[float]
    q1: Optional[float]
    q2: Optional[Sequence[float]]
    r1: Optional[float]
    r2: Optional[float]
    k1: Union[float, Sequence[float], None]
    k2: Union[float, Sequence[float], None]
    ki: Optional[float]
    gamma: Optional[float]
    leakage: Optional[float]
    boundary: Optional[float]
    centers: Optional[Sequence[float]]
    width: Optional[float]
    input_map: Optional[str]
    q0: Optional[Sequence[float]]
    v0: Optional[Sequence[float]]
    integrator: Optional[str]
    disturbance_amplitude: Optional[Sequence[float]]
    disturbance_frequency: Optional[Sequence[float]]
    disturbance_phase: Optional[Sequence[float]]

_ScenarioArg = Union["Scenario", str, os.PathLike[str], None]

@final
class Simulator:
    """The closed loop of a scenario (default: the paper's Section 4; a Scenario or the path of
    a TOML file); keyword arguments override single numbers of it. A car scenario
    (``robot.kind = "car"``) gives the car's loop: q has 4 entries [x, y, theta, phi]."""

    def __new__(cls, scenario: _ScenarioArg = None, **overrides: Unpack[_Overrides]) -> Simulator: ...
    @staticmethod
    def paper() -> "Simulator": ...
    @staticmethod
    def car() -> "Simulator":
        """The car-like robot's default loop (``Scenario.car()``)."""
    def run(
        self, t_end: Optional[float] = None, dt: Optional[float] = None, log_every: Optional[int] = None
    ) -> Trajectory: ...
    def step(self, dt: Optional[float] = None) -> None: ...
    def reset(self) -> None: ...
    @property
    def time(self) -> float: ...
    @property
    def state(self) -> State: ...
    @property
    def nodes(self) -> int: ...
    @property
    def scenario(self) -> Scenario: ...
    def set_state(
        self,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        weights: Optional[npt.ArrayLike] = None,
        time: Optional[float] = None,
    ) -> None:
        """Overwrite the state: q (n,: 3, the car's 4), v (2,), and optionally the weights
        (l, 2) and the time [s]."""
    def evaluate(self) -> Evaluation:
        """The control law at the current state, without stepping."""

def run_scenario(scenario: Scenario) -> Trajectory:
    """Run a scenario as its [simulation] section says (continuous or sampled-data)."""

def run_batch(
    scenarios: Sequence[Scenario],
    threads: Optional[int],
    keep: str,
    stride: Optional[int] = None,
    thresholds: Optional[Sequence[float]] = None,
    progress: Optional[Callable[[int, int], object]] = None,
    lanes: Union[str, int, None] = None,
) -> dict[str, Any]:
    """Run many scenarios on all cores (use ``nhtrack.run_batch``)."""

def tracking_observation(
    q: npt.ArrayLike, v: npt.ArrayLike, qd: npt.ArrayLike, vd: npt.ArrayLike
) -> tuple[npt.NDArray[np.float64], float]:
    """One robot's tracking observation [e_long, e_lat, e_theta, (e_phi), v1, v2, v1d, v2d]
    of its measured (q, v) against the reference's (qd, vd), and the position error [m]."""

def metrics(
    t: npt.NDArray[np.float64],
    q: npt.NDArray[np.float64],
    q_ref: npt.NDArray[np.float64],
    tau: npt.NDArray[np.float64],
    tau_applied: npt.NDArray[np.float64],
    thresholds: Sequence[float],
    dim: int = 3,
) -> dict[str, Any]:
    """Metrics of flattened trajectory columns, q and q_ref of ``dim`` columns (use
    ``nhtrack.metrics(traj)``)."""

_Vec = npt.ArrayLike

@final
class Plant:
    """The true robot of a scenario on its own (default: the paper's), stepped under held
    torques. Keyword arguments override single numbers, as for ``Simulator``. A car scenario
    gives the car: q (4,) = [x, y, theta, phi], v = [speed, steering rate], tau = [drive,
    steering]."""

    def __new__(cls, scenario: _ScenarioArg = None, **overrides: Unpack[_Overrides]) -> Plant: ...
    def step(self, tau: _Vec, dt: float, substeps: Optional[int] = None) -> None:
        """Hold ``tau`` (2,) [N m] (after the torque limit) for ``dt`` [s]: one step of the
        scenario's integrator (or ``substeps`` equal ones)."""
    @property
    def state(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The true (q (3,), the car's (4,), v (2,))."""
    @property
    def time(self) -> float: ...
    @property
    def held_torque(self) -> npt.NDArray[np.float64]:
        """(2,) the torque held over the last step, after the limit."""
    @property
    def torque_limit(self) -> Optional[float]: ...
    @property
    def scenario(self) -> Scenario: ...
    def set_state(self, q: _Vec, v: _Vec, time: Optional[float] = None) -> None: ...
    def reset(self) -> None: ...
    def measure(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """What the sensors report now: (q (3,), the car's (4,), v (2,))."""
    def derivative(
        self, q: _Vec, v: _Vec, tau: _Vec, t: Optional[float] = None
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(q', v') under the command ``tau`` (the torque limit applied)."""
    def applied_torque(self, tau: _Vec) -> npt.NDArray[np.float64]:
        """(2,) the command clipped to the torque limit."""

@final
class PlantBatch:
    """``num_envs`` copies of a scenario's robot (default: the paper's), each with its own noise
    seed (``seeds``, default the scenario's seed plus i), state and clock, stepped together in
    one call (the engine of ``nhtrack.gym.TrackingVectorEnv``). Copy i is stepped exactly as a
    ``Plant`` of the scenario with ``simulation.seed = seeds[i]``, bit for bit."""

    def __new__(
        cls,
        scenario: _ScenarioArg = None,
        num_envs: Optional[int] = None,
        seeds: Optional[npt.ArrayLike] = None,
        **overrides: Unpack[_Overrides],
    ) -> PlantBatch: ...
    @property
    def seeds(self) -> npt.NDArray[np.uint64]:
        """(num_envs,) each robot's noise seed."""
    @property
    def num_envs(self) -> int: ...
    @property
    def observation_size(self) -> int:
        """7 for the unicycle, 8 for the car."""
    @property
    def scenario(self) -> Scenario: ...
    def step(
        self,
        tau: npt.ArrayLike,
        dt: float,
        substeps: Optional[int] = None,
        active: Optional[npt.ArrayLike] = None,
        lanes: Union[str, int, None] = None,
    ) -> None:
        """Hold row i of ``tau`` (num_envs, 2) on robot i for ``dt`` [s] (only where ``active``);
        a robot that diverges is flagged in ``diverged`` and the others go on (the rows of the
        others are not read). ``lanes`` ("auto" or None, "off", 1, 4, 8): RK4 unicycles per
        instruction; the same numbers for each."""
    def observe(self, out: npt.NDArray[np.float64], times: npt.NDArray[np.float64]) -> None:
        """Write each robot's tracking observation into the rows of ``out`` (num_envs,
        observation_size) and its time into ``times`` (num_envs,)."""
    def reset_env(
        self, i: int, seed: int, q: Optional[npt.ArrayLike] = None, v: Optional[npt.ArrayLike] = None
    ) -> None:
        """Start robot ``i`` over with noise seed ``seed`` in (q, v) at time 0."""
    def set_task(
        self,
        torque_limit: float,
        period: float,
        substeps: int,
        weights: npt.ArrayLike,
        max_error: float,
        steps_per_episode: int,
    ) -> None:
        """Set the tracking task ``step_task`` runs and allocate the arrays it writes into."""
    def outputs(self) -> dict[str, npt.NDArray[Any]]:
        """The arrays ``step_task`` writes into (the same objects every step): obs, reward,
        terminated, truncated, time, position_error, diverged, q, steps."""
    def step_task(
        self, actions: npt.ArrayLike, fresh: npt.ArrayLike, lanes: Union[str, int, None] = None
    ) -> bool:
        """One step of the task on every robot (not stepped where ``fresh``), results into
        ``outputs()``; ``lanes`` as for ``step``. Returns whether some robot is now terminated
        or truncated."""
    def results(self, copy_obs: bool) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64],
                                               npt.NDArray[np.bool_], npt.NDArray[np.bool_], dict[str, Any]]:
        """New copies of the task's outputs as a vector env returns them: (obs, reward,
        terminated, truncated, info with time, q, position_error, diverged and their masks);
        obs is the batch's own array unless ``copy_obs``."""
    def observe_restarted(self, which: npt.ArrayLike) -> None:
        """Write the rows of ``outputs()`` of the robots where ``which`` as a fresh robot's
        (first observation, step count 0); their scores and the other rows stay."""
    @property
    def diverged(self) -> npt.NDArray[np.bool_]: ...
    def states(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The true (q (num_envs, n), v (num_envs, 2))."""

@final
class Controller:
    """The sampled-data controller of a scenario (default: the paper's), as on a robot.
    Keyword arguments override single numbers, as for ``Simulator``."""

    def __new__(cls, scenario: _ScenarioArg = None, **overrides: Unpack[_Overrides]) -> Controller: ...
    def update(self, t: float, q: _Vec, v: _Vec) -> npt.NDArray[np.float64]:
        """The torque (2,) [N m] to hold until the next update, for the measurement (q (n,: 3, the
        car's 4), v (2,)) at time ``t``; the weights first advance over the time since the
        previous update."""
    def reset(self) -> None: ...
    @property
    def weights(self) -> npt.NDArray[np.float64]:
        """(l, 2) the weights the last update used."""
    def set_weights(self, weights: npt.ArrayLike) -> None: ...
    @property
    def time(self) -> Optional[float]:
        """Time of the last update, None before the first."""
    @property
    def nodes(self) -> int: ...
    @property
    def torque_limit(self) -> Optional[float]: ...
    @property
    def scenario(self) -> Scenario: ...
    @property
    def last(self) -> Optional[ControlStep]:
        """Every signal of the last update (t, q, v, q_ref, x, x_dot, u, u_star, u_star_dot,
        x_e, u_e, p_xe, cross, psi, psi_max, tau_law, tau, weight_rate), None before the first."""

@final
class Reference:
    """The reference of a scenario (default: the paper's circle). Keyword arguments override
    single numbers, as for ``Simulator``."""

    def __new__(cls, scenario: _ScenarioArg = None, **overrides: Unpack[_Overrides]) -> Reference: ...
    def sample(
        self, t: float
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(q_d (3,), the car's (4,), v_d (2,), v_d' (2,)) at time ``t``."""
    def poses(self, t: _Vec) -> npt.NDArray[np.float64]:
        """(N, 3) q_d at each time of ``t`` (the car's (N, 4))."""
    @property
    def horizon(self) -> float: ...
    @property
    def scenario(self) -> Scenario: ...

def friction_needed(
    t: npt.NDArray[np.float64],
    v: npt.NDArray[np.float64],
    tau_applied: npt.NDArray[np.float64],
    mass: float,
    wheel_radius: float,
) -> dict[str, Any]:
    """The tyre friction each wheel needs (flat columns; see ``nhtrack.friction_needed``)."""

def set_memory_budget(bytes: Optional[int] = None) -> None:
    """Set the memory budget [bytes] runs and batches are checked against (None: the default,
    half the available memory)."""

def memory_budget() -> int:
    """The memory budget [bytes]."""

# Pickle support: what ``__reduce__`` of each class returns to rebuild it (not an API).
def _restore_simulator(
    scenario: Scenario, time: float, state: Sequence[float], projection: Optional[float] = None
) -> Simulator: ...
def _restore_plant_batch(scenario: Scenario, state: tuple[Any, ...]) -> PlantBatch: ...
def _restore_plant(
    scenario: Scenario, state: Sequence[float], time: float, held_torque: Sequence[float]
) -> Plant: ...
def _restore_controller(
    scenario: Scenario,
    weights: Sequence[float],
    weight_rate: Sequence[float],
    time: Optional[float],
    heading: Optional[float],
    projection: Optional[float] = None,
) -> Controller: ...
def _restore_trajectory(fields: Sequence[Any]) -> Trajectory: ...
def _restore_state(q: Any, v: Any, weights: Any) -> State: ...
