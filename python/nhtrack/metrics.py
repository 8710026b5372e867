"""Numbers that summarise a run."""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np

from . import _core
from ._core import Trajectory


def _flat(a: Any) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).ravel()


def tracking_error(traj: Trajectory) -> np.ndarray:
    """(N, 3) q - q_d per record: x - q_d1 [m], y - q_d2 [m], theta - q_d3 [rad] (unwrapped)."""
    return np.asarray(traj.q) - np.asarray(traj.q_ref)


def settling_time(t: np.ndarray, err: np.ndarray, threshold: float) -> Optional[float]:
    """First recorded time from which ``err`` stays below ``threshold`` to the end of the run.

    The first time if it is below from the start, None if it is not below at the last record.
    """
    above = np.flatnonzero(~(np.asarray(err) < threshold))
    if above.size == 0:
        return float(t[0])
    last = int(above[-1])
    if last + 1 >= len(t):
        return None
    return float(t[last + 1])


def metrics(traj: Trajectory, thresholds: Sequence[float] = (0.1, 0.01)) -> dict[str, Any]:
    """IAE, ISE, ITAE, RMS, final and max of the position error sqrt(ex^2 + ey^2) [m] and of the
    heading error (wrapped to (-pi, pi]) [rad]; settling times of the tracking norm
    sqrt(position^2 + heading^2) to each threshold; peak commanded torque [N m]; control energy
    = integral of |tau_applied|^2 dt [N^2 m^2 s]. Computed in Rust (``nhtrack._core.metrics``).
    """
    if len(traj) == 0:
        raise ValueError("traj: the trajectory is empty")
    return _core.metrics(
        _flat(traj.t),
        _flat(traj.q),
        _flat(traj.q_ref),
        _flat(traj.tau),
        _flat(traj.tau_applied),
        [float(x) for x in thresholds],
    )


def summary(traj: Trajectory, thresholds: tuple[float, ...] = (0.1, 0.01)) -> dict[str, Any]:
    """Final errors, settling times of ||q - q_d||, peak torques, largest RBF activation (the
    numbers `reproduce` reports; the heading error here is not wrapped, as in Figure 1)."""
    if len(traj) == 0:
        raise ValueError("traj: the trajectory is empty")
    e = tracking_error(traj)
    norm = np.linalg.norm(e, axis=1)
    tau = np.asarray(traj.tau)
    w = np.asarray(traj.weights)
    return {
        "t_end": float(traj.t[-1]),
        "records": len(traj),
        "final_error": {
            "x": float(e[-1, 0]),
            "y": float(e[-1, 1]),
            "theta": float(e[-1, 2]),
            "norm": float(norm[-1]),
        },
        "settling_time": {str(thr): settling_time(traj.t, norm, thr) for thr in thresholds},
        "max_abs_tau": float(np.abs(tau).max()),
        "max_abs_tau_per_wheel": [float(x) for x in np.abs(tau).max(axis=0)],
        "max_rbf_activation": float(np.max(traj.psi_max)),
        "max_abs_weight": float(np.abs(w).max()) if w.size else 0.0,
        "final_weight_norm": float(np.linalg.norm(w[-1])) if w.size else 0.0,
    }
