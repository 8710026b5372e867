"""Numbers that summarise a run."""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from ._core import Trajectory


def tracking_error(traj: Trajectory) -> np.ndarray:
    """(N, 3) q - q_d per record: x - q_d1 [m], y - q_d2 [m], theta - q_d3 [rad]."""
    return np.asarray(traj.q) - np.asarray(traj.q_ref)


def settling_time(t: np.ndarray, err: np.ndarray, threshold: float) -> Optional[float]:
    """First recorded time from which ``err`` stays below ``threshold`` to the end of the run.

    0.0 if it is below from the start, None if it is not below at the last record.
    """
    above = np.flatnonzero(np.asarray(err) >= threshold)
    if above.size == 0:
        return 0.0
    last = int(above[-1])
    if last + 1 >= len(t):
        return None
    return float(t[last + 1])


def summary(traj: Trajectory, thresholds: tuple[float, ...] = (0.1, 0.01)) -> dict[str, Any]:
    """Final errors, settling times of ||q - q_d||, peak torques, largest RBF activation."""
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
        "max_abs_weight": float(np.abs(w).max()),
        "final_weight_norm": float(np.linalg.norm(w[-1])),
    }
