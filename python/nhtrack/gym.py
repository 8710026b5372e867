"""A Gymnasium environment around nhtrack's robot: ``pip install "nhtrack[gym]"``.

``import nhtrack.gym`` registers ``nhtrack/Tracking-v0``::

    import gymnasium as gym
    import nhtrack.gym

    env = gym.make("nhtrack/Tracking-v0")            # the paper's robot and circle
    policy = nhtrack.gym.PaperPolicy(env)            # the paper's controller, as a baseline
    obs, info = env.reset(seed=0)
    for _ in range(10_000):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break

(``gym.make("nhtrack.gym:nhtrack/Tracking-v0")`` imports the module itself.)

One env step is one control period of the scenario (``simulation.control_period``, default
1 ms): the action is held while the robot moves (``substeps`` = ceil(control_period / dt) steps
of the scenario's integrator).

- **Action**: the wheel torques [tau1, tau2] [N m] (tau1 drives the right wheel; the car's
  are [drive, steering]), a ``Box`` within the torque limit: the scenario's
  ``robot.torque_limit``, or ``torque_limit`` (default 100 N m, above the paper's 78 N m peak)
  when the scenario has none. An action outside the box is clipped.
- **Observation** (float64, shape (7,)): the tracking error in the reference's frame,
  [e_long, e_lat, e_theta] (the position error q_d - q rotated by -theta_d, along and across
  the reference's heading [m], and the heading error theta_d - theta wrapped to (-pi, pi]
  [rad]), the robot's measured v = [v1, v2] (the scenario's sensor model) and the reference's
  v_d = [v1d, v2d]. For the car (``robot.kind = "car"``) shape (8,): the steering error
  phi_d - phi [rad] follows e_theta, and v = [speed, steering rate].
- **Reward**: -(e_long^2 + e_lat^2 + 0.1 e_theta^2 + 1e-4 |tau|^2) per step (weights settable).
- **Termination** when the position error exceeds ``max_error`` (default 10 m);
  **truncation** at the scenario's ``simulation.t_end``.
- ``reset(seed=s)`` seeds the env's generator with ``s``; every reset then draws the scenario's
  noise seed (disturbance and sensors) from it and, when ``initial_noise`` > 0, perturbs the
  initial pose uniformly by up to that much (m, m, rad): the same seed gives the same sequence
  of episodes, and unseeded resets give new noise each episode.
- A run that blows up (``DivergenceError``) ends the episode: ``terminated`` with
  ``info["diverged"] = True``, the robot left at its last finite state.
- An episode is ``round(t_end / control_period)`` steps long.
- ``TrackingVectorEnv(num_envs=N, scenario=...)`` (also ``gymnasium.make_vec(ENV_ID, num_envs=N,
  vectorization_mode="vector_entry_point")``) steps N such robots in one call into Rust.
- ``render_mode="rgb_array"`` draws the robot (chassis, wheels, heading) and the reference path
  with numpy alone; ``"human"`` shows the same frames with matplotlib.
"""

from __future__ import annotations

import logging
import math
import numbers
from typing import Any, Optional

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - exercised only without gymnasium
    raise ImportError('nhtrack.gym needs gymnasium: pip install "nhtrack[gym]"') from e

from ._checks import real_array
from ._core import Controller, DivergenceError, Plant, Reference, Scenario, tracking_observation
from .drawing import draw_frame

ENV_ID = "nhtrack/Tracking-v0"

logger = logging.getLogger(__name__)

__all__ = ["ENV_ID", "PaperPolicy", "TrackingEnv", "TrackingVectorEnv", "register_envs"]


def _real(name: str, value: Any, positive: bool) -> float:
    """A real-number keyword (numpy numbers too, bools not): > 0 or >= 0, finite."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    v = float(value)
    if not math.isfinite(v) or (v <= 0 if positive else v < 0):
        raise ValueError(f"{name} must be a finite number {'>' if positive else '>='} 0, got {v!r}")
    return v


class TrackingEnv(gymnasium.Env):
    """Track a scenario's reference with the scenario's robot, one control period per step.

    Parameters: ``scenario`` (a ``Scenario``, a path to a TOML file, or None for the paper),
    ``torque_limit`` (the action bound when the scenario has no ``robot.torque_limit``),
    ``max_error`` [m], ``initial_noise`` [m, m, rad], ``reward_weights`` (position, heading,
    torque), ``render_mode``.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 30}

    def __init__(
        self,
        scenario: Any = None,
        *,
        torque_limit: float = 100.0,
        max_error: float = 10.0,
        initial_noise: float = 0.0,
        reward_weights: tuple[float, float, float] = (1.0, 0.1, 1e-4),
        render_mode: Optional[str] = None,
    ) -> None:
        if scenario is None:
            scenario = Scenario.paper()
        elif isinstance(scenario, (str, bytes)) or hasattr(scenario, "__fspath__"):
            scenario = Scenario.from_toml(scenario)
        elif not isinstance(scenario, Scenario):
            raise TypeError(
                f"scenario must be a Scenario, the path of a TOML file or None, got {type(scenario).__name__}"
            )
        scenario.validate()
        max_error = _real("max_error", max_error, positive=True)
        torque_limit = _real("torque_limit", torque_limit, positive=True)
        initial_noise = _real("initial_noise", initial_noise, positive=False)
        if isinstance(reward_weights, (str, bytes)) or not hasattr(reward_weights, "__len__"):
            raise TypeError(f"reward_weights must be three numbers >= 0, got {type(reward_weights).__name__}")
        if len(reward_weights) != 3:
            raise ValueError(f"reward_weights must be three numbers >= 0, got {len(reward_weights)} of them")
        wp, wh, wt = (_real(f"reward_weights[{i}]", w, positive=False) for i, w in enumerate(reward_weights))
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}"
            )
        self.scenario = scenario
        self.render_mode = render_mode
        self.max_error = float(max_error)
        self.initial_noise = float(initial_noise)
        self.reward_weights: tuple[float, float, float] = (wp, wh, wt)
        self.period = float(scenario.get("simulation.control_period"))
        dt = float(scenario.get("simulation.dt"))
        self.substeps = max(1, math.ceil(self.period / dt - 1e-9))
        if abs(self.period / self.substeps - dt) > 1e-9 * dt:
            logger.info("TrackingEnv: simulation.control_period = %g s is not a multiple of simulation.dt "
                        "= %g s: each env step integrates %d steps of %g s", self.period, dt,
                        self.substeps, self.period / self.substeps)
        self.t_end = float(scenario.get("simulation.t_end"))
        self.steps_per_episode = max(1, round(self.t_end / self.period))
        self._position_error = 0.0
        self.plant = Plant(scenario)
        self.reference = Reference(scenario)
        self.is_car = scenario.get("robot.kind") == "car"
        limit = self.plant.torque_limit or float(torque_limit)
        if self.plant.torque_limit is None:
            logger.info("TrackingEnv: the scenario has no robot.torque_limit; the action box is "
                        "+-%g N m (torque_limit=)", limit)
        self.torque_limit = limit
        self.action_space = spaces.Box(-limit, limit, shape=(2,), dtype=np.float64)
        shape = (8,) if self.is_car else (7,)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=shape, dtype=np.float64)
        self._k = 0
        self._q0 = np.asarray(scenario.get("initial.q"), dtype=np.float64)
        self._v0 = np.asarray(scenario.get("initial.v"), dtype=np.float64)
        self._measurement: tuple[np.ndarray, np.ndarray] = self.plant.measure()
        self._path: Optional[np.ndarray] = None
        self._figure: Any = None

    # -- the episode ---------------------------------------------------------------------
    @property
    def time(self) -> float:
        """The robot's time [s]."""
        return self.plant.time

    @property
    def measurement(self) -> tuple[np.ndarray, np.ndarray]:
        """The last measurement (q, v) the observation was built from."""
        return self._measurement

    def _observation(self) -> tuple[np.ndarray, float]:
        """The observation and the position error [m] (the vector env's own arithmetic)."""
        q, v = self._measurement
        qd, vd, _ = self.reference.sample(self.plant.time)
        return tracking_observation(q, v, qd, vd)

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        noise_seed = int(self.np_random.integers(0, 2**63 - 1))
        self.plant = Plant(self.scenario.with_values({"simulation.seed": noise_seed}))
        q0 = self._q0.copy()
        if self.initial_noise > 0:
            # the pose [x, y, theta] (the car's steering angle stays)
            q0[:3] += self.np_random.uniform(-self.initial_noise, self.initial_noise, size=3)
        self.plant.set_state(q0, self._v0, time=0.0)
        self._k = 0
        self._measurement = self.plant.measure()
        obs, position = self._observation()
        if self.render_mode == "human":
            self.render()
        return obs, {"time": 0.0, "q": self.plant.state[0], "position_error": position, "diverged": False}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = real_array(action, "action", "two wheel torques ({kind})")
        if a.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {action!r}")
        tau = np.clip(a, -self.torque_limit, self.torque_limit)
        diverged = False
        try:
            self.plant.step(tau, self.period, self.substeps)
        except DivergenceError:
            diverged = True  # the plant stays at its last finite state
        self._k += 1
        self._measurement = self.plant.measure()
        obs, position = self._observation()
        wp, wh, wt = self.reward_weights
        # written out (no pow, no BLAS dot): the vector env computes the same IEEE operations
        reward = -(wp * (position * position) + wh * (obs[2] * obs[2]) + wt * float(tau[0] * tau[0] + tau[1] * tau[1]))
        terminated = bool(diverged or position > self.max_error or not np.all(np.isfinite(obs)))
        truncated = self._k >= self.steps_per_episode
        if self.render_mode == "human":
            self.render()
        info = {"time": self.plant.time, "q": self.plant.state[0], "position_error": position,
                "diverged": diverged}
        return obs, float(reward), terminated, truncated, info

    # -- pictures ------------------------------------------------------------------------
    def _reference_path(self) -> np.ndarray:
        if self._path is None:
            horizon = min(self.t_end, self.reference.horizon)
            # dense enough to follow the path's turns: 50 samples per second of it
            count = int(min(20_000, max(400, 50 * horizon)))
            self._path = self.reference.poses(np.linspace(0.0, horizon, count))
        return self._path

    def render(self) -> Optional[np.ndarray]:
        if self.render_mode is None:
            gymnasium.logger.warn("render() without a render_mode: pass render_mode='rgb_array'")
            return None
        wheelbase: Optional[float] = None
        if self.is_car:
            wheelbase = float(self.scenario.get("robot.wheelbase"))
            half_axle = 0.3 * wheelbase  # the car's half track, drawn
        else:
            half_axle = float(self.scenario.get("robot.half_axle"))
        frame = draw_frame(self._reference_path(), self.plant.state[0], self.reference.sample(self.plant.time)[0],
                           half_axle=half_axle, wheel_radius=float(self.scenario.get("robot.wheel_radius")),
                           wheelbase=wheelbase)
        if self.render_mode == "rgb_array":
            return frame
        import matplotlib.pyplot as plt

        if self._figure is None:
            plt.ion()
            self._figure = plt.figure("nhtrack")
            self._image = self._figure.gca().imshow(frame)
            self._figure.gca().set_axis_off()
        else:
            self._image.set_data(frame)
        self._figure.canvas.draw_idle()
        plt.pause(1.0 / self.metadata["render_fps"])
        return None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_figure"] = None  # a window does not travel
        state.pop("_image", None)
        return state

    def close(self) -> None:
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None


class PaperPolicy:
    """The paper's adaptive controller acting through a ``TrackingEnv``: a baseline to compare a
    learned policy with.

    It is *privileged*: it reads the env's measurement of the full pose (``env.measurement``,
    the scenario's sensor model) and its time rather than the observation, since the law (17),
    (22)-(23) needs q and v, not the tracking error alone. Call it once per env step with the
    observation (ignored); ``reset()`` it with the env.
    """

    def __init__(self, env: Any) -> None:
        self.env = env.unwrapped
        if not isinstance(self.env, TrackingEnv):
            raise ValueError("env must be a TrackingEnv (or wrap one)")
        self.controller = Controller(self.env.scenario)

    def reset(self) -> None:
        self.controller.reset()

    def __call__(self, observation: Any = None) -> np.ndarray:
        env = self.env
        if self.controller.time is not None and env.time < self.controller.time:
            self.controller.reset()  # the env was reset
        q, v = env.measurement
        tau = self.controller.update(env.time, q, v)
        return np.clip(tau, -env.torque_limit, env.torque_limit)


def register_envs() -> None:
    """Register ``nhtrack/Tracking-v0`` with Gymnasium (done on import; idempotent)."""
    if ENV_ID not in gymnasium.envs.registry:
        gymnasium.register(id=ENV_ID, entry_point="nhtrack.gym:TrackingEnv",
                           vector_entry_point="nhtrack.vector_env:TrackingVectorEnv")


register_envs()

from .vector_env import TrackingVectorEnv  # noqa: E402  (it builds on TrackingEnv)
