"""What users hand the library: numpy scalars, wrong types, over-long arrays, torque limits,
runs whose log_every does not divide the step count, and the command line's error path."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import nhtrack

ROOT = Path(__file__).resolve().parents[2]


def test_tau_applied_respects_the_torque_limit():
    s = nhtrack.Scenario.from_toml(str(ROOT / "scenarios" / "uncertain_robot.toml"))
    limit = s.get("robot.torque_limit")
    tr = nhtrack.run_scenario(s.with_values({"simulation.t_end": 3.0}))
    # the command exceeds the limit (so this is not vacuous); what the wheels apply does not
    assert np.abs(tr.tau).max() > limit
    assert np.abs(tr.tau_applied).max() <= limit
    np.testing.assert_array_equal(tr.tau_applied[-1], np.clip(tr.tau[-1], -limit, limit))


@pytest.mark.parametrize("dt,log_every", [(3e-3, 7), (1e-3, 10), (1e-3, 3000)])
def test_the_log_ends_at_t_end(dt, log_every):
    sim = nhtrack.Simulator.paper()
    tr = sim.run(t_end=1.0, dt=dt, log_every=log_every)
    steps = round(1.0 / dt) if abs(1.0 / dt - round(1.0 / dt)) < 1e-9 else int(np.ceil(1.0 / dt))
    assert len(tr.t) == -(-steps // log_every) + 1
    assert tr.t[-1] == sim.time == 1.0
    np.testing.assert_array_equal(tr.q[-1], sim.state.q)
    np.testing.assert_allclose(tr.t[:-1], np.arange(len(tr.t) - 1) * log_every * dt, rtol=0, atol=1e-12)


def test_step_refuses_a_sampled_scenario():
    sim = nhtrack.Simulator(nhtrack.Scenario.from_toml(str(ROOT / "scenarios" / "sampled_200hz.toml")))
    with pytest.raises(ValueError, match="sampled"):
        sim.step(1e-3)
    assert sim.time == 0.0


def test_numpy_integers_are_integers():
    s = nhtrack.Scenario.paper().with_values({"simulation.log_every": np.int64(2), "simulation.seed": np.uint8(3)})
    assert s.get("simulation.log_every") == 2 and s.get("simulation.seed") == 3
    # a whole float where the scenario holds an integer (what a numpy float column gives)
    assert nhtrack.Scenario.paper().with_values({"simulation.log_every": np.float64(5.0)}).get("simulation.log_every") == 5
    with pytest.raises(ValueError, match="log_every"):
        nhtrack.Scenario.paper().with_values({"simulation.log_every": 2.5})
    tr = nhtrack.Simulator.paper().run(t_end=0.01, log_every=np.int64(5))
    assert len(tr.t) == 3
    assert nhtrack.run_batch([nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.01})],
                             threads=np.int64(1)).rows == 1
    with pytest.raises(TypeError, match="log_every"):
        nhtrack.Simulator.paper().run(t_end=0.01, log_every=np.float64(5.0))
    with pytest.raises(TypeError, match="log_every"):
        nhtrack.Simulator.paper().run(t_end=0.01, log_every=np.bool_(True))


def test_sweeps_over_integer_settings():
    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.02, "simulation.log_every": 10})
    table = nhtrack.sweep(base, grid={"simulation.seed": np.arange(2)})
    assert table.rows == 2
    points, scenarios = nhtrack.batch.sweep_scenarios(base, sample={"simulation.seed": (0, 10)}, n=20, seed=1)
    seeds = [p["simulation.seed"] for p in points]
    assert all(isinstance(v, int) and 0 <= v <= 10 for v in seeds) and len(set(seeds)) > 1
    assert [sc.get("simulation.seed") for sc in scenarios] == seeds
    with pytest.raises(ValueError, match="integer bounds"):
        nhtrack.batch.sweep_scenarios(base, sample={"simulation.seed": (0.5, 10)}, n=2)
    with pytest.raises(ValueError, match="list of values"):
        nhtrack.batch.sweep_scenarios(base, grid={"controller.kind": "robust"})
    with pytest.raises(ValueError, match="list of values"):
        nhtrack.batch.sweep_scenarios(base, grid={"robot.mass": 1.0})
    with pytest.raises(ValueError, match="choices is empty"):
        nhtrack.batch.sweep_scenarios(base, sample={"robot.mass": {"choices": []}}, n=2)


@pytest.mark.parametrize("kw,value,got", [("mass", "x", "str"), ("q1", True, "bool"), ("radius", 1j, "complex"),
                                          ("r2", [0.1], "list")])
def test_scalar_keywords_must_be_real_numbers(kw, value, got):
    with pytest.raises(TypeError, match=f"{kw} must be a real number, got {got}"):
        nhtrack.Simulator(**{kw: value})


def test_scalar_keywords_take_numpy_numbers():
    a = nhtrack.Simulator(mass=np.float32(2.0), k1=np.int64(10)).run(t_end=0.1)
    b = nhtrack.Simulator(mass=2.0, k1=10.0).run(t_end=0.1)
    np.testing.assert_array_equal(a.q, b.q)


def test_arrays_of_bools_are_not_real_numbers():
    with pytest.raises(TypeError, match="q2 must be a 1-d sequence of real numbers.*bool at index 0"):
        nhtrack.Simulator(q2=[True, True])


@pytest.mark.parametrize("key,value,what", [
    ("initial.q", [1.0, 0.0, 0.0, 7.0], "expected 3 values"),  # sized by the robot (the car's 4)
    ("robot.friction", [1.0, 0.0, 0.0], "exactly"),
    ("robot.disturbance.amplitude", [1.0, 2.0, 3.0], "exactly"),
    ("initial.v", [0.0], "exactly"),
])
def test_fixed_length_arrays_take_exactly_their_length(key, value, what):
    with pytest.raises(ValueError, match=what):
        nhtrack.Scenario.paper().with_values({key: value})


@pytest.mark.parametrize("args,what", [
    (["sweep", "/nonexistent/sweep.toml"], "no such file, and no shipped sweep"),
    (["reproduce", "--dt", "5", "--t-end", "1"], "dt"),
    (["reproduce", "--dt", "5"], "diverged"),
])
def test_the_command_line_reports_errors_without_a_traceback(tmp_path, args, what):
    proc = subprocess.run([sys.executable, "-m", "nhtrack", *args, "--out", str(tmp_path / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "error:" in proc.stderr and what in proc.stderr, proc.stderr


def _stub_keywords():
    import ast

    tree = ast.parse((ROOT / "python" / "nhtrack" / "_core.pyi").read_text())
    # the keyword overrides every class built from a scenario takes (a TypedDict)
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "_Overrides")
    return [n.target.id for n in cls.body if isinstance(n, ast.AnnAssign)]


def test_every_simulator_keyword_is_documented_and_accepted():
    keywords = _stub_keywords()
    assert len(keywords) == 27
    import re

    for kw in keywords:
        assert re.search(rf"\b{kw}\b", nhtrack.Simulator.__doc__), kw
        for cls in (nhtrack.Simulator, nhtrack.Plant, nhtrack.Controller, nhtrack.Reference):
            cls(**{kw: None})  # None leaves the scenario's value
    with pytest.raises(TypeError, match="unexpected keyword"):
        nhtrack.Simulator(masss=1.0)
    with pytest.raises(TypeError, match="unexpected keyword"):
        nhtrack.Simulator(masss=None)


def test_record_fields_have_runtime_docstrings():
    for cls, fields in [(nhtrack.Trajectory, ["t", "q", "q_ref", "v", "u", "u_star", "tau", "tau_applied", "weights",
                                              "psi_max"]),
                        (nhtrack.State, ["q", "v", "weights"])]:
        for f in fields:
            doc = getattr(cls, f).__doc__
            assert doc and len(doc) > 10, f"{cls.__name__}.{f}"


def test_set_state_names_weights_of_the_wrong_kind():
    sim = nhtrack.Simulator.paper()
    with pytest.raises(TypeError, match=r"weights must be an array of shape \(9, 2\), got int"):
        sim.set_state([0.0, 0.0, 0.0], [0.0, 0.0], weights=5)
    with pytest.raises(ValueError, match=r"weights must have shape \(9, 2\)"):
        sim.set_state([0.0, 0.0, 0.0], [0.0, 0.0], weights=np.zeros((9, 3)))


def test_a_section_without_kind_is_the_default_kind():
    s = nhtrack.Scenario.from_toml_str("[planner]\nq1 = 5.0\n[reference]\nradius = 3.0\n")
    assert s.get("planner.kind") == "riccati" and s.get("planner.q1") == 5.0
    assert s.get("reference.kind") == "circle" and s.get("reference.radius") == 3.0


def test_an_unsolvable_riccati_equation_names_the_planner():
    with pytest.raises(ValueError, match=r"^planner: Riccati equation \(18\) could not be solved"):
        nhtrack.Simulator(r2=1e300)


@pytest.mark.parametrize("values,message", [
    ({"robot.mass": "x"}, 'robot.mass: invalid type: string "x", expected f64'),
    ({"robot.mas": 1.0}, "robot: unknown field `mas`.*did you mean `mass`"),
    ({"initial.q": [1.0, 2.0]}, r"initial.q: expected 3 values \[x, y, theta\] for the unicycle, got 2"),
])
def test_scenario_values_of_the_wrong_kind_name_their_key(values, message):
    with pytest.raises(ValueError, match=f"^{message}"):
        nhtrack.Scenario.paper().with_values(values)
    section, key = next(iter(values)).split(".")
    with pytest.raises(ValueError, match=f"^{message}"):
        nhtrack.Scenario.from_dict({section: {key: next(iter(values.values()))}})


def test_messages_stay_short_and_name_the_setting():
    with pytest.raises(ValueError) as e:
        nhtrack.Simulator.paper().run(t_end=1e300)
    assert "1e300" in str(e.value) and len(str(e.value)) < 200
    with pytest.raises(ValueError, match="log_every must be an integer from 1 to 2"):
        nhtrack.Simulator.paper().run(t_end=0.01, log_every=2**63)
    with pytest.raises(ValueError, match="optional one this scenario does not set"):
        nhtrack.Scenario.paper().get("robot.torque_limit")
    huge = nhtrack.Scenario.paper().with_values({"simulation.t_end": 1e6, "simulation.log_every": 1})
    # metrics only, a run streams its log (memory independent of its length); kept, it is refused
    with pytest.raises(MemoryError, match=r"^simulation\.log_every: the log of the largest run would need"):
        nhtrack.run_batch([huge], keep="decimated", stride=1)


def test_evaluate_refuses_a_non_finite_torque():
    sim = nhtrack.Simulator.paper()
    sim.set_state([1e300, 0.0, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match=r"tau\[\d\] must be finite"):
        sim.evaluate()


def test_a_section_given_whole_keeps_its_kind():
    arc = nhtrack.Scenario.paper().with_values({"reference.kind": "arc"})
    s = arc.with_values({"reference": {"rate": 0.5}})
    assert s.get("reference.kind") == "arc" and s.get("reference.rate") == 0.5
    # a document (or a dict) without the kind takes the default kind, and says so when it fails
    with pytest.raises(ValueError, match=r'unknown field `kx`.*no kind given: kind = "riccati" assumed'):
        nhtrack.Scenario.from_toml_str("[planner]\nkx = 5.0\n")
    # errors elsewhere in such a document keep their line
    with pytest.raises(ValueError, match="line 4"):
        nhtrack.Scenario.from_toml_str('[reference]\nradius = 3.0\n[robot]\nmass = "x"\n')


def test_numpy_bools_are_not_numbers():
    with pytest.raises(ValueError, match="robot.mass"):
        nhtrack.Scenario.paper().with_values({"robot.mass": np.True_})
    with pytest.raises(TypeError, match="mass must be a real number"):
        nhtrack.Simulator(mass=np.True_)


def test_grid_and_sample_inputs():
    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.01})
    points, _ = nhtrack.batch.sweep_scenarios(base, grid={"initial.q": [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
                                                           "robot.mass": np.array([1.0, 2.0])})
    assert len(points) == 4
    with pytest.raises(ValueError, match="list of values"):
        nhtrack.batch.sweep_scenarios(base, grid={"robot.mass": np.array(1.0)})
    points, _ = nhtrack.batch.sweep_scenarios(base, sample={"robot.mass": (np.int64(1), np.float64(2.0))}, n=3)
    assert all(1.0 <= p["robot.mass"] <= 2.0 for p in points)
    with pytest.raises(ValueError, match="expected"):
        nhtrack.batch.sweep_scenarios(base, sample={"robot.mass": (True, 3)}, n=3)


def test_big_integers_and_foreign_dtypes_in_scenario_values():
    # an int beyond i64 is a number for a float key, and a named type error for an integer key
    assert nhtrack.Scenario.paper().with_values({"robot.mass": 2**70}).get("robot.mass") == float(2**70)
    with pytest.raises(ValueError, match="simulation.seed"):
        nhtrack.Scenario.paper().with_values({"simulation.seed": 2**70})

    class Foreign:  # an array-like of another library: a dtype that is not numpy's
        dtype = "float64"

        def __float__(self):
            return 2.0

    assert nhtrack.Scenario.paper().with_values({"robot.mass": Foreign()}).get("robot.mass") == 2.0


def test_the_command_line_reports_a_wrongly_typed_setting_without_a_traceback(tmp_path):
    spec = tmp_path / "sweep.toml"
    spec.write_text(f'base = "{(ROOT / "scenarios" / "paper.toml").as_posix()}"\nthreads = 1.5\n'
                    '[grid]\n"robot.mass" = [1.0]\n')
    proc = subprocess.run([sys.executable, "-m", "nhtrack", "sweep", str(spec), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "threads" in proc.stderr, proc.stderr


def test_a_divergence_suggests_a_smaller_step_and_the_suggestion_works():
    # far from the circle, the first transient is too fast for dt = 1e-3 but not for 1e-4
    with pytest.raises(nhtrack.DivergenceError, match="a smaller step may help"):
        nhtrack.Simulator(q0=[20.0, 0.0, 0.0]).run(t_end=2.0, dt=1e-3)
    tr = nhtrack.Simulator(q0=[20.0, 0.0, 0.0]).run(t_end=2.0, dt=1e-4, log_every=100)
    assert np.isfinite(tr.q).all() and tr.t[-1] == 2.0
