"""Many paper runs at once: ``run_batch`` one run at a time (``lanes="off"``), ``run_batch`` in
SIMD lanes (``lanes="auto"``), and a scalar numba closed loop under ``prange``, side by side.

    pip install numba   # optional; the numba column is skipped without it
    python benches/batch_compare.py [--n 1000] [--t-end 10] [--threads 2]

The runs are the paper's (Section 4: RK4, dt = 1e-3, metrics only) with masses spread over
[0.3, 0.7]. It first checks that the three agree (position RMS of every run: the two nhtrack
columns bit for bit, numba to 1e-9 relative, as it uses libm's exp and sin), then prints the
cost per run per core and the ratios.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import nhtrack

sys.path.insert(0, str(Path(__file__).resolve().parent))
import compare  # noqa: E402  (the paper's constants and the Riccati P, written independently)


def masses(n):
    return 0.3 + 0.4 * np.arange(n) / max(n - 1, 1)


def scenarios(n, t_end):
    base = nhtrack.Scenario.paper()
    return [base.with_values({"robot.mass": float(m), "simulation.t_end": t_end}) for m in masses(n)]


def make_numba():
    try:
        import numba
    except ImportError:
        return None
    P = compare.P
    p1, pa, pb, pc = P[0, 0], P[1, 1], P[1, 2], P[2, 2]
    vals = compare.VALUES.copy()
    NODES, DIM, RW, L, I0 = compare.NODES, compare.DIM, compare.RW, compare.L, compare.I0
    K1, K2, GAMMA, ETA, R1, R2 = compare.K1, compare.K2, compare.GAMMA, compare.ETA, compare.R1, compare.R2

    @numba.njit(cache=False, fastmath=False)
    def rhs(t, y, dy, z, m0):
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

    @numba.njit(cache=False)
    def run_one(t_end, dt, m0):
        """One run; its position RMS over the records at every step (trapezoid, as nhtrack)."""
        n = int(round(t_end / dt))
        m = 5 + 2 * NODES
        y = np.zeros(m)
        y[0], y[1], y[2] = 3.0, 0.0, 0.5
        k1, k2, k3, k4, tmp, z = np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(DIM)
        ise, last = 0.0, 0.0
        for k in range(n + 1):
            t = k * dt
            e = math.hypot(y[0] - 2.0 * math.sin(t), y[1] + 2.0 * math.cos(t))
            if k > 0:
                ise += 0.5 * dt * (last * last + e * e)
            last = e
            if k == n:
                break
            rhs(t, y, k1, z, m0)
            for j in range(m):
                tmp[j] = y[j] + 0.5 * dt * k1[j]
            rhs(t + 0.5 * dt, tmp, k2, z, m0)
            for j in range(m):
                tmp[j] = y[j] + 0.5 * dt * k2[j]
            rhs(t + 0.5 * dt, tmp, k3, z, m0)
            for j in range(m):
                tmp[j] = y[j] + dt * k3[j]
            rhs(t + dt, tmp, k4, z, m0)
            for j in range(m):
                y[j] += dt / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])
        return math.sqrt(ise / t_end)

    @numba.njit(cache=False, parallel=True)
    def run_all(t_end, dt, ms):
        out = np.empty(ms.size)
        for i in numba.prange(ms.size):
            out[i] = run_one(t_end, dt, ms[i])
        return out

    return run_all


def best_of(fn, repeat):
    t = math.inf
    for _ in range(repeat):
        s = time.perf_counter()
        fn()
        t = min(t, time.perf_counter() - s)
    return t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000, help="runs in the batch")
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    n, t_end, threads = args.n, args.t_end, args.threads
    ss = scenarios(n, t_end)

    scalar = nhtrack.run_batch(ss, threads=threads, lanes="off")["position_rms"]
    lanes = nhtrack.run_batch(ss, threads=threads)["position_rms"]
    assert np.array_equal(scalar, lanes), "the lanes and the scalar loop disagree"
    print(f"{n} paper runs of {t_end:g} s (dt = 1e-3, metrics only), {threads} threads, "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    print("  lanes vs one at a time: position RMS equal bit for bit")
    run_numba = make_numba()
    if run_numba is not None:
        import numba

        numba.set_num_threads(threads)
        nb = run_numba(t_end, 1e-3, masses(n))  # also compiles
        rel = np.max(np.abs(nb - scalar) / np.abs(scalar))
        print(f"  numba vs nhtrack: max relative difference of the position RMS {rel:.1e}")
        assert rel < 1e-9, "numba and nhtrack disagree"

    rows = [
        ("run_batch, one at a time", best_of(lambda: nhtrack.run_batch(ss, threads=threads, lanes="off"), args.repeat)),
        ("run_batch, lanes", best_of(lambda: nhtrack.run_batch(ss, threads=threads), args.repeat)),
    ]
    if run_numba is not None:
        rows.insert(1, ("numba njit, prange", best_of(lambda: run_numba(t_end, 1e-3, masses(n)), args.repeat)))
    lanes_time = rows[-1][1]
    print(f"\n{'':<28}{'total':>10}{'per run per core':>20}{'lanes faster':>15}")
    for name, sec in rows:
        per = sec * threads / n
        print(f"{name:<28}{sec:>9.2f}s{per * 1e3:>17.2f} ms{sec / lanes_time:>14.1f}x")


if __name__ == "__main__":
    main()
