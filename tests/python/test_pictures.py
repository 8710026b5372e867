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
    return nhtrack.run_scenario(nhtrack.Scenario.paper().with_values({"simulation.log_every": 10,
                                                                      "simulation.t_end": 4.0}))


def test_the_animation_has_a_frame_per_period_and_shows_the_robot_moving(paper, tmp_path):
    out = nhtrack.animate(paper, tmp_path / "run.gif", fps=25.0, size=96)
    with PIL.open(out) as gif:
        assert gif.n_frames == 101 and gif.size == (96, 96)  # 4 s at 25 frames per second
        gif.seek(0)
        first = np.asarray(gif.convert("RGB")).copy()
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB")).copy()
        assert gif.info["duration"] == 40
    assert (first != last).any(axis=2).sum() > 20  # the robot has moved along the circle
    # four times faster: a quarter of the frames; every record when the records are sparser
    fast = nhtrack.animate(paper, tmp_path / "fast.gif", speed=4.0, size=64)
    with PIL.open(fast) as gif:
        assert gif.n_frames == 26
    # every record when the records are sparser than the frames (Pillow merges frames that
    # look alike, so the records shown are counted before the encoder)
    from nhtrack.animate import frame_records

    np.testing.assert_array_equal(frame_records(paper.t, fps=1000.0), np.arange(len(paper)))
    np.testing.assert_array_equal(frame_records(paper.t, fps=10.0, speed=2.0), np.arange(0, 401, 20))


def test_the_car_is_animated_and_bad_arguments_are_named(tmp_path):
    car = nhtrack.run_scenario(nhtrack.Scenario.car().with_values({"simulation.t_end": 2.0}))
    with PIL.open(nhtrack.animate(car, tmp_path / "car.gif", size=64)) as gif:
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
