"""The paper's robot in MuJoCo, driven by ``nhtrack.Controller``: ``pip install "nhtrack[mujoco]"``.

nhtrack does not simulate this robot: MuJoCo does, with rigid bodies, motor-driven hinge wheels,
frictionless casters and tyre friction. nhtrack's controller only reads q and v from MuJoCo's
state at each control tick and returns the torques, held until the next tick (a zero-order
hold), exactly as it would on hardware::

    import nhtrack
    from nhtrack import mujoco_robot

    scenario = nhtrack.Scenario.from_toml(mujoco_robot.FEASIBLE)
    log = mujoco_robot.run(scenario, friction=0.8, rate=200.0, t_end=10.0)
    print(log["error"][log["t"] >= 5].max())      # <= 0.1 m

The model is ``models/diffdrive.xml`` (its comments give every choice: mass 0.5 kg, yaw
inertia 0.5 kg m^2 about the axle midpoint, wheels of radius 0.1 m at +-1 m, spherical tyre
contacts, an elliptic friction cone). ``ctrl[0]`` is the paper's tau1 (the right wheel).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Optional

import numpy as np

try:
    import mujoco  # type: ignore[import-untyped, unused-ignore]
except ImportError as e:  # pragma: no cover - exercised only without mujoco
    raise ImportError('nhtrack.mujoco_robot needs mujoco: pip install "nhtrack[mujoco]"') from e

from ._core import Controller, Scenario

MODEL = Path(__file__).with_name("models") / "diffdrive.xml"
"""The MJCF model of the paper's robot."""

FEASIBLE = Path(__file__).with_name("scenarios") / "feasible.toml"
"""The traction-feasible scenario (shipped with the package)."""

WHEELS = ("wheel_right", "wheel_left")

__all__ = ["FEASIBLE", "MODEL", "load_model", "measure", "place", "run"]


def load_model(
    friction: float = 1.0, timestep: Optional[float] = None, xml: Optional[str] = None
) -> "mujoco.MjModel":
    """The robot's model with tyre friction ``friction`` on both wheels (and ``timestep`` [s]
    if given); ``xml`` is an alternative MJCF text of the same robot."""
    if not (math.isfinite(friction) and friction > 0):
        raise ValueError(f"friction must be a finite number > 0, got {friction!r}")
    model = mujoco.MjModel.from_xml_string(xml) if xml else mujoco.MjModel.from_xml_path(str(MODEL))
    if timestep is not None:
        if not (math.isfinite(timestep) and timestep > 0):
            raise ValueError(f"timestep must be a finite number > 0, got {timestep!r}")
        model.opt.timestep = timestep
    for name in WHEELS:
        model.geom_friction[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name), 0] = friction
    return model


def place(model: Any, data: Any, q: Any, v: Any = (0.0, 0.0)) -> None:
    """Put the robot at pose q = [x, y, theta] with velocities v = [v1, v2], wheels rolling."""
    q, v = np.asarray(q, dtype=np.float64), np.asarray(v, dtype=np.float64)
    if q.shape != (3,) or v.shape != (2,):
        raise ValueError(f"q must have shape (3,) and v shape (2,), got {q.shape} and {v.shape}")
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
        raise ValueError("q and v must be finite")
    x, y, th = (float(a) for a in q)
    v1, w = (float(a) for a in v)
    mujoco.mj_resetData(model, data)
    data.qpos[0:3] = [x, y, 0.1]
    data.qpos[3:7] = [math.cos(th / 2), 0.0, 0.0, math.sin(th / 2)]
    data.qvel[0:3] = [v1 * math.cos(th), v1 * math.sin(th), 0.0]
    data.qvel[5] = w
    radius, half_axle = 0.1, 1.0
    data.qvel[6] = (v1 + half_axle * w) / radius  # right wheel
    data.qvel[7] = (v1 - half_axle * w) / radius  # left wheel
    mujoco.mj_forward(model, data)


def measure(data: Any) -> tuple[np.ndarray, np.ndarray]:
    """q = [x, y, yaw] (yaw wrapped to (-pi, pi], as from the quaternion: the controller lifts
    it) and v = [forward speed, yaw rate], read from MuJoCo's state."""
    w, x, y, z = data.qpos[3:7]
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    rot = data.xmat[1].reshape(3, 3)
    forward = data.qvel[0] * math.cos(yaw) + data.qvel[1] * math.sin(yaw)
    yaw_rate = float((rot @ data.qvel[3:6])[2])  # free-joint angular velocity is in the body frame
    return np.array([data.qpos[0], data.qpos[1], yaw]), np.array([forward, yaw_rate])


def run(
    scenario: Any = None,
    *,
    friction: float = 1.0,
    rate: float = 1000.0,
    t_end: Optional[float] = None,
    timestep: Optional[float] = None,
    xml: Optional[str] = None,
) -> dict[str, np.ndarray]:
    """Drive the MuJoCo robot with the scenario's controller at ``rate`` Hz (zero-order hold)
    from the scenario's initial state, to ``t_end`` (default: the scenario's). The control
    period must be a multiple of the model's timestep.

    Returns numpy arrays, one row per control tick: ``t``, ``q`` (measured, heading unwrapped),
    ``q_ref``, ``error`` (||q - q_d||), ``tau`` (the commands), ``tilt`` (the chassis' tilt
    from upright [deg]) and ``height`` (its height [m]); a run that leaves the floor or blows up
    stops early (its arrays are shorter than the horizon).
    """
    if scenario is None:
        scenario = Scenario.paper()
    elif isinstance(scenario, (str, bytes)) or hasattr(scenario, "__fspath__"):
        scenario = Scenario.from_toml(scenario)
    elif not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a Scenario, a TOML path or None, got {type(scenario).__name__}")
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate must be a finite number > 0, got {rate!r}")
    if t_end is not None and not (math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be a finite number > 0, got {t_end!r}")
    model = load_model(friction, timestep, xml)
    data = mujoco.MjData(model)
    t_end = float(scenario.get("simulation.t_end")) if t_end is None else float(t_end)
    period = 1.0 / rate
    substeps = round(period / model.opt.timestep)
    if substeps < 1 or abs(substeps * model.opt.timestep - period) > 1e-9 * period:
        raise ValueError(
            f"rate: the control period {period!r} s is not a multiple of the timestep "
            f"{model.opt.timestep!r} s"
        )
    controller = Controller(scenario)
    place(model, data, scenario.get("initial.q"), scenario.get("initial.v"))
    ticks = round(t_end / period)
    rows: dict[str, list[Any]] = {k: [] for k in ("t", "q", "q_ref", "tau", "tilt", "height")}
    for k in range(ticks + 1):
        t = k * period
        q, v = measure(data)
        tau = controller.update(t, q, v)
        last = controller.last
        assert last is not None  # set by the update just made
        rot = data.xmat[1].reshape(3, 3)
        rows["t"].append(t)
        rows["q"].append(last.q)
        rows["q_ref"].append(last.q_ref)
        rows["tau"].append(tau)
        rows["tilt"].append(math.degrees(math.acos(max(-1.0, min(1.0, rot[2, 2])))))
        rows["height"].append(float(data.qpos[2]))
        if k == ticks or rows["tilt"][-1] > 60.0 or not np.all(np.isfinite(q)):
            break
        data.ctrl[:] = tau
        for _ in range(substeps):
            mujoco.mj_step(model, data)
    out = {k: np.array(v) for k, v in rows.items()}
    out["error"] = np.linalg.norm(out["q"] - out["q_ref"], axis=1)
    return out
