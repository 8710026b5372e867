"""Figures 1-4 of the paper from a Trajectory (matplotlib).

Every figure the package writes is a ``matplotlib.figure.Figure`` drawn on its own
``FigureCanvasAgg``: pyplot is never imported and the backend is never switched, so writing
figures from a notebook or a GUI program leaves its backend (and its open figures) alone.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ._core import Trajectory

INSTALL_HINT = 'matplotlib is needed for the figures: pip install "nhtrack[plot]" (or pip install matplotlib)'


def new_figure(figsize: tuple[float, float], dpi: float) -> Any:
    """A ``matplotlib.figure.Figure`` of ``figsize`` [in] at ``dpi`` with an Agg canvas attached
    (``fig.savefig`` writes PNGs), outside pyplot: no backend switch, nothing to close."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - exercised only without matplotlib
        raise ImportError(INSTALL_HINT) from exc
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def _figure(title: str, ylabel: str) -> tuple[Any, Any]:
    fig = new_figure(figsize=(7.0, 4.0), dpi=120)
    ax = fig.subplots()
    ax.set_title(title)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return fig, ax


def write_figures(traj: Trajectory, out: Path) -> list[Path]:
    """Write fig1.png ... fig4.png into ``out``; returns their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    from .measures import tracking_error

    t = np.asarray(traj.t)
    e = tracking_error(traj)
    ue = np.asarray(traj.u) - np.asarray(traj.u_star)
    tau = np.asarray(traj.tau_applied)
    w = np.asarray(traj.weights)
    paths: list[Path] = []

    car = e.shape[1] > 3
    fig, ax = _figure("Figure 1: tracking errors q - q_d",
                      "error [m, m, rad, rad]" if car else "error [m, m, rad]")
    ax.plot(t, e[:, 0], "-", label=r"$x - q_{d1}$ [m]")
    ax.plot(t, e[:, 1], ":", label=r"$y - q_{d2}$ [m]")
    ax.plot(t, e[:, 2], "-.", label=r"$\theta - q_{d3}$ [rad]")
    if car:
        ax.plot(t, e[:, 3], "--", label=r"$\phi - q_{d4}$ [rad]")
    ax.legend()
    paths.append(out / "fig1.png")
    fig.savefig(paths[-1], bbox_inches="tight")

    # the car's u1 = v cos(theta) [m/s], u2 = x4' [1/(m s)]; the unicycle's u1 = w, u2 [m/s]
    units = ("m/s", "1/(m s)") if car else ("rad/s", "m/s")
    fig, ax = _figure("Figure 2: tracking errors u - u*", f"error [{units[0]}, {units[1]}]")
    ax.plot(t, ue[:, 0], "-", lw=0.8, label=rf"$u_1 - u_1^*$ [{units[0]}]")
    ax.plot(t, ue[:, 1], ":", lw=0.8, label=rf"$u_2 - u_2^*$ [{units[1]}]")
    ax.legend()
    paths.append(out / "fig2.png")
    fig.savefig(paths[-1], bbox_inches="tight")

    fig, ax = _figure("Figure 3: the real controls (torque applied over each RK4 step)", r"torque $\tau$ [N m]")
    ax.plot(t[:-1], tau[:-1, 0], "-", lw=0.8, label=r"$\tau_1$")
    ax.plot(t[:-1], tau[:-1, 1], ":", lw=0.8, label=r"$\tau_2$")
    ax.legend()
    paths.append(out / "fig3.png")
    fig.savefig(paths[-1], bbox_inches="tight")

    fig, ax = _figure("Figure 4: the boundedness of the NN weights", "weight W [-]")
    for i in range(w.shape[1]):
        ax.plot(t, w[:, i, 0], "-", color="C0", lw=0.8, label=r"$W_1$" if i == 0 else None)
        ax.plot(t, w[:, i, 1], ":", color="C1", lw=0.8, label=r"$W_2$" if i == 0 else None)
    if w.shape[1] == 0:
        ax.text(0.5, 0.5, "this controller has no network", ha="center", va="center",
                transform=ax.transAxes)
    else:
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
        ax.legend()
    paths.append(out / "fig4.png")
    fig.savefig(paths[-1], bbox_inches="tight")
    return paths


def plot_xy(ax: Any, traj: Trajectory, title: str = "") -> None:
    """The robot's path (solid) and the reference's (dashed) in the x-y plane on ``ax``, with
    the start of each marked."""
    q, qd = np.asarray(traj.q), np.asarray(traj.q_ref)
    ax.plot(qd[:, 0], qd[:, 1], "--", color="0.5", lw=1.2, label="reference")
    ax.plot(q[:, 0], q[:, 1], "-", color="C0", lw=1.0, label="robot")
    ax.plot(qd[0, 0], qd[0, 1], "o", color="0.5", ms=4)
    ax.plot(q[0, 0], q[0, 1], "o", color="C0", ms=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)


def write_xy_figure(traj: Trajectory, out: Path, name: str = "xy.png") -> Path:
    """The x-y path figure (``plot_xy``) into ``out / name``; returns its path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fig = new_figure(figsize=(6.0, 5.0), dpi=120)
    ax = fig.subplots()
    plot_xy(ax, traj, "x-y path")
    ax.legend()
    path = out / name
    fig.savefig(path, bbox_inches="tight")
    return path


def plot_trajectory(traj: Trajectory) -> Any:
    """One figure of a run (a ``matplotlib.figure.Figure``, outside pyplot): the tracking
    errors q - q_d, the applied torques, the x-y path of the robot and the reference, and the
    network's weights (or "no network"). ``Trajectory.plot()`` returns it; ``fig.savefig(...)``
    writes it, and in a notebook it shows itself."""
    from .measures import tracking_error

    t = np.asarray(traj.t)
    e = tracking_error(traj)
    tau = np.asarray(traj.tau_applied)
    w = np.asarray(traj.weights)
    car = e.shape[1] > 3
    fig = new_figure(figsize=(10.0, 7.0), dpi=100)
    (ax_e, ax_xy), (ax_tau, ax_w) = fig.subplots(2, 2)
    names = ["x", "y", r"\theta", r"\phi"][: e.shape[1]]
    for i, name in enumerate(names):
        ax_e.plot(t, e[:, i], lw=0.9, label=rf"${name} - {name}_d$")
    ax_e.set_title("tracking errors q - q_d [m, rad]")
    ax_e.set_xlabel("time t [s]")
    ax_e.legend(fontsize="small")
    labels = ("drive", "steering") if car else (r"$\tau_1$", r"$\tau_2$")
    for i in range(2):
        ax_tau.plot(t[:-1], tau[:-1, i], lw=0.8, label=labels[i])
    ax_tau.set_title("applied torques [N m]")
    ax_tau.set_xlabel("time t [s]")
    ax_tau.legend(fontsize="small")
    plot_xy(ax_xy, traj, "x-y path")
    ax_xy.legend(fontsize="small")
    if w.shape[1] == 0:
        ax_w.text(0.5, 0.5, "this controller has no network", ha="center", va="center",
                  transform=ax_w.transAxes)
    else:
        ax_w.plot(t, w.reshape(len(t), -1), lw=0.6)
    ax_w.set_title("network weights W")
    ax_w.set_xlabel("time t [s]")
    for ax in (ax_e, ax_tau, ax_w):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
