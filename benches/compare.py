"""Side-by-side: the paper's closed loop (Section 4) as a user would write it in numpy, the same
loop as scalar numba code, and nhtrack. Written independently of the crate.

    pip install numba   # optional; the numba column is skipped without it
    python benches/compare.py [--t-end 10] [--repeat 5]

It first checks that the three agree on q - q_d over the whole run (RK4, dt = 1e-3, the same
sign convention), then prints steps per second and the ratios.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time

import numpy as np

import nhtrack

# Section 4
M0, I0, RW, L = 0.5, 0.5, 0.1, 1.0
Q1, Q2, R1, R2 = 10.0, 10.0, 0.01, 0.01
K1, K2, GAMMA, ETA = 10.0, 10.0, 10.0, 1.0
VALUES = np.array([-0.8, -0.5, -0.2, -0.1, 0.0, 0.1, 0.2, 0.5, 0.8])
NODES, DIM = 9, 10
CENTERS = np.repeat(VALUES[:, None], DIM, axis=1)  # (9, 10): node i has every coordinate c_i
Q0 = np.array([3.0, 0.0, 0.5])


def riccati_p():
    """P = diag{p1, P2}; P2 by the closed form of the 2 x 2 Riccati equation (18), u1d = 1."""
    b = math.sqrt(Q2 * R2)
    c = math.sqrt(R2 * (Q2 + 2 * b))
    a = b * c / R2
    P = np.zeros((3, 3))
    P[0, 0] = math.sqrt(Q1 * R1)
    P[1:, 1:] = [[a, b], [b, c]]
    return P


P = riccati_p()
H = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
RINV = np.diag([1 / R1, 1 / R2])
M1 = np.diag([M0, I0])
B1 = np.array([[1.0, 1.0], [L, -L]]) / RW


# ---------------------------------------------------------------- numpy, what a user writes first
def rhs_numpy(t, y):
    q, v, W = y[:3], y[3:5], y[5:].reshape(NODES, 2)
    s, c = np.sin(q[2]), np.cos(q[2])
    X = np.array([q[2], q[0] * s - q[1] * c, q[0] * c + q[1] * s])
    u = np.array([v[1], v[0] - v[1] * X[1]])
    Xdot = np.array([u[0], X[2] * u[0], u[1]])
    Xd, Xd_dot, ud = np.array([t, 2.0, 0.0]), np.array([1.0, 0.0, 0.0]), np.array([1.0, 0.0])
    xe, xe_dot = X - Xd, Xdot - Xd_dot
    u_star = -RINV @ H.T @ P @ xe + ud
    u_star_dot = -RINV @ H.T @ P @ xe_dot
    z = np.concatenate([X, Xdot, u_star, u_star_dot])
    psi = np.exp(-np.sum((z - CENTERS) ** 2, axis=1) / ETA**2)
    ue = u - u_star
    G = np.array([[0.0, 0.0], [X[2], 0.0], [0.0, 0.0]])
    B2 = np.array([[X[1] + L, X[1] - L], [1.0, 1.0]]) / RW
    B2p = B2.T @ np.linalg.inv(B2 @ B2.T)
    tau = B2p @ (W.T @ psi - K1 * ue - K2 * np.sign(ue) - 2 * (H + G).T @ P @ xe)
    W_dot = -np.outer(psi, ue) / GAMMA
    v_dot = np.linalg.solve(M1, B1 @ tau)
    q_dot = np.array([v[0] * c, v[0] * s, v[1]])
    return np.concatenate([q_dot, v_dot, W_dot.ravel()]), tau


def run_numpy(t_end, dt):
    n = int(round(t_end / dt))
    y = np.concatenate([Q0, np.zeros(2), np.zeros(2 * NODES)])
    t_log, q_log, tau_log = np.empty(n + 1), np.empty((n + 1, 3)), np.empty((n + 1, 2))
    for k in range(n):
        t = k * dt
        k1, tau = rhs_numpy(t, y)
        k2, _ = rhs_numpy(t + dt / 2, y + dt / 2 * k1)
        k3, _ = rhs_numpy(t + dt / 2, y + dt / 2 * k2)
        k4, _ = rhs_numpy(t + dt, y + dt * k3)
        t_log[k], q_log[k], tau_log[k] = t, y[:3], tau
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    t_log[n], q_log[n] = t_end, y[:3]
    tau_log[n] = rhs_numpy(t_end, y)[1]
    return t_log, q_log, tau_log


# ---------------------------------------------------------------- numba, scalar code
def numba_rhs(numba):
    """The closed loop's right-hand side as scalar numba code, for a robot of mass ``m0``: the
    derivative into ``dy``, the activations into ``psi``; returns the torque."""
    p1, pa, pb, pc = P[0, 0], P[1, 1], P[1, 2], P[2, 2]
    vals = VALUES.copy()

    @numba.njit(cache=False, fastmath=False)
    def rhs(t, y, dy, psi, z, m0):
        x, yy, th, v1, v2 = y[0], y[1], y[2], y[3], y[4]
        s, c = math.sin(th), math.cos(th)
        X1, X2, X3 = th, x * s - yy * c, x * c + yy * s
        u1, u2 = v2, v1 - v2 * X2
        Xd1, Xd2 = u1, X3 * u1
        e1, e2, e3 = X1 - t, X2 - 2.0, X3
        ed1, ed2, ed3 = Xd1 - 1.0, Xd2, u2
        pz1, pz2 = pa * e2 + pb * e3, pb * e2 + pc * e3
        pzd2 = pb * ed2 + pc * ed3
        us1, us2 = -p1 / R1 * e1 + 1.0, -pz2 / R2
        usd1, usd2 = -p1 / R1 * ed1, -pzd2 / R2
        z[0], z[1], z[2], z[3], z[4], z[5] = X1, X2, X3, Xd1, Xd2, u2
        z[6], z[7], z[8], z[9] = us1, us2, usd1, usd2
        ue1, ue2 = u1 - us1, u2 - us2
        nn1, nn2 = 0.0, 0.0
        for i in range(NODES):
            d2 = 0.0
            for j in range(DIM):
                d = z[j] - vals[i]
                d2 += d * d
            p = math.exp(-d2 / (ETA * ETA))
            psi[i] = p
            nn1 += y[5 + 2 * i] * p
            nn2 += y[6 + 2 * i] * p
            dy[5 + 2 * i] = -p * ue1 / GAMMA
            dy[6 + 2 * i] = -p * ue2 / GAMMA
        sg1 = 1.0 if ue1 > 0 else (-1.0 if ue1 < 0 else 0.0)
        sg2 = 1.0 if ue2 > 0 else (-1.0 if ue2 < 0 else 0.0)
        f1 = nn1 - K1 * ue1 - K2 * sg1 - 2.0 * (p1 * e1 + X3 * pz1)
        f2 = nn2 - K1 * ue2 - K2 * sg2 - 2.0 * pz2
        sc = RW / (2.0 * L)
        tau1 = sc * (f1 - (X2 - L) * f2)
        tau2 = sc * (-f1 + (X2 + L) * f2)
        dy[0], dy[1], dy[2] = v1 * c, v1 * s, v2
        dy[3] = (tau1 + tau2) / RW / m0
        dy[4] = L * (tau1 - tau2) / RW / I0
        return tau1, tau2

    return rhs


def numba_rest_of_step(numba, rhs):
    """The RK4 step from (t, y) once ``k[0]`` holds the first stage's derivative."""

    @numba.njit(cache=False)
    def rest_of_step(t, dt, y, k, psi, z, m0):
        k1, k2, k3, k4, tmp = k
        m = y.size
        for j in range(m):
            tmp[j] = y[j] + 0.5 * dt * k1[j]
        rhs(t + 0.5 * dt, tmp, k2, psi, z, m0)
        for j in range(m):
            tmp[j] = y[j] + 0.5 * dt * k2[j]
        rhs(t + 0.5 * dt, tmp, k3, psi, z, m0)
        for j in range(m):
            tmp[j] = y[j] + dt * k3[j]
        rhs(t + dt, tmp, k4, psi, z, m0)
        for j in range(m):
            y[j] += dt / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])

    return rest_of_step


def make_numba():
    try:
        import numba
    except ImportError:
        return None
    rhs = numba_rhs(numba)
    rest_of_step = numba_rest_of_step(numba, rhs)

    @numba.njit(cache=False)
    def run(t_end, dt):
        n = int(round(t_end / dt))
        m = 5 + 2 * NODES
        y = np.zeros(m)
        y[0], y[1], y[2] = 3.0, 0.0, 0.5
        k1, k2, k3, k4, tmp = np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m)
        psi, z = np.zeros(NODES), np.zeros(DIM)
        t_log, q_log = np.empty(n + 1), np.empty((n + 1, 3))
        tau_log, w_log = np.empty((n + 1, 2)), np.empty((n + 1, NODES, 2))
        for k in range(n + 1):
            t = k * dt
            tau1, tau2 = rhs(t, y, k1, psi, z, M0)
            t_log[k] = t
            for j in range(3):
                q_log[k, j] = y[j]
            tau_log[k, 0], tau_log[k, 1] = tau1, tau2
            for i in range(NODES):
                w_log[k, i, 0], w_log[k, i, 1] = y[5 + 2 * i], y[6 + 2 * i]
            if k == n:
                break
            rest_of_step(t, dt, y, (k1, k2, k3, k4, tmp), psi, z, M0)
        return t_log, q_log, tau_log, w_log

    return run


def reference(t):
    return np.stack([2 * np.sin(t), -2 * np.cos(t), t], axis=1)


def best_of(fn, repeat):
    best = math.inf
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--numpy-repeat", type=int, default=1)
    args = ap.parse_args()
    t_end, dt = args.t_end, args.dt
    steps = int(round(t_end / dt))

    # 1. agreement on q - q_d over the whole run
    traj = nhtrack.Simulator.paper().run(t_end=t_end, dt=dt, log_every=1)
    err_nh = traj.q - traj.q_ref
    t_np, q_np, _ = run_numpy(t_end, dt)
    err_np = q_np - reference(t_np)
    d_np = np.max(np.abs(err_np - err_nh))
    print(f"agreement on q - q_d over {t_end:g} s (RK4, dt = {dt:g}):")
    print(f"  numpy  vs nhtrack: max |difference| = {d_np:.2e}")
    assert d_np < 1e-6, "numpy and nhtrack disagree"
    run_numba = make_numba()
    if run_numba is not None:
        t_nb, q_nb, _, _ = run_numba(t_end, dt)  # also compiles
        d_nb = np.max(np.abs(q_nb - reference(t_nb) - err_nh))
        print(f"  numba  vs nhtrack: max |difference| = {d_nb:.2e}")
        assert d_nb < 1e-6, "numba and nhtrack disagree"

    # 2. speed: the fast ones interleaved, best of `repeat` rounds each (shared machines are noisy)
    def nh():
        nhtrack.Simulator.paper().run(t_end=t_end, dt=dt, log_every=1)

    t_nh = t_numba = math.inf
    for _ in range(args.repeat):
        t_nh = min(t_nh, best_of(nh, 1))
        if run_numba is not None:
            t_numba = min(t_numba, best_of(lambda: run_numba(t_end, dt), 1))
    t_numpy = best_of(lambda: run_numpy(t_end, dt), args.numpy_repeat)
    rows = [("numpy (vectorised per evaluation)", t_numpy), ("nhtrack", t_nh)]
    if run_numba is not None:
        rows.insert(1, ("numba (scalar, njit)", t_numba))
    print()
    print(f"{steps} RK4 steps with a full log, best of {args.repeat} interleaved rounds "
          f"(numpy: {args.numpy_repeat}); {os.cpu_count()} cores, {platform.processor() or platform.machine()}")
    print(f"{'implementation':<36}{'time':>12}{'steps/s':>14}{'nhtrack is':>14}")
    for name, sec in rows:
        ratio = sec / t_nh
        print(f"{name:<36}{sec * 1e3:>10.2f} ms{steps / sec:>14.3e}{ratio:>13.1f}x")


if __name__ == "__main__":
    main()
