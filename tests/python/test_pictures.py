"""Pictures of a run: Trajectory.plot() (one figure) and nhtrack.animate (a GIF)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import nhtrack

PIL = pytest.importorskip("PIL.Image")
pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def paper():
    return nhtrack.run_scenario(nhtrack.Scenario.paper().with_values({"simulation.log_every": 10}))


def test_the_animation_has_a_frame_per_period_and_shows_the_robot_moving(paper, tmp_path):
    out = nhtrack.animate(paper, tmp_path / "run.gif", fps=25.0)
    with PIL.open(out) as gif:
        assert gif.n_frames == 251 and gif.size == (320, 320)  # 10 s at 25 frames per second
        gif.seek(0)
        first = np.asarray(gif.convert("RGB")).copy()
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB")).copy()
        assert gif.info["duration"] == 40
    assert (first != last).any(axis=2).sum() > 100  # the robot has moved round the circle
    # four times faster: a quarter of the frames; every record when the records are sparser
    fast = nhtrack.animate(paper, tmp_path / "fast.gif", speed=4.0)
    with PIL.open(fast) as gif:
        assert gif.n_frames == 63
    with PIL.open(nhtrack.animate(paper, tmp_path / "all.gif", fps=1000.0)) as gif:
        assert gif.n_frames == len(paper)


def test_the_car_is_animated_and_bad_arguments_are_named(tmp_path):
    car = nhtrack.run_scenario(nhtrack.Scenario.car().with_values({"simulation.t_end": 2.0}))
    with PIL.open(nhtrack.animate(car, tmp_path / "car.gif")) as gif:
        assert gif.n_frames == 51
    with pytest.raises(ValueError, match="robot.kind"):
        nhtrack.animate(car, tmp_path / "x.gif", scenario=nhtrack.Scenario.paper())
    for kwargs, name in [({"fps": 0.0}, "fps"), ({"speed": float("nan")}, "speed"), ({"size": 8}, "size")]:
        with pytest.raises(ValueError, match=name):
            nhtrack.animate(car, tmp_path / "x.gif", **kwargs)


def test_the_plot_shows_the_errors_torques_path_and_weights(paper):
    fig = paper.plot()
    axes = fig.get_axes()
    assert len(axes) == 4
    errors = axes[0]
    e = paper.q - paper.q_ref
    np.testing.assert_array_equal(errors.get_lines()[1].get_ydata(), e[:, 1])
    xy = axes[1]
    np.testing.assert_array_equal(xy.get_lines()[1].get_xdata(), paper.q[:, 0])
    assert [t.get_text() for t in axes[2].get_legend().get_texts()] == [r"$\tau_1$", r"$\tau_2$"]


def test_cli_animates_a_shipped_scenario(tmp_path):
    out = tmp_path / "circle.gif"
    ran = subprocess.run([sys.executable, "-m", "nhtrack", "animate", "car_circle", "--out", str(out),
                          "--speed", "8"], capture_output=True, text=True, cwd=tmp_path)
    assert ran.returncode == 0, ran.stderr
    with PIL.open(out) as gif:
        assert gif.n_frames == 63  # 20 s at 8 times real time, 25 frames per second
