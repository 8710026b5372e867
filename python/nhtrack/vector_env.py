"""``TrackingVectorEnv``: N robots of one scenario stepped in one call into Rust (Gymnasium's
``VectorEnv`` API, next-step autoreset): ``pip install "nhtrack[gym]"``.

Sub-env i is what a :class:`nhtrack.gym.TrackingEnv` of the same arguments would be: the same
action, observation, reward, termination and truncation, and, reset with seed ``s + i``, the
same episodes bit for bit (a test runs both side by side against Gymnasium's ``SyncVectorEnv``
of ``TrackingEnv``). Actions and observations are (num_envs, ...) numpy arrays; there is no
Python object per env::

    from nhtrack.gym import TrackingVectorEnv

    env = TrackingVectorEnv(num_envs=1024)
    obs, info = env.reset(seed=0)                       # (1024, 7)
    for _ in range(1000):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Autoreset is Gymnasium's default, next-step: the step after sub-env i terminates or truncates
resets it (its action ignored, reward 0, not done) and returns its first observation.
``autoreset_mode="SameStep"`` resets it in the step that finishes it (its last observation and
info in ``info["final_obs"]`` and ``info["final_info"]``), and ``"Disabled"`` leaves it to
``reset(options={"reset_mask": mask})``, as Gymnasium's ``SyncVectorEnv`` does in each mode
(tested side by side).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

import gymnasium
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from ._checks import real_array
from ._core import PlantBatch

if TYPE_CHECKING:
    from .gym import TrackingEnv

__all__ = ["TrackingVectorEnv"]

# the keys of a sub-env's info (TrackingEnv's), each an array over the sub-envs here
_INFO_KEYS = ("time", "q", "position_error", "diverged")


def _masked(source: Any, mask: npt.NDArray[np.bool_]) -> dict[str, Any]:
    """The info of the sub-envs where ``mask`` from ``source``'s arrays (zeros elsewhere), each
    with its mask, as ``SyncVectorEnv`` builds the info of some sub-envs."""
    info: dict[str, Any] = {}
    for key in _INFO_KEYS:
        values = np.zeros_like(source[key])
        values[mask] = source[key][mask]
        info[key], info[f"_{key}"] = values, mask.copy()
    return info

_Seed = Union[None, int, Sequence[Optional[int]]]


class TrackingVectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` copies of ``TrackingEnv(scenario, ...)`` (the keyword arguments are
    TrackingEnv's; ``render_mode`` is not supported) stepped together by
    :class:`nhtrack.PlantBatch`.

    ``copy`` (default True): as for Gymnasium's vector envs, whether the observations
    returned are a copy; with False they are the batch's own array, overwritten by the next
    step. Rewards, terminations, truncations and the info's arrays are new arrays each step
    either way. ``shared=True`` (with ``copy=False``) returns the batch's own arrays for all
    of them too, overwritten by the next step (in a new info dict each time): the fastest,
    for a loop that copies what it keeps (a rollout buffer that writes ``buffer[t] =
    reward``, not one that appends ``reward``).

    ``autoreset_mode`` (default next-step; an ``AutoresetMode`` or its value "NextStep",
    "SameStep" or "Disabled"): Gymnasium's three modes, as ``SyncVectorEnv`` runs them.
    Same-step resets a sub-env in the step that finishes it and puts its last observation
    and info in ``info["final_obs"]`` and ``info["final_info"]``; disabled never resets by
    itself: ``reset(options={"reset_mask": mask})`` resets the sub-envs where ``mask`` is
    true (in every mode), and stepping a finished sub-env is a ValueError.

    ``lanes`` (default "auto"; None is "auto"): how many unicycles one instruction steps
    ("auto", "off", 1, 4 or 8), as for :func:`nhtrack.run_batch`. Every value gives the same
    numbers, bit for bit; "auto" is 4 on a CPU with AVX2. The lanes take the unicycles that
    integrate with RK4 (the scenarios' default); the car, and other integrators, are stepped
    one robot at a time.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int,
        scenario: Any = None,
        *,
        torque_limit: float = 100.0,
        max_error: float = 10.0,
        initial_noise: float = 0.0,
        reward_weights: tuple[float, float, float] = (1.0, 0.1, 1e-4),
        copy: bool = True,
        shared: bool = False,
        lanes: Union[str, int, None] = "auto",
        autoreset_mode: Union[AutoresetMode, str] = AutoresetMode.NEXT_STEP,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise TypeError(f"num_envs must be an integer, got {type(num_envs).__name__}")
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        for name, flag in (("copy", copy), ("shared", shared)):
            if not isinstance(flag, bool):
                raise TypeError(f"{name} must be a bool, got {type(flag).__name__}")
        if shared and copy:
            raise ValueError("shared=True returns the batch's own arrays: pass copy=False with it")
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            modes = ", ".join(repr(m.value) for m in AutoresetMode)
            raise ValueError(f"autoreset_mode must be an AutoresetMode or one of {modes}, "
                             f"got {autoreset_mode!r}") from None
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        # here, not at the top: nhtrack.gym imports this module at its end
        from .gym import TrackingEnv

        # one env validates the arguments and defines the spaces, the period and the episode
        self.template: TrackingEnv = TrackingEnv(scenario, torque_limit=torque_limit, max_error=max_error,
                                    initial_noise=initial_noise, reward_weights=reward_weights)
        t = self.template
        # the batch first: it refuses a num_envs beyond the memory budget, naming it
        self.batch = PlantBatch(t.scenario, num_envs=int(num_envs))
        self.num_envs = int(num_envs)
        self.copy = copy
        self.shared = shared
        # a step of no robot: checks `lanes` (a ValueError or TypeError naming it) now
        self.batch.step(np.zeros((self.num_envs, 2)), 1.0, active=np.zeros(self.num_envs, np.bool_), lanes=lanes)
        self.lanes = lanes
        self.single_observation_space = t.observation_space
        self.single_action_space = t.action_space
        self.observation_space = batch_space(t.observation_space, self.num_envs)
        self.action_space = batch_space(t.action_space, self.num_envs)
        self.render_mode = None
        self.batch.set_task(t.torque_limit, t.period, t.substeps, list(t.reward_weights), t.max_error,
                            t.steps_per_episode)
        n = self.num_envs
        self._autoreset = np.zeros(n, dtype=np.bool_)
        # `_pending`: some sub-env finished and is still to restart; `_fresh`: `_autoreset` has
        # a True (the restarted sub-envs are not stepped in the next call)
        self._pending = self._fresh = False
        self._masks = {f"_{k}": np.ones(n, dtype=np.bool_) for k in _INFO_KEYS}
        self._rngs: list[Optional[np.random.Generator]] = [None] * n
        self._bind_outputs()

    def _bind_outputs(self) -> None:
        """Read the arrays Rust writes every step (the same objects each time) and build once
        what every step returns of them."""
        out = self._out = self.batch.outputs()
        info = {key: out[key] for key in _INFO_KEYS}
        info.update(self._masks)
        self._shared = (out["obs"], out["reward"], out["terminated"], out["truncated"], info)

    # -- seeding and resets, per sub-env as TrackingEnv does them -----------------------------
    def _seeds(self, seed: _Seed) -> list[Optional[int]]:
        """One seed per sub-env, every one checked before any sub-env is reset."""
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, (bool, np.bool_)) or isinstance(seed, (float, np.floating, str, bytes)):
            raise TypeError(f"seed must be an integer, a list of num_envs seeds, or None, got {type(seed).__name__}")
        if isinstance(seed, (int, np.integer)):
            seeds: list[Any] = [int(seed) + i for i in range(self.num_envs)]
        else:
            try:
                seeds = list(seed)
            except TypeError:
                raise TypeError("seed must be an integer, a list of num_envs seeds, or None, "
                                f"got {type(seed).__name__}") from None
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: a list of num_envs = {self.num_envs} seeds, got {len(seeds)}")
        out: list[Optional[int]] = []
        for i, s in enumerate(seeds):
            if s is not None and (isinstance(s, (bool, np.bool_)) or not isinstance(s, (int, np.integer))):
                raise TypeError(f"seed[{i}] must be an integer or None, got {type(s).__name__}")
            if s is not None and s < 0:
                raise ValueError(f"seed[{i}] must be >= 0, got {s}")
            out.append(None if s is None else int(s))
        return out

    def _reset_one(self, i: int, seed: Optional[int] = None) -> None:
        if seed is not None or self._rngs[i] is None:
            self._rngs[i] = seeding.np_random(seed)[0]
        rng = self._rngs[i]
        assert rng is not None
        noise_seed = int(rng.integers(0, 2**63 - 1))
        q0 = self.template._q0.copy()
        if self.template.initial_noise > 0:
            noise = self.template.initial_noise
            q0[:3] += rng.uniform(-noise, noise, size=3)
        self.batch.reset_env(i, noise_seed, q0.tolist(), self.template._v0.tolist())

    def reset(
        self, *, seed: _Seed = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[npt.NDArray[np.float64], dict[str, Any]]:
        """Reset every sub-env (seed: an int s seeds sub-env i with s + i; a list, one each),
        or with ``options={"reset_mask": mask}`` ((num_envs,) bool, some true) those where
        ``mask`` is true, each with its own seed; the others go on where they are."""
        seeds = self._seeds(seed)
        mask = self._reset_mask(options)
        every = mask is None
        if mask is None:
            mask = np.ones(self.num_envs, dtype=np.bool_)
        for k in np.flatnonzero(mask):
            self._reset_one(int(k), seeds[k])
        try:
            self._restarted(mask)
        finally:
            # reset, observed or not: none of them restarts again or is left unstepped
            self._autoreset[mask] = False
            self._pending = self._fresh = bool(self._autoreset.any())
        obs, *_, info = self._result()
        # a partial reset's info is of the sub-envs reset only, as SyncVectorEnv builds it
        return obs, (info if every else _masked(info, mask))

    def _reset_mask(self, options: Optional[dict[str, Any]]) -> Optional[npt.NDArray[np.bool_]]:
        """``options["reset_mask"]`` checked as ``SyncVectorEnv`` checks it (None: reset all)."""
        if options is None or "reset_mask" not in options:
            return None
        mask = options["reset_mask"]
        if not isinstance(mask, np.ndarray):
            raise TypeError(f"options['reset_mask'] must be a numpy array, got {type(mask).__name__}")
        if mask.shape != (self.num_envs,):
            raise ValueError(f"options['reset_mask'] must have shape ({self.num_envs},), got {mask.shape}")
        if mask.dtype != np.bool_:
            raise TypeError(f"options['reset_mask'] must have dtype bool, got {mask.dtype}")
        if not mask.any():
            raise ValueError("options['reset_mask'] must have at least one True value")
        return mask.copy()

    def _restarted(self, which: npt.NDArray[np.bool_]) -> None:
        """The outputs of the sub-envs just reset where ``which``: their first observations,
        not terminated nor truncated (the others' rows stay)."""
        self.batch.observe_restarted(which)
        out = self._out
        out["terminated"][which] = False
        out["truncated"][which] = False

    def step(
        self, actions: Any
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.bool_],
               npt.NDArray[np.bool_], dict[str, Any]]:
        """One control period of every sub-env under ``actions`` (num_envs, 2) [N m]."""
        fresh = self._autoreset
        if self._pending:
            if self.autoreset_mode is AutoresetMode.DISABLED:
                raise ValueError(f"sub-env {int(np.flatnonzero(fresh)[0])} has terminated or truncated: "
                                 "with autoreset_mode Disabled, reset it (reset(options={'reset_mask': "
                                 "mask})) before the next step")
            # checked before any sub-env restarts; a sub-env that restarts ignores its action
            actions = self._checked(actions)
            for k in np.flatnonzero(fresh):
                self._reset_one(int(k))
            # restarted: a step that fails from here on does not restart them again
            self._pending = False
        # clip, hold for one period, observe, reward, done: one call for every robot (which
        # checks the actions itself when no sub-env restarts; `lanes` passed by position, as
        # keywords cost a step of a few robots a fifth more)
        done = self.batch.step_task(actions, fresh, self.lanes)
        if done or self._fresh:
            return self._settle(done)
        return self._result()

    def _settle(self, done: bool) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """After a step in which some sub-env finished (``done``) or restarted: mark which
        restart next (``_autoreset``), or, same-step, restart them now."""
        fresh, out = self._autoreset, self._out
        if done:
            np.logical_or(out["terminated"], out["truncated"], out=fresh)
        else:
            fresh[:] = False
        self._pending = self._fresh = done
        if done and self.autoreset_mode is AutoresetMode.SAME_STEP:
            return self._restart_now(fresh)
        return self._result()

    def _restart_now(self, done: npt.NDArray[np.bool_]) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """Same-step autoreset: the finished sub-envs' last observations and infos into
        ``final_obs`` and ``final_info`` (as ``SyncVectorEnv`` builds them), then those
        sub-envs reset and observed."""
        out, n = self._out, self.num_envs
        mask = done.copy()
        idx = np.flatnonzero(done)
        final_obs = np.full(n, None, dtype=object)
        for k in idx:
            final_obs[k] = out["obs"][k].copy()
        final_info = _masked(out, mask)
        for k in idx:
            self._reset_one(int(k))
        # their observations are the new episodes'; reward, terminated, truncated this step's
        self.batch.observe_restarted(done)
        done[:] = False
        self._pending = self._fresh = False
        obs, reward, terminated, truncated, info = self._result()
        info = {**info, "final_obs": final_obs, "_final_obs": mask, "final_info": final_info,
                "_final_info": mask.copy()}
        return obs, reward, terminated, truncated, info

    def _checked(self, actions: Any) -> npt.NDArray[np.float64]:
        """``actions`` as a (num_envs, 2) float64 array, finite where a sub-env is stepped."""
        a = real_array(actions, "actions", f"an array of {{kind}} of shape ({self.num_envs}, 2)")
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2), got {a.shape}")
        bad = np.argwhere(~np.isfinite(a) & ~self._autoreset[:, None])
        if bad.size:
            row, col = (int(x) for x in bad[0])
            x = float(a[row, col])
            raise ValueError(f"actions[{row}, {col}] must be finite, got {'NaN' if x != x else x}")
        return a

    def _result(self) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """(obs, reward, terminated, truncated, info): the batch's arrays, or copies of them;
        the info dict is a new one each time (wrappers add keys to it)."""
        if self.shared:
            obs, reward, terminated, truncated, info = self._shared
            return obs, reward, terminated, truncated, dict(info)
        # new arrays, made in one call (eleven numpy copies cost about 3 us)
        return self.batch.results(self.copy)

    def __setstate__(self, state: dict[str, Any]) -> None:
        # the restored batch has arrays of its own: read them again
        state.setdefault("lanes", "auto")  # an env pickled before `lanes` existed
        state.setdefault("shared", not state["copy"])  # `copy=False` shared every array then
        state.setdefault("autoreset_mode", AutoresetMode.NEXT_STEP)  # or autoreset modes
        state.setdefault("_pending", bool(state["_autoreset"].any()))
        state.setdefault("_fresh", state["_pending"])
        self.__dict__.update(state)
        self._bind_outputs()
