"""One closed-loop derivative restated in numpy, independently of the crate: (17), (18) via
its closed form for n = 3, (20), (22), (23) and (29)."""

import numpy as np
import pytest

import nhtrack

M0, I0, R, L = 0.5, 0.5, 0.1, 1.0
Q, RW = 10.0, 0.01
K1, K2, GAMMA = 10.0, 10.0, 10.0
CENTERS = np.array([-0.8, -0.5, -0.2, -0.1, 0.0, 0.1, 0.2, 0.5, 0.8])


def p2_closed_form():
    # A = [[0, 1], [0, 0]], B = [0, 1]^T, Q2 = q I, r2 = r: b = sqrt(q r),
    # c = sqrt(r (q + 2 b)), a = b c / r
    b = np.sqrt(Q * RW)
    c = np.sqrt(RW * (Q + 2 * b))
    return np.array([[b * c / RW, b], [b, c]])


def numpy_closed_loop(t, q, v, w):
    x, y, th = q
    s, c = np.sin(th), np.cos(th)
    X = np.array([th, x * s - y * c, x * c + y * s])
    u = np.array([v[1], v[0] - v[1] * X[1]])
    Xdot = np.array([u[0], X[2] * u[0], u[1]])
    # the circle in chained form
    Xd = np.array([t, 2.0, 0.0])
    Xd_dot = np.array([1.0, 0.0, 0.0])
    ud, ud_dot = np.array([1.0, 0.0]), np.zeros(2)
    xe, xe_dot = X - Xd, Xdot - Xd_dot
    p1 = np.sqrt(Q * RW)
    P = np.zeros((3, 3))
    P[0, 0] = p1
    P[1:, 1:] = p2_closed_form()
    H = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    Rm = np.diag([RW, RW])
    u_star = -np.linalg.solve(Rm, H.T @ P @ xe) + ud  # (17)
    u_star_dot = -np.linalg.solve(Rm, H.T @ P @ xe_dot) + ud_dot
    G = np.array([[0.0, 0.0], [X[2], 0.0], [0.0, 0.0]])  # G2 = [z2 + x3d, 0]
    z = np.concatenate([X, Xdot, u_star, u_star_dot])  # (20)
    psi = np.exp(-np.sum((z[None, :] - CENTERS[:, None]) ** 2, axis=1) / 1.0**2)  # (10)
    ue = u - u_star
    B2 = np.array([[X[1] + L, X[1] - L], [1.0, 1.0]]) / R
    B2p = B2.T @ np.linalg.inv(B2 @ B2.T)
    sgn = np.sign(ue)
    tau = B2p @ (w.T @ psi - K1 * ue - K2 * sgn - 2 * (H + G).T @ P @ xe)  # (22)
    w_dot = -np.outer(psi, ue) / GAMMA  # (23)
    M1 = np.diag([M0, I0])
    B1 = np.array([[1.0, 1.0], [L, -L]]) / R
    v_dot = np.linalg.solve(M1, B1 @ tau)  # (29)
    q_dot = np.array([v[0] * c, v[0] * s, v[1]])
    return dict(tau=tau, weight_rate=w_dot, state_rate=np.concatenate([q_dot, v_dot]),
                u_star=u_star, u_star_dot=u_star_dot, psi=psi, x_e=xe, u=u)


@pytest.mark.parametrize("seed", range(8))
def test_derivative_matches_numpy(seed):
    rng = np.random.default_rng(seed)
    t = rng.uniform(0, 10)
    q = np.array([2 * np.sin(t), -2 * np.cos(t), t]) + rng.normal(0, 0.3, 3)
    v = np.array([2.0, 1.0]) + rng.normal(0, 0.3, 2)
    w = rng.normal(0, 1.0, (9, 2))
    sim = nhtrack.Simulator.paper()
    sim.set_state(q=q, v=v, weights=w, time=t)
    got = sim.evaluate().to_dict()
    ref = numpy_closed_loop(t, q, v, w)
    for key in ("u", "x_e", "u_star", "u_star_dot", "psi"):
        assert np.max(np.abs(got[key] - ref[key])) <= 1e-12 * max(1.0, np.abs(ref[key]).max()), key
    for key in ("tau", "weight_rate", "state_rate"):
        scale = max(1.0, np.abs(ref[key]).max())
        assert np.max(np.abs(got[key] - ref[key])) <= 1e-12 * scale, key
