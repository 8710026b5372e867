"""Numbers that summarise a run."""

from __future__ import annotations

import dataclasses
import logging
from typing import Any, Optional, Sequence

import numpy as np

from . import _core
from ._core import Scenario, Trajectory
from .results import FinalError, FrictionNeeded, Metrics, Summary

logger = logging.getLogger(__name__)


def _flat(a: Any) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).ravel()


def _trajectory(traj: Any) -> Trajectory:
    """``traj`` if it is a non-empty Trajectory, else a clear error naming it."""
    if not isinstance(traj, Trajectory):
        raise TypeError(f"traj must be an nhtrack.Trajectory (what run() returns), got {type(traj).__name__}")
    if len(traj) == 0:
        raise ValueError("traj: the trajectory is empty")
    return traj


def _run_scenario(traj: Trajectory, scenario: Any) -> Optional[Scenario]:
    """``scenario`` if it is None or the Scenario ``traj`` can have been run from."""
    if scenario is None:
        return None
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be the run's Scenario or None, got {type(scenario).__name__}")
    want = 4 if _is_car(scenario) else 3
    if np.shape(traj.q)[1] != want:
        raise ValueError(f"traj: q has {np.shape(traj.q)[1]} columns, but scenario's robot "
                         f"({scenario.get('robot.kind')}) has {want}: pass the scenario the "
                         "trajectory was run from")
    return scenario


def _rust_metrics(traj: Trajectory, thresholds: Sequence[float]) -> dict[str, Any]:
    return _core.metrics(
        _flat(traj.t),
        _flat(traj.q),
        _flat(traj.q_ref),
        _flat(traj.tau),
        _flat(traj.tau_applied),
        thresholds,
        dim=int(np.shape(traj.q)[1]),
    )


def tracking_error(traj: Trajectory) -> np.ndarray:
    """(N, n) q - q_d per record: x - q_d1 [m], y - q_d2 [m], theta - q_d3 [rad] (wrapped to
    (-pi, pi] where it is outside, as the metrics wrap it: a heading that winds against one
    reported in (-pi, pi] is no 2 pi error), and for the car phi - q_d4 [rad]."""
    traj = _trajectory(traj)
    e = np.asarray(traj.q) - np.asarray(traj.q_ref)
    heading = e[:, 2]
    outside = np.abs(heading) > np.pi
    if outside.any():
        e[outside, 2] = np.angle(np.exp(1j * heading[outside]))
    return e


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


def metrics(
    traj: Trajectory, thresholds: Sequence[float] = (0.1, 0.01), scenario: Optional[Scenario] = None
) -> Metrics:
    """IAE, ISE, ITAE, RMS, final and max of the position error sqrt(ex^2 + ey^2) [m] and of the
    heading error (wrapped to (-pi, pi]) [rad]; settling times of the tracking norm
    sqrt(position^2 + heading^2) to each threshold; peak commanded torque [N m]; control energy
    = integral of |tau_applied|^2 dt [N^2 m^2 s]; ``torque_variation``, the total variation
    of tau_applied over the records [N m] (chattering); ``last_third``: the RMS and max of the
    position and heading errors and the torque variation over the last third of the run; with
    the run's ``scenario``, also ``friction_needed`` (see :func:`friction_needed`; not for the
    car, whose tyres are not modelled). Computed in Rust; a :class:`nhtrack.results.Metrics`
    (``.to_dict()`` for the JSON form).
    """
    traj = _trajectory(traj)
    scenario = _run_scenario(traj, scenario)
    m = _rust_metrics(traj, thresholds)
    friction = None
    if scenario is not None:
        if _is_car(scenario):
            logger.debug("metrics: robot.kind = \"car\": no friction_needed (the car's tyres are not modelled)")
        else:
            friction = friction_needed(traj, scenario)
    return dataclasses.replace(Metrics.from_dict(m), friction_needed=friction)


def _is_car(scenario: Scenario) -> bool:
    return bool(scenario.get("robot.kind") == "car")


def improvement_factor(without: float, with_: float, without_diverged: bool = False,
                       with_diverged: bool = False) -> float:
    """How much precision an adaptation buys: the tail RMS position error of the law without it
    divided by the one with it (> 1: it helps, < 1: it hurts). A run that diverged is infinitely
    imprecise: the factor is 0 when only the adaptive run diverged, inf when only the other one
    did, nan when both did. The ablation and its tables compute every factor with this function.
    """
    for name, x in (("without", without), ("with_", with_)):
        if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
            raise TypeError(f"improvement_factor: {name} must be a real number, got {type(x).__name__}")
    for name, x in (("without_diverged", without_diverged), ("with_diverged", with_diverged)):
        if not isinstance(x, (bool, np.bool_)):
            raise TypeError(f"improvement_factor: {name} must be a bool, got {type(x).__name__}")
    if with_diverged or without_diverged:
        if with_diverged and without_diverged:
            return float("nan")
        return 0.0 if with_diverged else float("inf")
    if not (np.isfinite(without) and np.isfinite(with_)) or without < 0 or with_ < 0:
        raise ValueError(f"improvement_factor: the errors must be finite and >= 0, got {without!r}, {with_!r}")
    if with_ == 0.0:
        return float("inf") if without > 0.0 else 1.0
    return float(without / with_)


def friction_needed(traj: Trajectory, scenario: Scenario) -> FrictionNeeded:
    """The tyre friction coefficient each wheel needs for the run ``traj`` of ``scenario``'s robot:
    mu_i(t) = sqrt((tau_i / R)^2 + (m v1 v2 / 2)^2) / (m g / 2) (wheel i's longitudinal force
    tau_i / R and half the lateral force m v1 v2 over its normal load, the centre of mass on the
    axle). Returns a :class:`nhtrack.results.FrictionNeeded` (``.peak``: the max over the wheels;
    ``.wheels``: each wheel's peak and its time; wheel 1 is tau1's, the right one). A run is feasible on a floor of friction mu only if the peak
    is below mu; the paper's preset needs about 300."""
    traj = _trajectory(traj)
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be the run's Scenario, got {type(scenario).__name__}")
    _run_scenario(traj, scenario)
    if _is_car(scenario):
        raise ValueError("scenario: robot.kind = \"car\": the car's tyres are not modelled, so "
                         "the friction it needs is not computed")
    return FrictionNeeded.from_dict(_core.friction_needed(
        _flat(traj.t), _flat(traj.v), _flat(traj.tau_applied),
        float(scenario.get("robot.mass")), float(scenario.get("robot.wheel_radius")),
    ))


def traction_warning(m: dict[str, Any]) -> Optional[str]:
    """A warning when the run needs a tyre friction above 1 (no real floor gives that); ``m``
    is the JSON form of a Metrics or Summary (``to_dict()``)."""
    f = m.get("friction_needed")
    if f is None or f["peak"] <= 1.0:
        return None
    wheel = max(range(2), key=lambda i: f["wheels"][i]["peak"])
    at = f["wheels"][wheel]["time"]
    return (f"warning: this run needs a tyre friction coefficient of {f['peak']:.3g} "
            f"(wheel {wheel + 1} at t = {at:.3g} s); real tyres give about 1 or less, so a real "
            "robot would slip: lower robot.torque_limit or soften the planner "
            "(see scenarios/feasible.toml)")


def summary(
    traj: Trajectory, thresholds: Sequence[float] = (0.1, 0.01), scenario: Optional[Scenario] = None
) -> Summary:
    """Final errors, settling times of ||q - q_d||, peak torques, largest RBF activation (the
    numbers `reproduce` reports; the heading error wrapped as in :func:`tracking_error`), as a
    :class:`nhtrack.results.Summary` (``.to_dict()`` for the JSON form)."""
    traj = _trajectory(traj)
    scenario = _run_scenario(traj, scenario)
    # the settling times are the metrics' (Rust's, of the same norm), thresholds checked there
    settling = Metrics.from_dict(_rust_metrics(traj, thresholds)).settling_time
    e = tracking_error(traj)
    # ||(x, y, theta) - q_d||: the same norm for both robots (the car's phi is reported apart)
    norm = np.linalg.norm(e[:, :3], axis=1)
    tau = np.asarray(traj.tau)
    w = np.asarray(traj.weights)
    return Summary(
        t_end=float(traj.t[-1]),
        records=len(traj),
        final_error=FinalError(
            x=float(e[-1, 0]), y=float(e[-1, 1]), theta=float(e[-1, 2]), norm=float(norm[-1]),
            phi=float(e[-1, 3]) if e.shape[1] > 3 else None,
        ),
        settling_time=settling,
        max_abs_tau=float(np.abs(tau).max()),
        max_abs_tau_per_wheel=tuple(float(x) for x in np.abs(tau).max(axis=0)),
        max_rbf_activation=float(np.max(traj.psi_max)),
        max_abs_weight=float(np.abs(w).max()) if w.size else 0.0,
        final_weight_norm=float(np.linalg.norm(w[-1])) if w.size else 0.0,
        friction_needed=friction_needed(traj, scenario) if scenario is not None and not _is_car(scenario) else None,
    )
