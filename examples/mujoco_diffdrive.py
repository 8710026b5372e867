"""nhtrack's controller on a robot it does not simulate: the paper's robot in MuJoCo.

    pip install "nhtrack[mujoco]"
    python examples/mujoco_diffdrive.py                 # scenarios/feasible.toml, mu = 0.8, 1 kHz
    python examples/mujoco_diffdrive.py --rate 200 --friction 2.0
    python examples/mujoco_diffdrive.py --paper         # the paper's gains: see what happens

At every control tick it reads q (yaw from the chassis quaternion, wrapped) and v from MuJoCo's
state, calls ``nhtrack.Controller.update`` and holds the returned torques on the wheel motors
until the next tick (zero-order hold). It prints ||q - q_d|| every second and the verdict of the
feasibility check: ||q - q_d|| <= 0.1 m from t = 5 s on, no tip-over.
"""

from __future__ import annotations

import argparse

import nhtrack
from nhtrack import mujoco_robot


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--friction", type=float, default=0.8, help="tyre friction mu (default 0.8)")
    ap.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    ap.add_argument("--t-end", type=float, default=10.0, help="duration [s] (default 10)")
    ap.add_argument("--paper", action="store_true", help="the paper's preset instead of feasible.toml")
    args = ap.parse_args()
    scenario = (nhtrack.Scenario.paper() if args.paper
                else nhtrack.Scenario.from_toml(mujoco_robot.FEASIBLE))
    log = mujoco_robot.run(scenario, friction=args.friction, rate=args.rate, t_end=args.t_end)
    name = "paper preset" if args.paper else "feasible.toml"
    print(f"{name} on MuJoCo, tyre friction {args.friction}, control at {args.rate:g} Hz")
    print(f"{'t [s]':>6}  {'||q - q_d||':>12}  {'tau1, tau2 [N m]':>22}  {'tilt [deg]':>10}")
    per_second = max(1, round(args.rate))
    for k in range(0, len(log["t"]), per_second):
        tau = log["tau"][k]
        print(f"{log['t'][k]:6.1f}  {log['error'][k]:12.4e}  {tau[0]:10.4f} {tau[1]:10.4f}  "
              f"{log['tilt'][k]:10.2f}")
    late = log["error"][log["t"] >= 5.0]
    complete = len(log["t"]) == round(args.t_end * args.rate) + 1
    tipped = log["tilt"].max() > 10.0
    ok = complete and not tipped and late.size > 0 and late.max() <= 0.1
    worst = f"{late.max():.4f} m" if late.size else "n/a (stopped before 5 s)"
    print(f"\nmax ||q - q_d|| from t = 5 s: {worst}; max tilt {log['tilt'].max():.1f} deg; "
          f"peak |tau| {abs(log['tau']).max():.3f} N m -> {'tracks' if ok else 'FAILS'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
