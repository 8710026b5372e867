"""Type stubs for the compiled module nhtrack._core."""

from typing import Any, Optional, Sequence

import numpy as np
import numpy.typing as npt

__version__: str
PAPER_CENTERS: list[float]

class DivergenceError(RuntimeError):
    """The closed loop produced a non-finite state or one beyond the divergence bound."""

class Trajectory:
    """A recorded run; one row per record."""

    @property
    def t(self) -> npt.NDArray[np.float64]:
        """(N,) time [s]"""
    @property
    def q(self) -> npt.NDArray[np.float64]:
        """(N, 3) x, y, theta"""
    @property
    def q_ref(self) -> npt.NDArray[np.float64]:
        """(N, 3) the reference q_d"""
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
        """(N, 2) torque applied over the step starting at each record (RK4 stage mean)"""
    @property
    def weights(self) -> npt.NDArray[np.float64]:
        """(N, l, 2) RBF weights W"""
    @property
    def psi_max(self) -> npt.NDArray[np.float64]:
        """(N,) largest RBF activation at each record"""
    def __len__(self) -> int: ...

class State:
    """q (3,), v (2,), weights (l, 2)."""

    @property
    def q(self) -> npt.NDArray[np.float64]: ...
    @property
    def v(self) -> npt.NDArray[np.float64]: ...
    @property
    def weights(self) -> npt.NDArray[np.float64]: ...

class Simulator:
    """The paper's closed loop (Section 4); every number overridable by keyword."""

    def __init__(
        self,
        *,
        mass: float = 0.5,
        inertia: float = 0.5,
        wheel_radius: float = 0.1,
        half_axle: float = 1.0,
        radius: float = 2.0,
        rate: float = 1.0,
        q1: float = 10.0,
        q2: Sequence[float] = (10.0, 10.0),
        r1: float = 0.01,
        r2: float = 0.01,
        k1: float = 10.0,
        k2: float = 10.0,
        gamma: float = 10.0,
        leakage: float = 0.0,
        boundary_layer: Optional[float] = None,
        centers: Sequence[float] = ...,
        width: float = 1.0,
        input_map: str = "paper",
        q0: Sequence[float] = (3.0, 0.0, 0.5),
        v0: Sequence[float] = (0.0, 0.0),
        integrator: str = "rk4",
        disturbance_amplitude: Sequence[float] = (0.0, 0.0),
        disturbance_frequency: Sequence[float] = (0.0, 0.0),
        disturbance_phase: Sequence[float] = (0.0, 0.0),
    ) -> None: ...
    @staticmethod
    def paper() -> "Simulator": ...
    def run(self, t_end: float, dt: float = 1e-3, log_every: int = 1) -> Trajectory: ...
    def step(self, dt: float = 1e-3) -> None: ...
    def reset(self) -> None: ...
    @property
    def time(self) -> float: ...
    @property
    def state(self) -> State: ...
    @property
    def nodes(self) -> int: ...
    def set_state(
        self,
        q: Sequence[float],
        v: Sequence[float],
        weights: Optional[Sequence[Sequence[float]]] = None,
        time: Optional[float] = None,
    ) -> None: ...
    def evaluate(self) -> dict[str, Any]: ...
    @property
    def config(self) -> dict[str, Any]: ...
