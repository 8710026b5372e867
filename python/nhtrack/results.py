"""Typed results: what ``metrics``, ``summary``, ``friction_needed``, ``Simulator.evaluate`` and
``Controller.last`` return.

Each is a frozen dataclass (fields with types and units) with ``to_dict()``. ``Metrics``,
``Summary`` and ``FrictionNeeded`` compare by value and their ``to_dict()`` is the plain,
JSON-ready form (the ``"metrics"`` and ``"summary"`` entries of the CLI's ``metrics.json``, and
``summary.json``), read back by ``from_dict``. A settling time is keyed by its threshold
(``m.settling_time[0.01]``, a read-only mapping); in the dict form by the threshold's text
(``"0.01"``), as JSON needs. ``Evaluation`` and ``ControlStep`` hold read-only numpy arrays,
compare by identity (each ``evaluate()`` or ``Controller.last`` is a new object), and their
``to_dict()`` holds the arrays (``{k: v.tolist() ...}`` for JSON).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping, Optional

import numpy as np
import numpy.typing as npt

__all__ = [
    "Thresholds",
    "ControlStep",
    "ErrorStats",
    "Evaluation",
    "FinalError",
    "FrictionNeeded",
    "LastThird",
    "Metrics",
    "Summary",
    "WheelFriction",
]

_Array = npt.NDArray[np.float64]


def _settling_dict(settling: Mapping[float, Optional[float]]) -> dict[str, Optional[float]]:
    return {_threshold_text(k): v for k, v in settling.items()}


def _threshold_text(threshold: float) -> str:
    # the text Rust writes (shortest round trip, positional): 0.1 -> "0.1", 1.0 -> "1", 1e-5 -> "0.00001"
    return np.format_float_positional(float(threshold), trim="-")


def _settling_from(d: Any, path: str) -> Mapping[float, Optional[float]]:
    d = _mapping(d, path)
    out: dict[float, Optional[float]] = {}
    for k, v in d.items():
        try:
            key = float(k)
        except (TypeError, ValueError):
            raise ValueError(f"{path}: a key is a threshold, got {k!r}") from None
        out[key] = None if v is None else _number(v, f"{path}.{k}")
    return Thresholds(out)


class Thresholds(dict[float, Optional[float]]):
    """A settling-time table: threshold -> time [s] (None: never settled), read-only and
    hashable (so the results that hold one are too)."""

    def _refuse(self, *args: Any, **kwargs: Any) -> Any:
        raise TypeError("settling times are read-only")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = __ior__ = _refuse

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(frozenset(self.items()))

    def __reduce__(self) -> tuple[Any, ...]:
        return (Thresholds, (dict(self),))


def _mapping(d: Any, path: str) -> Mapping[str, Any]:
    if not isinstance(d, Mapping):
        raise TypeError(f"{path or 'd'} must be a mapping (the to_dict() form), got {type(d).__name__}")
    return d


def _number(v: Any, path: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise TypeError(f"{path} must be a number, got {type(v).__name__}")
    return float(v)


def _numbers(d: Any, path: str, names: tuple[str, ...]) -> dict[str, float]:
    """The entries ``names`` of the mapping ``d`` as floats; a missing, extra or non-numeric
    entry is an error naming its path."""
    d = _mapping(d, path)
    _keys(d, names, path=path)
    return {n: _number(d[n], f"{path}.{n}" if path else n) for n in names}


def _fields(cls: Any) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


@dataclass(frozen=True)
class ErrorStats:
    """Integrals and extremes of one error signal e(t) over a run (units of e, s)."""

    iae: float
    """integral of |e| dt"""
    ise: float
    """integral of e^2 dt"""
    itae: float
    """integral of t |e| dt"""
    rms: float
    """sqrt(ise / duration)"""
    final: float
    """|e| at the last record"""
    max: float
    """max of |e| over the records"""

    def to_dict(self) -> dict[str, float]:
        """The fields as a plain dict."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class LastThird:
    """The errors and the chattering over the last third of a run (the tail, where a converged
    law's precision shows)."""

    position_rms: float
    """[m]"""
    position_max: float
    """[m]"""
    heading_rms: float
    """[rad]"""
    heading_max: float
    """[rad]"""
    torque_variation: float
    """total variation of the applied torque over the tail's records [N m]"""

    def to_dict(self) -> dict[str, float]:
        """The fields as a plain dict."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class WheelFriction:
    """The friction one wheel needs: its peak and when."""

    peak: float
    time: float
    """[s]"""


@dataclass(frozen=True)
class FrictionNeeded:
    """The tyre friction coefficient each wheel needs over a run (wheel 1 is tau1's, the right
    one); a run is feasible on a floor of friction mu only if ``peak`` is below mu."""

    wheels: tuple[WheelFriction, ...]

    @property
    def peak(self) -> float:
        """The largest over the wheels."""
        return max(w.peak for w in self.wheels)

    def to_dict(self) -> dict[str, Any]:
        """``{"peak": ..., "wheels": [{"peak", "time"}, ...]}``."""
        return {"peak": self.peak, "wheels": [dataclasses.asdict(w) for w in self.wheels]}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], path: str = "friction_needed") -> "FrictionNeeded":
        """Read the ``to_dict()`` form back (``peak`` is recomputed from the wheels)."""
        wheels = _mapping(d, path).get("wheels")
        if not isinstance(wheels, (list, tuple)) or not wheels:
            raise ValueError(f"{path}.wheels: a list of {{peak, time}} per wheel, got {wheels!r}")
        return cls(tuple(WheelFriction(**_numbers(w, f"{path}.wheels[{i}]", ("peak", "time")))
                         for i, w in enumerate(wheels)))


@dataclass(frozen=True)
class Metrics:
    """What :func:`nhtrack.metrics` computes of a run (in Rust): position error sqrt(ex^2 +
    ey^2) [m] and heading error (wrapped to (-pi, pi]) [rad] statistics, settling times of the
    tracking norm, peak commanded torque [N m], control energy [N^2 m^2 s], chattering."""

    duration: float
    """[s]"""
    position: ErrorStats
    heading: ErrorStats
    settling_time: Mapping[float, Optional[float]]
    """threshold -> first time from which the norm stays below it [s], None if it never does
    (a read-only :class:`Thresholds`)"""
    last_third: LastThird
    peak_torque: float
    """max |tau| commanded [N m]"""
    control_energy: float
    """integral of |tau_applied|^2 dt [N^2 m^2 s]"""
    torque_variation: float
    """total variation of tau_applied over the records [N m]"""
    friction_needed: Optional[FrictionNeeded] = None
    """with the run's scenario (not for the car)"""

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready form (``from_dict`` reads it back)."""
        d: dict[str, Any] = {
            "duration": self.duration,
            "position": self.position.to_dict(),
            "heading": self.heading.to_dict(),
            "settling_time": _settling_dict(self.settling_time),
            "last_third": self.last_third.to_dict(),
            "peak_torque": self.peak_torque,
            "control_energy": self.control_energy,
            "torque_variation": self.torque_variation,
        }
        if self.friction_needed is not None:
            d["friction_needed"] = self.friction_needed.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Metrics":
        """Read the ``to_dict()`` form back (the ``"metrics"`` entry of ``metrics.json``); a
        missing, unknown or non-numeric entry is a ValueError or TypeError naming its path."""
        d = _mapping(d, "")
        top = ("duration", "position", "heading", "settling_time", "last_third", "peak_torque",
               "control_energy", "torque_variation")
        _keys(d, top, ("friction_needed",))
        f = d.get("friction_needed")
        scalars = {k: _number(d[k], k) for k in ("duration", "peak_torque", "control_energy",
                                                    "torque_variation")}
        return cls(
            position=ErrorStats(**_numbers(d["position"], "position", _fields(ErrorStats))),
            heading=ErrorStats(**_numbers(d["heading"], "heading", _fields(ErrorStats))),
            settling_time=_settling_from(d["settling_time"], "settling_time"),
            last_third=LastThird(**_numbers(d["last_third"], "last_third", _fields(LastThird))),
            friction_needed=None if f is None else FrictionNeeded.from_dict(f),
            **scalars,
        )


def _keys(d: Mapping[str, Any], required: tuple[str, ...], optional: tuple[str, ...] = (),
          ignored: tuple[str, ...] = (), path: str = "") -> None:
    """A missing required entry or an unknown one is a ValueError naming ``path``."""
    missing = [k for k in required if k not in d]
    extra = [k for k in d if k not in required + optional + ignored]
    if missing or extra:
        raise ValueError((f"{path}: " if path else "") + "; ".join(
            ([f"missing {missing}"] if missing else []) + ([f"unknown {extra}"] if extra else [])))


@dataclass(frozen=True)
class FinalError:
    """q - q_d at the last record: x, y [m], theta (wrapped) [rad], the car's phi [rad], and
    the norm of (x, y, theta)."""

    x: float
    y: float
    theta: float
    norm: float
    phi: Optional[float] = None

    def to_dict(self) -> dict[str, float]:
        """The fields as a plain dict (``phi`` only for the car)."""
        d = {"x": self.x, "y": self.y, "theta": self.theta}
        if self.phi is not None:
            d["phi"] = self.phi
        d["norm"] = self.norm
        return d


@dataclass(frozen=True)
class Summary:
    """The numbers ``reproduce`` reports of a run (see :func:`nhtrack.summary`)."""

    t_end: float
    """[s]"""
    records: int
    final_error: FinalError
    settling_time: Mapping[float, Optional[float]]
    """threshold -> first time from which ||q - q_d|| stays below it [s], None if never"""
    max_abs_tau: float
    """[N m]"""
    max_abs_tau_per_wheel: tuple[float, ...]
    """[N m]"""
    max_rbf_activation: float
    max_abs_weight: float
    final_weight_norm: float
    friction_needed: Optional[FrictionNeeded] = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready form (``from_dict`` reads it back)."""
        d: dict[str, Any] = {
            "t_end": self.t_end,
            "records": self.records,
            "final_error": self.final_error.to_dict(),
            "settling_time": _settling_dict(self.settling_time),
            "max_abs_tau": self.max_abs_tau,
            "max_abs_tau_per_wheel": list(self.max_abs_tau_per_wheel),
            "max_rbf_activation": self.max_rbf_activation,
            "max_abs_weight": self.max_abs_weight,
            "final_weight_norm": self.final_weight_norm,
        }
        if self.friction_needed is not None:
            d["friction_needed"] = self.friction_needed.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Summary":
        """Read the ``to_dict()`` form back (``summary.json``, or the ``"summary"`` entry of
        ``metrics.json``; the extra entries ``reproduce`` writes are ignored); a missing,
        unknown or non-numeric entry is a ValueError or TypeError naming its path."""
        d = _mapping(d, "")
        top = ("t_end", "records", "final_error", "settling_time", "max_abs_tau",
               "max_abs_tau_per_wheel", "max_rbf_activation", "max_abs_weight", "final_weight_norm")
        _keys(d, top, ("friction_needed",), ("dt", "integrator", "wall_time_s", "scenario", "files"))
        f = d.get("friction_needed")
        fe = _mapping(d["final_error"], "final_error")
        names = ("x", "y", "theta", "norm") + (("phi",) if "phi" in fe else ())
        per_wheel = d["max_abs_tau_per_wheel"]
        if not isinstance(per_wheel, (list, tuple)):
            raise TypeError(f"max_abs_tau_per_wheel must be a list, got {type(per_wheel).__name__}")
        records = d["records"]
        if isinstance(records, bool) or not isinstance(records, int):
            raise TypeError(f"records must be an integer, got {type(records).__name__}")
        scalars = {k: _number(d[k], k) for k in ("t_end", "max_abs_tau", "max_rbf_activation",
                                                    "max_abs_weight", "final_weight_norm")}
        return cls(
            records=records,
            final_error=FinalError(**_numbers(fe, "final_error", names)),
            settling_time=_settling_from(d["settling_time"], "settling_time"),
            max_abs_tau_per_wheel=tuple(_number(x, f"max_abs_tau_per_wheel[{i}]")
                                        for i, x in enumerate(per_wheel)),
            friction_needed=None if f is None else FrictionNeeded.from_dict(f),
            **scalars,
        )


def _arrays_dict(obj: Any) -> dict[str, Any]:
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}


def _read_only(obj: Any) -> None:
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, np.ndarray):
            v.flags.writeable = False


@dataclass(frozen=True, eq=False)
class Evaluation:
    """The control law at a simulator's current state, without stepping
    (:meth:`nhtrack.Simulator.evaluate`). Arrays are numpy; compared by identity."""

    tau: _Array
    """(2,) the law's torque [N m]"""
    psi_max: float
    """the largest RBF activation"""
    u: _Array
    """(2,) the chained-form input"""
    u_star: _Array
    """(2,) the planner's input u* (18)"""
    u_star_dot: _Array
    """(2,) its time derivative"""
    x: _Array
    """(n,) the chained-form state"""
    x_dot: _Array
    """(n,) its time derivative"""
    x_e: _Array
    """(n,) x - x_d"""
    p_xe: _Array
    """(n,) P x_e of the Riccati solution"""
    cross: _Array
    """(2,) the cross terms of (18)"""
    q_ref: _Array
    """(n,) the reference pose q_d"""
    state_rate: _Array
    """(n + 2,) (q', v') of the plant"""
    weight_rate: _Array
    """(l, 2) the weight law's W' (23)"""
    psi: _Array
    """(l,) the RBF activations"""

    def __post_init__(self) -> None:
        _read_only(self)

    def to_dict(self) -> dict[str, Any]:
        """The fields as a dict (numpy arrays, not copies)."""
        return _arrays_dict(self)


@dataclass(frozen=True, eq=False)
class ControlStep:
    """Every signal of a sampled controller's last update (:attr:`nhtrack.Controller.last`).
    Arrays are numpy; compared by identity."""

    t: float
    """[s]"""
    q: _Array
    """(n,) the measured pose"""
    v: _Array
    """(2,) the measured velocities"""
    q_ref: _Array
    x: _Array
    x_dot: _Array
    u: _Array
    u_star: _Array
    u_star_dot: _Array
    x_e: _Array
    u_e: _Array
    """(2,) u - u*"""
    p_xe: _Array
    cross: _Array
    psi: _Array
    psi_max: float
    tau_law: _Array
    """(2,) the law's torque before the limit [N m]"""
    tau: _Array
    """(2,) the torque to hold, after the limit [N m]"""
    weight_rate: _Array

    def __post_init__(self) -> None:
        _read_only(self)

    def to_dict(self) -> dict[str, Any]:
        """The fields as a dict (numpy arrays, not copies)."""
        return _arrays_dict(self)
