"""``nhtrack.animate(traj, "run.gif")``: the robot driving along its reference, as a GIF.

Frames are drawn with numpy (``nhtrack.drawing.draw_frame``: the reference path in grey, the
reference's current pose in red, the robot's chassis, wheels and heading; the car's front wheels
turned by its steering angle) and written with Pillow (``pip install "nhtrack[plot]"``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Optional, Union

import numpy as np

from ._core import Scenario, Trajectory
from .drawing import draw_frame

__all__ = ["animate", "frame_records"]


def _geometry(q_dim: int, scenario: Optional[Scenario]) -> dict[str, Any]:
    """The drawn size of the robot: the scenario's, else the default robot of that kind's."""
    car = q_dim == 4
    if scenario is not None and (scenario.get("robot.kind") == "car") != car:
        raise ValueError(f"the trajectory has {q_dim} coordinates but the scenario's robot.kind is "
                         f"{scenario.get('robot.kind')!r}")
    s = scenario if scenario is not None else (Scenario.car() if car else Scenario.paper())
    radius = float(s.get("robot.wheel_radius"))
    if car:
        wheelbase = float(s.get("robot.wheelbase"))
        return {"half_axle": 0.3 * wheelbase, "wheelbase": wheelbase, "wheel_radius": radius}
    return {"half_axle": float(s.get("robot.half_axle")), "wheel_radius": radius}


def frame_records(t: np.ndarray, fps: float, speed: float = 1.0) -> np.ndarray:
    """The records an animation of the record times ``t`` shows: the first at or after each
    frame time t0 + k speed / fps, each once (every record when they are sparser than the
    frames)."""
    step = speed / fps  # simulated seconds per frame
    count = int(math.floor((t[-1] - t[0]) / step + 1e-9)) + 1
    # a record within rounding of a frame time is that frame's (0.6 is 0.6000000000000001 s)
    times = t[0] + step * np.arange(count) - 1e-9 * max(1.0, abs(float(t[-1])))
    return np.unique(np.minimum(np.searchsorted(t, times), len(t) - 1))


def animate(
    traj: Trajectory,
    path: Union[str, "Path"],
    *,
    scenario: Optional[Scenario] = None,
    fps: float = 25.0,
    speed: float = 1.0,
    size: int = 320,
) -> Path:
    """Write a GIF of ``traj`` to ``path`` and return the path: one frame per 1 / ``fps``
    seconds of the animation, which plays the run ``speed`` times faster than real time (every
    record is shown when the records are sparser). ``scenario`` gives the robot's drawn size
    (default: the default robot of the trajectory's kind: 3 coordinates the paper's unicycle, 4
    the car). Raises ValueError for an empty trajectory or bad numbers, ImportError without
    Pillow."""
    try:
        from PIL import Image
    except ImportError as exc:  # pragma: no cover - exercised only without pillow
        raise ImportError('animate needs Pillow: pip install "nhtrack[plot]" (or pip install pillow)') from exc
    for name, value in (("fps", fps), ("speed", speed)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    if isinstance(size, bool) or not isinstance(size, int) or size < 32:
        raise ValueError(f"size must be an integer >= 32 [px], got {size!r}")
    t, q, qd = np.asarray(traj.t), np.asarray(traj.q), np.asarray(traj.q_ref)
    if len(t) == 0:
        raise ValueError("the trajectory has no records")
    geometry = _geometry(q.shape[1], scenario)
    index = frame_records(t, fps, speed)
    frames = [Image.fromarray(draw_frame(qd, q[k], qd[k], size=size, **geometry)) for k in index]
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(out, format="GIF", save_all=True, append_images=frames[1:],
                   duration=max(1, round(1000.0 / fps)), loop=0)
    return out
