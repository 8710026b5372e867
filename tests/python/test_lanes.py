"""The batch's SIMD lanes from Python: every choice of ``lanes`` gives the same table, bit for
bit, as the runs one by one; bad choices are named."""

import numpy as np
import pytest

import nhtrack


def runs(n=11, t_end=1.5):
    """Paper runs that differ in mass, disturbance, torque limit and gains; one diverges."""
    base = nhtrack.Scenario.paper()
    out = []
    for i in range(n):
        values = {
            "robot.mass": 0.6 + 0.2 * i,
            "simulation.t_end": t_end,
            "simulation.log_every": 2,
            "robot.disturbance.amplitude": [0.1 * (i % 3), 0.05 * (i % 2)],
            "robot.disturbance.frequency": [1.0, 2.0],
        }
        if i == 4:
            values["robot.torque_limit"] = 3.0
        if i == 7:
            values["controller.k1"] = 5e4  # RK4 at this step cannot follow: it diverges
        out.append(base.with_values(values))
    return out


def columns(table):
    return {k: np.asarray(table[k]) for k in table}


def test_every_lane_width_gives_the_table_of_the_runs_one_by_one():
    ss = runs()
    alone = columns(nhtrack.run_batch(ss, threads=1, lanes="off"))
    assert alone["diverged"][7] and not alone["diverged"][:7].any()
    # the runs differ, so equal columns are no coincidence
    assert len(set(alone["position_rms"].tolist())) == len(ss)
    for lanes in ("auto", 1, 4, np.int64(8)):
        for threads in (1, 2):
            got = columns(nhtrack.run_batch(ss, threads=threads, lanes=lanes))
            assert got.keys() == alone.keys()
            for k, v in alone.items():
                np.testing.assert_array_equal(got[k], v, err_msg=f"lanes={lanes}, {k}")
    # and the single run's own metrics
    m = nhtrack.metrics(nhtrack.run_scenario(ss[2]))
    assert alone["position_rms"][2] == m.position.rms
    assert alone["control_energy"][2] == m.control_energy


def test_runs_the_lanes_do_not_take_mix_in():
    ss = runs(5)
    ss.insert(2, ss[0].with_values({"robot.sensor.q_std": [0.01, 0.01, 0.0]}))
    ss.insert(4, ss[1].with_values({"simulation.integrator": "euler"}))
    alone = columns(nhtrack.run_batch(ss, threads=1, lanes="off"))
    got = columns(nhtrack.run_batch(ss, threads=2))
    for k, v in alone.items():
        np.testing.assert_array_equal(got[k], v, err_msg=k)


@pytest.mark.parametrize(
    "bad, error, words",
    [
        (2, ValueError, "lanes must be .* got 2"),
        (2**70, ValueError, "lanes must be .* got 1180591620717411303424"),
        ("fast", ValueError, "lanes must be .* got \"fast\""),
        ("3", ValueError, "lanes must be .* got \"3\""),
        (True, TypeError, "lanes must be"),
        (4.0, TypeError, "lanes must be"),
    ],
)
def test_a_bad_lanes_is_named(bad, error, words):
    with pytest.raises(error, match=words):
        nhtrack.run_batch(runs(2, 0.1), lanes=bad)


def test_a_width_as_text_is_the_width():
    # as the CLI's --lanes and a sweep file may give it
    ss = runs(5, 0.1)
    for width in (1, 4, 8):
        a, b = columns(nhtrack.run_batch(ss, lanes=str(width))), columns(nhtrack.run_batch(ss, lanes=width))
        for k, v in b.items():
            np.testing.assert_array_equal(a[k], v, err_msg=f"{width} {k}")
