"""The chart belongs to the reference: frame independence, the path chart, straight roads."""

import math
from pathlib import Path

import numpy as np
import pytest

import nhtrack

ROOT = Path(__file__).resolve().parents[2]


def moved(pose, dx, dy, phi):
    """A world pose [x, y, theta] after rotating the scene by phi about the origin, then
    translating it by (dx, dy)."""
    c, s = math.cos(phi), math.sin(phi)
    x, y, th = pose
    return [c * x - s * y + dx, s * x + c * y + dy, th + phi]


def scene(kind, chart, dx=0.0, dy=0.0, phi=0.0, mode="continuous"):
    """The same tracking problem placed anywhere: reference and initial pose moved together."""
    values = {"planner.chart": chart, "simulation.t_end": 8.0, "simulation.log_every": 20,
              "simulation.mode": mode, "controller.switching": "boundary", "controller.boundary": 0.2,
              "planner.r1": 1.0, "planner.r2": 1.0}
    if mode == "sampled":
        # a period short enough for the held torque to settle (a limit cycle would amplify the
        # last-bit differences a rotation of the scene makes)
        values.update({"simulation.control_period": 2.5e-4, "simulation.dt": 2.5e-4})
    start = [0.4, -1.6, 0.3]
    if kind == "arc":
        x0, y0, th0 = moved([0.0, -2.0, 0.0], dx, dy, phi)
        values.update({"reference.kind": "arc", "reference.x0": x0, "reference.y0": y0,
                       "reference.theta0": th0, "reference.speed": 2.0, "reference.rate": 1.0})
    elif kind == "profile":
        x0, y0, th0 = moved([0.0, -2.0, 0.0], dx, dy, phi)
        values.update({"reference.kind": "profile", "reference.x0": x0, "reference.y0": y0,
                       "reference.theta0": th0,
                       "reference.v": {"offset": 1.5, "amplitude": [0.3], "frequency": [0.8]},
                       "reference.w": {"offset": 0.6, "amplitude": [0.2], "frequency": [0.5]}})
    elif kind == "road":
        x0, y0, th0 = moved([0.0, -2.0, 0.0], dx, dy, phi)
        turning = [{"kind": "arc", "radius": 2.0, "angle": 2.0},
                   {"kind": "clothoid", "length": 2.0, "curvature": 0.3},
                   {"kind": "arc", "radius": 1 / 0.3, "angle": 2.0}]
        straight = [{"kind": "line", "length": 3.0}, {"kind": "clothoid", "length": 2.0, "curvature": 0.5},
                    {"kind": "arc", "radius": 2.0, "angle": 2.0}, {"kind": "line", "length": 6.0}]
        values.update({"reference.kind": "road", "reference.x0": x0, "reference.y0": y0,
                       "reference.theta0": th0, "reference.speed": {"offset": 1.5},
                       "reference.segments": turning if chart == "world" else straight})
    elif kind == "path":
        t = np.linspace(0.0, 9.0, 46)
        pts = [moved([3 * math.sin(0.6 * ti), -1.5 * math.cos(0.6 * ti), 0.0], dx, dy, phi) for ti in t]
        values.update({"reference.kind": "path", "reference.t": t,
                       "reference.x": [p[0] for p in pts], "reference.y": [p[1] for p in pts]})
        start = [0.4, -1.7, 0.3]
    values["initial.q"] = moved(start, dx, dy, phi)
    return nhtrack.Scenario.paper().with_values(values)


def errors_in_reference_frame(traj):
    """(N, 3): the position error rotated into the reference's heading, and the heading error."""
    d = traj.q[:, :2] - traj.q_ref[:, :2]
    c, s = np.cos(traj.q_ref[:, 2]), np.sin(traj.q_ref[:, 2])
    along, across = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
    heading = np.angle(np.exp(1j * (traj.q[:, 2] - traj.q_ref[:, 2])))
    return np.column_stack([along, across, heading])


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
@pytest.mark.parametrize("kind, chart", [
    ("arc", "world"), ("profile", "world"), ("path", "world"), ("road", "world"),
    ("arc", "path"), ("profile", "path"), ("path", "path"), ("road", "path"),
])
def test_moving_the_whole_scene_changes_nothing(kind, chart, mode):
    base = errors_in_reference_frame(nhtrack.run_scenario(scene(kind, chart, mode=mode)))
    assert np.abs(base[-1, :2]).max() < 5e-2  # it tracks, so the comparison means something
    assert np.abs(base[0, :2]).max() > 0.1
    for dx, dy, phi in [(20.0, -7.0, 0.0), (0.0, 0.0, 2.5), (150.0, 40.0, -1.0)]:
        e = errors_in_reference_frame(nhtrack.run_scenario(scene(kind, chart, dx, dy, phi, mode)))
        assert np.abs(e - base).max() < 1e-9, (dx, dy, phi, np.abs(e - base).max())


def test_without_the_reference_frame_the_world_chart_depends_on_the_origin():
    # the paper's circle as an arc centred at (20, -2), the start shifted with it: in the world
    # frame itself (the chart's origin 20 m away) it does not converge; in the arc's own
    # frame (the default) it is the paper's run
    far = scene("arc", "world", 20.0, -2.0)
    fixed = far.with_values({"planner.frame": [0.0, 0.0, 0.0]})
    try:
        e = errors_in_reference_frame(nhtrack.run_scenario(fixed))
        worst = float(np.abs(e[-1, :2]).max())
    except nhtrack.DivergenceError:
        worst = math.inf
    assert worst > 0.1
    e = errors_in_reference_frame(nhtrack.run_scenario(far))
    assert np.abs(e[-1, :2]).max() < 1e-2


@pytest.mark.parametrize("name", ["corridor", "lane_change", "waypoints", "road"])
def test_roads_converge_in_the_path_chart_and_the_world_chart_refuses_them(name):
    s = nhtrack.Scenario.from_toml(ROOT / "scenarios" / f"{name}.toml")
    traj = nhtrack.run_scenario(s)
    err = np.linalg.norm(traj.q[:, :2] - traj.q_ref[:, :2], axis=1)
    assert err[0] > 0.3 and err[-1] < 1e-3, err[-1]
    with pytest.raises(ValueError, match=r"u1d = w_d (= kappa v )?vanishes or changes sign (near t = \d|there)"):
        s.with_values({"planner.chart": "world"}).validate()


def test_a_straight_line_in_the_path_chart():
    s = nhtrack.Scenario.paper().with_values({
        "reference.kind": "arc", "reference.x0": 0.0, "reference.y0": 0.0, "reference.theta0": 0.7,
        "reference.speed": 1.0, "reference.rate": 0.0, "planner.chart": "path",
        "planner.r1": 1.0, "planner.r2": 1.0, "initial.q": [0.3, -0.4, 0.5],
        "controller.switching": "boundary", "controller.boundary": 0.2})
    traj = nhtrack.run_scenario(s)
    np.testing.assert_allclose(traj.q_ref[-1, 2], 0.7)
    assert np.linalg.norm(traj.q[-1] - traj.q_ref[-1]) < 1e-3
    with pytest.raises(ValueError, match="reference.rate: must be non-zero"):
        s.with_values({"planner.chart": "world"}).validate()


def test_the_circle_in_both_charts():
    world = nhtrack.run_scenario(nhtrack.Scenario.paper())
    near = {"initial.q": [0.3, -2.0, 0.3], "controller.switching": "boundary"}
    for chart in ("world", "path"):
        t = nhtrack.run_scenario(nhtrack.Scenario.paper().with_values({"planner.chart": chart, **near}))
        assert np.linalg.norm(t.q[-1] - t.q_ref[-1]) < 1e-4
    # the paper's start (heading error 61 degrees from the path, the paper's gains) leaves the
    # path chart within milliseconds: a clear error, not a NaN
    with pytest.raises(nhtrack.DivergenceError, match="planner.chart: the robot left the path chart at t = "):
        nhtrack.run_scenario(nhtrack.Scenario.paper().with_values({"planner.chart": "path"}))
    assert np.linalg.norm(world.q[-1] - world.q_ref[-1]) < 1e-4


@pytest.mark.parametrize("values, message", [
    ({"planner.kind": "kanayama", "planner.chart": "path"}, "Kanayama"),
    ({"controller.kind": "computed_torque", "planner.chart": "path"}, "computed_torque"),
    ({"planner.chart": "path", "planner.frame": [1.0, 2.0, 0.0]}, "planner.frame"),
    ({"planner.frame": [1.0, float("nan"), 0.0]}, "frame"),
    ({"planner.frame": [1.0, 2.0]}, "frame"),
    ({"planner.chart": "road"}, "chart"),
    ({"planner.chart": "path", "reference.rate": -1.0}, "reference.rate"),
])
def test_chart_settings_are_checked(values, message):
    with pytest.raises(ValueError, match=message):
        nhtrack.Scenario.paper().with_values(values).validate()


def test_controller_and_plant_use_the_chart_and_reproduce_sampled_mode():
    s = nhtrack.Scenario.from_toml(ROOT / "scenarios" / "lane_change.toml").with_values(
        {"simulation.mode": "sampled", "simulation.log_every": 1, "simulation.t_end": 3.0})
    traj = nhtrack.run_scenario(s)
    plant, ctrl = nhtrack.Plant(s), nhtrack.Controller(s)
    for k in range(3001):
        q, v = plant.measure()
        wrapped = q.copy()
        wrapped[2] = math.atan2(math.sin(q[2]), math.cos(q[2])) + (2 * math.pi if k % 2 else 0.0)
        tau = ctrl.update(k * 1e-3, wrapped, v)
        if k < 3000:
            plant.step(tau, 1e-3)
    np.testing.assert_allclose(plant.state[0], traj.q[-1], atol=1e-9)


def test_the_path_chart_works_at_map_coordinates():
    # the lane change placed at UTM-like coordinates and turned
    s = nhtrack.Scenario.from_toml(ROOT / "scenarios" / "lane_change.toml")
    t = np.asarray(s.get("reference.t"))
    x, y = np.asarray(s.get("reference.x")), np.asarray(s.get("reference.y"))
    q0 = s.get("initial.q")
    dx, dy, phi = 5.0e5, 5.0e6, 0.8
    c, sn = math.cos(phi), math.sin(phi)
    far = s.with_values({"reference.x": c * x - sn * y + dx, "reference.y": sn * x + c * y + dy,
                         "initial.q": moved(q0, dx, dy, phi)})
    near = errors_in_reference_frame(nhtrack.run_scenario(s))
    e = errors_in_reference_frame(nhtrack.run_scenario(far))
    assert np.abs(e[-1, :2]).max() < 1e-3
    assert np.abs(e - near).max() < 1e-6  # the coordinates' own rounding is 1e-9 m out there


def test_a_path_chart_run_resumes_where_it_was():
    import pickle

    s = nhtrack.Scenario.from_toml(ROOT / "scenarios" / "ellipse_path.toml").with_values(
        {"planner.chart": "path", "planner.r1": 1.0, "planner.r2": 1.0})
    whole = nhtrack.Simulator(s)
    whole.run(t_end=5.0)
    a = nhtrack.Simulator(s)
    a.run(t_end=0.3)
    projection = a.evaluate().x[0]
    b = pickle.loads(pickle.dumps(a))
    assert b.evaluate().x[0] == projection  # the same lap of the closed path
    b.run(t_end=5.0)
    np.testing.assert_allclose(b.state.q, whole.state.q, atol=1e-9)
    # a restart from a state (no projection to start from) finds the lap nearest in time
    c = nhtrack.Simulator(s)
    st = a.state
    c.set_state(st.q, st.v, weights=st.weights, time=a.time)
    assert c.evaluate().x[0] == pytest.approx(projection, abs=1e-9)


def test_leaving_the_path_chart_is_a_divergence_a_batch_survives():
    g = nhtrack.Scenario.paper().with_values({"simulation.t_end": 1.0})
    bad = nhtrack.Scenario.paper().with_values({"planner.chart": "path"})
    rows = nhtrack.run_batch([g, bad, g])
    assert rows["diverged"].tolist() == [False, True, False]
    with pytest.raises(nhtrack.DivergenceError, match="planner.chart: the robot left the path chart") as info:
        nhtrack.run_scenario(bad)
    assert info.value.time < 0.01 and len(info.value.trajectory) >= 1


def test_paths_that_nearly_stop_are_refused_for_the_path_chart():
    t = np.linspace(0, 10, 11)
    with pytest.raises(ValueError, match=r"^reference.path: the path (reverses|nearly stops) near t = [34]"):
        nhtrack.Scenario.paper().with_values({
            "reference.kind": "path", "reference.t": t,
            "reference.x": [0, 1, 2, 3, 3, 3, 4, 5, 6, 7, 8.0], "reference.y": 0 * t,
            "planner.chart": "path"})
    with pytest.raises(ValueError, match="unknown chart"):
        nhtrack.Scenario.paper().with_values({"planner.chart": "PATH"})


def test_road_segments_are_checked_with_their_index():
    base = {"reference.kind": "road", "planner.chart": "path"}
    for seg, message in (({"kind": "line", "length": -1.0}, r"segments\[1\]\.length must be > 0"),
                         ({"kind": "arc", "radius": 2.0, "angle": 0.0}, r"segments\[1\]\.angle"),
                         ({"kind": "spiral", "length": 1.0}, "unknown variant")):
        with pytest.raises(ValueError, match=message):
            nhtrack.Scenario.paper().with_values(
                {**base, "reference.segments": [{"kind": "line", "length": 1.0}, seg]})
    with pytest.raises(ValueError, match="speed: must stay >= 0.01"):
        nhtrack.Scenario.paper().with_values({**base, "reference.segments": [{"kind": "line", "length": 1.0}],
                                              "reference.speed": {"offset": 0.1, "amplitude": [0.5], "frequency": [1.0]}})
