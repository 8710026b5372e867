"""Many paper runs at once: ``run_batch`` one run at a time (``lanes="off"``), ``run_batch`` in
SIMD lanes (``lanes="auto"``), and a scalar numba closed loop under ``prange``, side by side.

    pip install numba   # optional; the numba column is skipped without it
    python benches/batch_compare.py [--n 1000] [--t-end 10] [--threads 2] [--repeat 3]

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
    rhs = compare.numba_rhs(numba)
    rest_of_step = compare.numba_rest_of_step(numba, rhs)
    NODES, DIM = compare.NODES, compare.DIM

    @numba.njit(cache=False)
    def run_one(t_end, dt, m0):
        """One run; its position RMS over the records at every step (trapezoid, as nhtrack)."""
        n = int(round(t_end / dt))
        m = 5 + 2 * NODES
        y = np.zeros(m)
        y[0], y[1], y[2] = 3.0, 0.0, 0.5
        k1, k2, k3, k4, tmp = np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m)
        psi, z = np.zeros(NODES), np.zeros(DIM)
        ise, last = 0.0, 0.0
        for k in range(n + 1):
            t = k * dt
            e = math.hypot(y[0] - 2.0 * math.sin(t), y[1] + 2.0 * math.cos(t))
            if k > 0:
                ise += 0.5 * dt * (last * last + e * e)
            last = e
            if k == n:
                break
            rhs(t, y, k1, psi, z, m0)
            rest_of_step(t, dt, y, (k1, k2, k3, k4, tmp), psi, z, m0)
        return math.sqrt(ise / t_end)

    @numba.njit(cache=False, parallel=True)
    def run_all(t_end, dt, ms):
        out = np.empty(ms.size)
        for i in numba.prange(ms.size):
            out[i] = run_one(t_end, dt, ms[i])
        return out

    return run_all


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
        ("run_batch, one at a time", compare.best_of(lambda: nhtrack.run_batch(ss, threads=threads, lanes="off"), args.repeat)),
        ("run_batch, lanes", compare.best_of(lambda: nhtrack.run_batch(ss, threads=threads), args.repeat)),
    ]
    if run_numba is not None:
        rows.insert(1, ("numba njit, prange", compare.best_of(lambda: run_numba(t_end, 1e-3, masses(n)), args.repeat)))
    lanes_time = rows[-1][1]
    print(f"\n{'':<28}{'total':>10}{'per run per core':>20}{'lanes faster':>15}")
    for name, sec in rows:
        per = sec * threads / n
        ratio = "" if name == "run_batch, lanes" else f"{sec / lanes_time:.1f}x"
        print(f"{name:<28}{sec:>9.2f}s{per * 1e3:>17.2f} ms{ratio:>15}")


if __name__ == "__main__":
    main()
