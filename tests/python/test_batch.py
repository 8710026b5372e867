"""Batch and sweeps: identical to one-by-one runs, named errors, grids, sampling, CLI."""

import importlib.util
import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import nhtrack

ROOT = Path(__file__).resolve().parents[2]


def scenarios(n=6, t_end=2.0):
    base = nhtrack.Scenario.paper()
    return [
        base.with_values({
            "robot.mass": 0.5 + 0.3 * i,
            "robot.disturbance.noise_amplitude": [0.2, 0.1],
            "simulation.seed": i,
            "simulation.t_end": t_end,
            "simulation.log_every": 10,
        })
        for i in range(n)
    ]


def test_batch_is_bit_identical_to_one_by_one_for_any_thread_count():
    ss = scenarios()
    one_by_one = [nhtrack.metrics(nhtrack.run_scenario(s)) for s in ss]
    for threads in (1, 2, None):
        table = nhtrack.run_batch(ss, threads=threads, keep="full")
        assert table.rows == len(ss)
        for i, m in enumerate(one_by_one):
            assert table["position_rms"][i] == m.position.rms
            assert table["control_energy"][i] == m.control_energy
            ts = m.settling_time[0.1]  # None (never settled) is NaN in the table
            assert (np.isnan(table["settling_0.1"][i]) and ts is None) or table["settling_0.1"][i] == ts
        traj = table.trajectories
        assert np.array_equal(traj[3].q, nhtrack.run_scenario(ss[3]).q)
    assert not table["diverged"].any()


def test_bad_scenario_is_named_by_index():
    ss = scenarios()
    # one validation, at construction: a bad value never makes a Scenario, so a batch cannot
    # hold one (in Rust, where a Scenario's fields can be set directly, the batch names it by
    # index: tests/batch.rs)
    with pytest.raises(ValueError, match=r"^robot\.mass must be > 0, got -2.0"):
        ss[4].with_values({"robot.mass": -2.0})
    with pytest.raises(TypeError, match=r"scenarios\[1\]"):
        nhtrack.run_batch([ss[0], "not a scenario"])
    with pytest.raises(ValueError, match="threads"):
        nhtrack.run_batch(ss, threads=0)
    # each thread is an operating-system thread: far more than a machine has is refused
    with pytest.raises(ValueError, match=r"^threads: at most 1024, got 1025"):
        nhtrack.run_batch(ss, threads=1025)


def test_decimated_trajectories():
    table = nhtrack.run_batch(scenarios(2), keep="decimated", stride=5)
    full = nhtrack.run_scenario(scenarios(2)[1])
    dec = table.trajectories[1]
    assert np.array_equal(dec.q, full.q[::5])
    assert table.arrays["q"].shape == (2, len(dec), 3)
    assert np.array_equal(table.arrays["q"][1], dec.q)


def test_divergence_is_a_flag_not_an_exception():
    ss = scenarios(3)
    ss[1] = ss[1].with_values({"controller.k1": 1e6, "simulation.dt": 1e-2})
    table = nhtrack.run_batch(ss)
    assert list(table["diverged"]) == [False, True, False]
    assert np.isfinite(table["diverged_at"][1]) and np.isnan(table["diverged_at"][0])


def test_grid_sweep_covers_every_combination():
    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 1.0, "simulation.log_every": 100})
    table = nhtrack.sweep(base, grid={"robot.mass": [0.5, 1.0, 2.0], "controller.k1": [5.0, 10.0]})
    assert table.rows == 6
    pairs = set(zip(table["robot.mass"], table["controller.k1"]))
    assert pairs == {(m, k) for m in (0.5, 1.0, 2.0) for k in (5.0, 10.0)}
    i = int(np.flatnonzero((table["robot.mass"] == 2.0) & (table["controller.k1"] == 5.0))[0])
    direct = nhtrack.metrics(nhtrack.run_scenario(base.with_values({"robot.mass": 2.0, "controller.k1": 5.0})))
    assert table["position_rms"][i] == direct.position.rms


def test_random_sweep_is_seeded_and_in_range():
    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.5, "simulation.log_every": 100})
    a = nhtrack.sweep(base, sample={"robot.mass": (0.5, 4.0), "controller.kind": {"choices": ["neural", "robust"]}},
                      n=12, seed=3)
    b = nhtrack.sweep(base, sample={"robot.mass": (0.5, 4.0), "controller.kind": {"choices": ["neural", "robust"]}},
                      n=12, seed=3)
    assert np.array_equal(a["robot.mass"], b["robot.mass"]) and np.array_equal(a["position_rms"], b["position_rms"])
    assert ((a["robot.mass"] >= 0.5) & (a["robot.mass"] <= 4.0)).all()
    assert set(a["controller.kind"]) <= {"neural", "robust"}
    with pytest.raises(ValueError, match="exactly one"):
        nhtrack.sweep(base)
    with pytest.raises(ValueError, match="n must be"):
        nhtrack.sweep(base, sample={"robot.mass": (1, 2)})


def test_table_to_pandas_when_available():
    pd = pytest.importorskip("pandas")
    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.2})
    df = nhtrack.sweep(base, grid={"robot.mass": [0.5, 1.0]}).to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 2


def test_ctrl_c_stops_a_long_batch():
    import _thread

    long = [nhtrack.Scenario.paper().with_values({"simulation.t_end": 200.0, "simulation.log_every": 1000})
            for _ in range(64)]
    timer = threading.Timer(0.5, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        nhtrack.run_batch(long, threads=2)
    timer.cancel()
    assert time.perf_counter() - start < 20.0


def test_progress_callback_reaches_the_total():
    seen = []
    from nhtrack import _core

    _core.run_batch(scenarios(4, 0.5), None, "metrics", None, [0.1], lambda d, n: seen.append((d, n)))
    assert seen[-1] == (4, 4)


def test_cli_sweep_writes_csv_npz_and_heatmap(tmp_path):
    spec = tmp_path / "sweep.toml"
    spec.write_text(
        f'base = "{(ROOT / "scenarios" / "paper.toml").as_posix()}"\n'
        'metric = "position_rms"\n'
        '[grid]\n"robot.mass" = [0.5, 2.0]\n"robot.inertia" = [0.5, 2.0]\n'
    )
    proc = subprocess.run([sys.executable, "-m", "nhtrack", "sweep", str(spec), "--out", str(tmp_path / "o"),
                           "--quiet"], capture_output=True, text=True, check=True)
    data = np.load(tmp_path / "o" / "results.npz")
    assert data["robot.mass"].shape == (4,) and np.isfinite(data["position_rms"]).all()
    lines = (tmp_path / "o" / "results.csv").read_text().splitlines()
    assert len(lines) == 5 and lines[0].startswith("robot.mass,robot.inertia,")
    assert (tmp_path / "o" / "sweep.png").read_bytes()[:4] == b"\x89PNG"
    assert "runs/s" in proc.stdout


def test_cli_sweep_rejects_unknown_keys(tmp_path):
    spec = tmp_path / "bad.toml"
    spec.write_text('metrik = "x"\n[grid]\n"robot.mass" = [1.0]\n')
    proc = subprocess.run([sys.executable, "-m", "nhtrack", "sweep", str(spec), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "metrik" in proc.stderr


def test_dask_engine_matches_local():
    pytest.importorskip("dask.distributed")
    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 1.0, "simulation.log_every": 100})
    grid = {"robot.mass": [0.5, 1.0, 2.0], "robot.inertia": [0.5, 1.5]}
    local = nhtrack.sweep(base, grid=grid)
    remote = nhtrack.sweep(base, grid=grid, engine="dask", chunk=2)
    # chunks of 6: each worker puts its chunk in lanes (or not): the same numbers
    lanes = nhtrack.sweep(base, grid=grid, engine="dask", chunk=6, lanes=4)
    for k in local:
        assert np.array_equal(np.asarray(local[k]), np.asarray(remote[k]), equal_nan=True), k
        assert np.array_equal(np.asarray(local[k]), np.asarray(lanes[k]), equal_nan=True), k


def test_the_dask_engine_refuses_bad_lanes_before_any_work():
    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.05})
    with pytest.raises(ValueError, match="lanes"):
        nhtrack.sweep(base, grid={"robot.mass": [0.5]}, engine="dask", lanes="fast")
    with pytest.raises(TypeError, match="lanes"):
        nhtrack.sweep(base, grid={"robot.mass": [0.5]}, engine="dask", lanes=4.0)


def test_a_batch_on_every_core_starts_no_more_threads_than_runs_and_leaves_none(tmp_path):
    # RAYON_NUM_THREADS=16 stands for a 16-core machine; one run needs one thread, and the
    # batch must not leave rayon's global pool of 16 behind (it once counted the cores by
    # starting that pool, then started a second pool of 16)
    code = """
import threading, time, nhtrack
def count():
    for line in open("/proc/self/status"):
        if line.startswith("Threads:"):
            return int(line.split()[1])
base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 1.0})
before, most, stop = count(), [0], threading.Event()
def watch():
    while not stop.is_set():
        most[0] = max(most[0], count())
        time.sleep(0.0005)
w = threading.Thread(target=watch)
w.start()
for lanes in ("off", "auto"):
    nhtrack.run_batch([base], threads=None, lanes=lanes)
stop.set()
w.join()
for _ in range(200):  # the pool's thread ends soon after the batch
    if count() <= before:
        break
    time.sleep(0.01)
print(before, most[0], count())
"""
    env = {**__import__("os").environ, "RAYON_NUM_THREADS": "16"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    before, most, after = (int(x) for x in out.stdout.split())
    # the watcher above, the batch's worker (the calling thread polls Ctrl-C) and one pool
    # thread; before the fix, 35
    assert most <= before + 3, out.stdout
    assert after <= before, out.stdout


def test_scenarios_must_be_a_list_of_scenarios():
    base = nhtrack.Scenario.paper()
    with pytest.raises(TypeError, match=r"^scenarios must be a list of nhtrack.Scenario, got one Scenario"):
        nhtrack.run_batch(base)
    with pytest.raises(TypeError, match=r"^scenarios must be a list of nhtrack.Scenario, got NoneType"):
        nhtrack.run_batch(None)


def test_the_dask_engine_names_bad_input_and_an_empty_batch_starts_no_cluster(monkeypatch):
    pytest.importorskip("dask.distributed")
    from nhtrack.dask_engine import run_batch_dask

    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.05})
    with pytest.raises(TypeError, match=r"^scenarios\[1\]: expected nhtrack.Scenario, got dict"):
        run_batch_dask([base, {"robot.mass": 1}])
    for chunk, error in ((2.5, TypeError), ("4", TypeError), (True, TypeError), (0, ValueError)):
        with pytest.raises(error, match="^chunk must be"):
            run_batch_dask([base], chunk=chunk)
    with pytest.raises(TypeError, match="^scenarios must be a list"):
        run_batch_dask(None)
    # no scenario: the local batch's empty table, and no cluster is started (one would fail)
    import dask.distributed

    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was started for an empty batch")

    monkeypatch.setattr(dask.distributed, "LocalCluster", no_cluster)
    empty, local = run_batch_dask([]), nhtrack.run_batch([])
    assert empty.rows == 0 and list(empty) == list(local) and len(local) > 20


def test_a_sweep_refuses_the_other_engines_settings():
    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.05})
    grid = {"robot.mass": [0.5, 1.0]}
    for kwargs, text in (({"engine": "dask", "threads": 0}, "^threads: applies to engine='local'"),
                         ({"engine": "dask", "threads": 2}, "^threads: applies to engine='local'"),
                         ({"chunk": 0}, "^chunk: applies to engine='dask'"),
                         ({"scheduler": "tcp://127.0.0.1:1"}, "^scheduler: applies to engine='dask'"),
                         ({"n": 5}, "^n: the number of random points applies to sample= only"),
                         ({"seed": -1}, "^seed must be >= 0, got -1")):
        with pytest.raises(ValueError, match=text):
            nhtrack.sweep(base, grid=grid, **kwargs)
    for seed in (1.5, "x", True, None):
        with pytest.raises(TypeError, match="^seed must be an integer"):
            nhtrack.sweep(base, sample={"robot.mass": (0.5, 1.0)}, n=2, seed=seed)


def test_the_cli_sets_the_lanes_of_a_sweep_and_of_the_ablation(tmp_path):
    spec = tmp_path / "s.toml"
    # a local sweep reads no chunk (the Dask engine's), even a bad one; "4" is a width too
    spec.write_text('lanes = "4"\nchunk = "four"\n[grid]\n"robot.mass" = [0.5, 0.6, 0.7, 0.8]\n'
                    '"simulation.t_end" = [0.2]\n')
    tables = {}
    for lanes in (None, "off", "auto"):
        out = tmp_path / f"o{lanes}"
        cmd = [sys.executable, "-m", "nhtrack", "sweep", str(spec), "--out", str(out), "--quiet"]
        proc = subprocess.run(cmd + ([] if lanes is None else ["--lanes", lanes]), capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        tables[lanes] = (out / "results.csv").read_text()
    assert tables[None] == tables["off"] == tables["auto"]
    bad = subprocess.run([sys.executable, "-m", "nhtrack", "sweep", str(spec), "--out", str(tmp_path / "b"),
                          "--lanes", "3"], capture_output=True, text=True)
    assert bad.returncode == 2 and "--lanes" in bad.stderr
    spec.write_text('lanes = "fast"\n[grid]\n"robot.mass" = [0.5]\n')
    bad = subprocess.run([sys.executable, "-m", "nhtrack", "sweep", str(spec), "--out", str(tmp_path / "b")],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "lanes" in bad.stderr
    from nhtrack.ablation import run_ablation

    with pytest.raises(ValueError, match="lanes"):
        run_ablation(tmp_path / "ab", quick=True, progress=False, lanes="fast")
    with pytest.raises(ValueError, match="threads"):
        run_ablation(tmp_path / "ab", quick=True, progress=False, threads=0)
    assert not (tmp_path / "ab").exists()  # refused before anything is written


def test_scenarios_and_simulators_pickle():
    import pickle

    s = scenarios(1)[0]
    assert pickle.loads(pickle.dumps(s)) == s
    assert json.dumps(s.to_dict())
    sim = nhtrack.Simulator(s)
    sim.run(t_end=0.5)
    copy = pickle.loads(pickle.dumps(sim))
    assert copy.time == sim.time and copy.scenario == sim.scenario
    assert np.array_equal(copy.state.q, sim.state.q) and np.array_equal(copy.state.weights, sim.state.weights)
    a, b = sim.run(t_end=1.0), copy.run(t_end=1.0)
    assert np.array_equal(a.q, b.q)


def test_a_sweep_over_gains_per_channel_or_poses_keeps_the_values_and_plots(tmp_path):
    base = nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.2})
    table = nhtrack.sweep(base, grid={"controller.k1": [[10.0, 1.0], [10.0, 2.0], 5.0]})
    assert list(table["controller.k1"]) == [[10.0, 1.0], [10.0, 2.0], 5.0]
    alone = nhtrack.run_scenario(base.with_values({"controller.k1": [10.0, 2.0]}))
    assert table["position_rms"][1] == nhtrack.metrics(alone).position.rms
    if importlib.util.find_spec("pandas"):
        assert len(table.to_pandas()) == 3
    spec = tmp_path / "sweep.toml"
    spec.write_text(
        f'base = "{(ROOT / "scenarios" / "paper.toml").as_posix()}"\n'
        '[grid]\n"controller.k1" = [[10.0, 1.0], [10.0, 5.0]]\n"initial.q" = [[0.0, -2.0, 0.0], [0.0, -1.5, 0.0]]\n'
    )
    subprocess.run([sys.executable, "-m", "nhtrack", "sweep", str(spec), "--out", str(tmp_path / "o"), "--quiet"],
                   capture_output=True, text=True, check=True)
    assert (tmp_path / "o" / "sweep.png").read_bytes()[:4] == b"\x89PNG"
    assert len((tmp_path / "o" / "results.csv").read_text().splitlines()) == 5


def test_the_shipped_sweep_runs_by_name_outside_a_checkout(tmp_path):
    # from a folder with no sweeps/ in it: the name finds the file shipped in the package
    listing = subprocess.run([sys.executable, "-m", "nhtrack", "scenarios"], cwd=tmp_path,
                             capture_output=True, text=True, check=True).stdout
    assert "mass_inertia" in listing and "sweep NAME" in listing
    proc = subprocess.run([sys.executable, "-m", "nhtrack", "sweep", "mass_inertia", "--out", "o", "--quiet"],
                          cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    rows = np.load(tmp_path / "o" / "results.npz")
    assert sorted(set(rows["robot.mass"].tolist())) == [0.5, 1.0, 2.0, 4.0] and len(rows["robot.mass"]) == 16
    assert np.isfinite(rows["position_rms"]).all()
    bad = subprocess.run([sys.executable, "-m", "nhtrack", "sweep", "no_such_sweep", "--out", "o"],
                         cwd=tmp_path, capture_output=True, text=True)
    assert bad.returncode == 2 and "no shipped sweep of that name (shipped: mass_inertia)" in bad.stderr
