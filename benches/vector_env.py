"""Env steps per second: nhtrack's TrackingVectorEnv against the same vectorised robot written
in numpy (the env a Gym author would write: the paper's unicycle, RK4 under a held torque,
the tracking observation and reward), side by side in one process. Written independently of
the crate.

    python benches/vector_env.py [--steps 2000] [--repeat 5]

It first checks that the two agree (observations and rewards over 200 steps of random
torques, to 1e-9), then prints env steps per second for N = 8, 64, 1024, 4096 (nhtrack with
copy=False, with shared=True, and shared with lanes="off") and the ratios to numpy, then the
cost per robot of PlantBatch's step and step_task at N = 1024, with and without the lanes.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import nhtrack
from nhtrack.gym import TrackingVectorEnv

# Section 4's robot and circle
M0, I0, RW, L = 0.5, 0.5, 0.1, 1.0
RADIUS, RATE = 2.0, 1.0
Q0 = np.array([3.0, 0.0, 0.5])
DT, LIMIT = 1e-3, 100.0


class NumpyTrackingVectorEnv:
    """N unicycles, one numpy array each for x, y, theta, v1, v2; no autoreset bookkeeping
    beyond the episode clock (a faithful lower bound on what a numpy env costs)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.state = np.tile(np.r_[Q0, 0.0, 0.0], (n, 1))
        self.t = np.zeros(n)

    def reset(self) -> np.ndarray:
        self.state[:] = np.r_[Q0, 0.0, 0.0]
        self.t[:] = 0.0
        return self.observe()

    @staticmethod
    def rhs(s: np.ndarray, tau: np.ndarray) -> np.ndarray:
        th, v1, v2 = s[:, 2], s[:, 3], s[:, 4]
        d = np.empty_like(s)
        d[:, 0] = v1 * np.cos(th)
        d[:, 1] = v1 * np.sin(th)
        d[:, 2] = v2
        d[:, 3] = (tau[:, 0] + tau[:, 1]) / RW / M0
        d[:, 4] = L * (tau[:, 0] - tau[:, 1]) / RW / I0
        return d

    def observe(self) -> np.ndarray:
        t = self.t
        qd = np.stack([RADIUS * np.sin(RATE * t), -RADIUS * np.cos(RATE * t), RATE * t], axis=1)
        dx, dy = qd[:, 0] - self.state[:, 0], qd[:, 1] - self.state[:, 1]
        c, s = np.cos(qd[:, 2]), np.sin(qd[:, 2])
        e = qd[:, 2] - self.state[:, 2]
        obs = np.empty((self.n, 7))
        obs[:, 0] = c * dx + s * dy
        obs[:, 1] = -s * dx + c * dy
        obs[:, 2] = np.arctan2(np.sin(e), np.cos(e))
        obs[:, 3:5] = self.state[:, 3:5]
        obs[:, 5] = RADIUS * RATE
        obs[:, 6] = RATE
        return obs

    def step(self, action: np.ndarray):
        tau = np.clip(action, -LIMIT, LIMIT)
        s = self.state
        k1 = self.rhs(s, tau)
        k2 = self.rhs(s + 0.5 * DT * k1, tau)
        k3 = self.rhs(s + 0.5 * DT * k2, tau)
        k4 = self.rhs(s + DT * k3, tau)
        self.state = s + DT / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        self.t = self.t + DT
        obs = self.observe()
        pos = np.hypot(obs[:, 0], obs[:, 1])
        reward = -(pos * pos + 0.1 * obs[:, 2] ** 2 + 1e-4 * (tau * tau).sum(axis=1))
        terminated = pos > 10.0
        truncated = self.t >= 10.0
        return obs, reward, terminated, truncated, {}


def agree() -> float:
    n = 16
    ours, theirs = TrackingVectorEnv(n), NumpyTrackingVectorEnv(n)
    a, _ = ours.reset(seed=0)
    b = theirs.reset()
    worst = float(np.abs(a - b).max())
    rng = np.random.default_rng(0)
    for _ in range(200):
        act = rng.uniform(-1.0, 1.0, (n, 2))
        a, ra, *_ = ours.step(act)
        b, rb, *_ = theirs.step(act)
        worst = max(worst, float(np.abs(a - b).max()), float(np.abs(ra - rb).max()))
    return worst


def rate(env, n: int, steps: int, repeat: int) -> float:
    actions = np.random.default_rng(1).uniform(-1.0, 1.0, (n, 2))
    best = float("inf")
    for _ in range(repeat):
        env.reset() if isinstance(env, NumpyTrackingVectorEnv) else env.reset(seed=0)
        start = time.perf_counter()
        for _ in range(steps):
            env.step(actions)
        best = min(best, time.perf_counter() - start)
    return n * steps / best


def per_robot(n: int, lanes: str, steps: int, repeat: int) -> tuple[float, float]:
    """ns per robot of PlantBatch.step (the plant alone) and of step_task (also observed and
    scored), best of `repeat`."""
    batch = nhtrack.PlantBatch(num_envs=n)
    batch.set_task(LIMIT, DT, 1, [1.0, 0.1, 1e-4], 10.0, 10**9)
    actions = np.random.default_rng(1).uniform(-0.01, 0.01, (n, 2))
    fresh = np.zeros(n, dtype=np.bool_)
    out = []
    for call in (lambda: batch.step(actions, DT, lanes=lanes), lambda: batch.step_task(actions, fresh, lanes=lanes)):
        best = float("inf")
        for _ in range(repeat):
            start = time.perf_counter()
            for _ in range(steps):
                call()
            best = min(best, time.perf_counter() - start)
        out.append(best / steps / n * 1e9)
    return out[0], out[1]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    worst = agree()
    print(f"nhtrack {nhtrack.__version__}, numpy {np.__version__}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores; one process, one thread")
    print(f"agreement over 200 steps: max |difference| of observations and rewards = {worst:.2e}")
    assert worst < 1e-9, worst
    print("env steps per second; copy=False: Gymnasium's (the observation array shared, new arrays for the rest);")
    print("shared: shared=True (every array the batch's own); ratios to numpy")
    print(f"{'N':>6} {'copy=False':>11} {'shared':>10} {'shared, lanes off':>18} {'numpy':>10} "
          f"{'ratio':>6} {'ratio shared':>13}")
    for n in (8, 64, 1024, 4096):
        steps = max(250, args.steps * 64 // max(n, 64))
        ours = rate(TrackingVectorEnv(n, copy=False), n, steps, args.repeat)
        shared = rate(TrackingVectorEnv(n, copy=False, shared=True), n, steps, args.repeat)
        off = rate(TrackingVectorEnv(n, copy=False, shared=True, lanes="off"), n, steps, args.repeat)
        theirs = rate(NumpyTrackingVectorEnv(n), n, steps, args.repeat)
        print(f"{n:>6} {ours:>11.3e} {shared:>10.3e} {off:>18.3e} {theirs:>10.3e} "
              f"{ours / theirs:>6.1f} {shared / theirs:>13.1f}")
    print("per robot at N = 1024 (PlantBatch): step = the plant's RK4 step; step_task = also observed and scored")
    for lanes in ("auto", "off"):
        step, task = per_robot(1024, lanes, max(50, args.steps // 8), args.repeat)
        print(f"  lanes={lanes!r:>6}: step {step:6.0f} ns, step_task {task:6.0f} ns")


if __name__ == "__main__":
    main()
