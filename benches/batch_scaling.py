"""Batch throughput: 1000 paper-preset runs of 10 s (dt = 1e-3), on 1 and 2 threads, and the
per-scenario overhead of the batch path against single runs (the batch with its lanes off runs
the same scalar loop as a single run; with them, four robots per AVX2 instruction).

    python benches/batch_scaling.py [--n 1000]
"""

from __future__ import annotations

import argparse
import os
import time

import nhtrack


def best(fn, repeat):
    t = float("inf")
    for _ in range(repeat):
        s = time.perf_counter()
        fn()
        t = min(t, time.perf_counter() - s)
    return t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    args = ap.parse_args()
    base = nhtrack.Scenario.paper()
    scenarios = [base.with_values({"simulation.seed": i}) for i in range(args.n)]

    # the same work one scenario at a time: run, then metrics, in a Python loop
    loop = best(lambda: [nhtrack.metrics(nhtrack.run_scenario(s)) for s in scenarios], 2)
    single = loop / args.n
    off = best(lambda: nhtrack.run_batch(scenarios, threads=1, lanes="off"), 2)
    t1 = best(lambda: nhtrack.run_batch(scenarios, threads=1), 2)
    t2 = best(lambda: nhtrack.run_batch(scenarios, threads=2), 2)
    print(f"{args.n} paper-preset runs of 10 s (1e4 RK4 steps each, metrics kept); {os.cpu_count()} cores")
    print(f"  one by one (run_scenario + metrics):    {loop:8.2f} s  ({single * 1e3:.2f} ms per run)")
    print(f"  batch, 1 thread, lanes off:             {off:8.2f} s  ({args.n / off:7.1f} runs/s)")
    print(f"  batch, 1 thread:                        {t1:8.2f} s  ({args.n / t1:7.1f} runs/s)")
    print(f"  batch, 2 threads:                       {t2:8.2f} s  ({args.n / t2:7.1f} runs/s)")
    print(f"  speed-up 2 threads vs 1:                {t1 / t2:8.2f}x")
    print(f"  per-scenario overhead of the batch path (lanes off): "
          f"{100 * (off / args.n - single) / single:+7.1f}% of a single run")


if __name__ == "__main__":
    main()
