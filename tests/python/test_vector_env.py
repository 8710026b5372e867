"""TrackingVectorEnv: N robots in one call, each sub-env the single TrackingEnv bit for bit."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import nhtrack  # noqa: E402
from nhtrack.gym import ENV_ID, TrackingEnv, TrackingVectorEnv  # noqa: E402


def short(name, t_end):
    s = nhtrack.Scenario.from_toml(name) if name else nhtrack.Scenario.paper()
    return s.with_values({"simulation.t_end": t_end})


@pytest.mark.parametrize("name", [None, "uncertain_robot", "car_lane_change"])
def test_each_sub_env_is_the_single_env_bit_for_bit(name):
    # episodes of 40 steps and 100 steps: truncations, autoresets, new noise seeds per episode
    scenario = short(name, 0.04)
    n = 5  # the unicycles: one pass of four lanes, one robot left over
    kwargs = dict(initial_noise=0.05, max_error=5.0)
    vec = TrackingVectorEnv(n, scenario, **kwargs)
    ref = gymnasium.vector.SyncVectorEnv([lambda: TrackingEnv(scenario, **kwargs) for _ in range(n)])
    obs_v, info_v = vec.reset(seed=7)
    obs_r, info_r = ref.reset(seed=7)
    np.testing.assert_array_equal(obs_v, obs_r)
    np.testing.assert_array_equal(info_v["q"], info_r["q"])
    rng = np.random.default_rng(0)
    limit = vec.template.torque_limit
    dones = 0
    for _ in range(100):
        a = rng.uniform(-0.3 * limit, 0.3 * limit, (n, 2))
        out_v, out_r = vec.step(a), ref.step(a)
        for name_, x, y in zip(("obs", "reward", "terminated", "truncated"), out_v[:4], out_r[:4]):
            np.testing.assert_array_equal(x, y, err_msg=name_)
        for key in ("time", "q", "position_error", "diverged"):
            np.testing.assert_array_equal(out_v[4][key], out_r[4][key], err_msg=key)
        dones += int((out_v[2] | out_v[3]).sum())
    assert dones >= 2 * n  # the episodes ended and restarted
    assert vec.observation_space.shape == (n, 8 if name == "car_lane_change" else 7)


def test_a_diverging_sub_env_terminates_alone_and_restarts():
    vec = TrackingVectorEnv(4, short(None, 1.0), torque_limit=1e6)
    vec.reset(seed=0)
    a = np.zeros((4, 2))
    a[2] = [1e6, 1e6]  # drives off: past max_error within milliseconds
    terminated = np.zeros(4, dtype=bool)
    for _ in range(300):
        obs, reward, terminated, truncated, info = vec.step(a)
        if terminated[2]:
            break
    assert terminated.tolist() == [False, False, True, False]
    assert np.isfinite(obs).all()
    obs, reward, terminated, truncated, info = vec.step(np.zeros((4, 2)))
    assert reward[2] == 0.0 and not terminated.any()  # the next step restarted it
    assert info["time"][2] == 0.0 and info["time"][0] > 0.0


def test_make_vec_and_bad_input():
    env = gymnasium.make_vec(ENV_ID, num_envs=5, vectorization_mode="vector_entry_point")
    obs, _ = env.reset(seed=1)
    assert obs.shape == (5, 7)
    vec = TrackingVectorEnv(2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 2\), got \(2,\)"):
        vec.step(np.zeros(2))
    with pytest.raises(ValueError, match=r"actions\[1, 0\] must be finite"):
        vec.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    with pytest.raises(ValueError, match="num_envs must be >= 1"):
        TrackingVectorEnv(0)
    with pytest.raises(TypeError, match="num_envs must be an integer"):
        TrackingVectorEnv(2.0)
    with pytest.raises(ValueError, match="seed: a list of num_envs = 2 seeds, got 3"):
        vec.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="max_error"):
        TrackingVectorEnv(2, max_error=-1.0)


def test_plant_batch_errors_name_the_argument():
    b = nhtrack.PlantBatch(num_envs=2)
    with pytest.raises(ValueError, match=r"tau must have shape \(2, 2\)"):
        b.step(np.zeros((3, 2)), 1e-3)
    with pytest.raises(ValueError, match=r"^tau\[0, 1\]"):
        b.step(np.array([[0.0, np.inf], [0.0, 0.0]]), 1e-3)
    with pytest.raises(ValueError, match="^dt"):
        b.step(np.zeros((2, 2)), -1.0)
    with pytest.raises(ValueError, match=r"out must be a C-contiguous float64 array of shape \(2, 7\)"):
        b.observe(np.zeros((2, 8)), np.zeros(2))
    with pytest.raises(IndexError, match="index 2: the batch has 2 robots"):
        b.reset_env(2, 0)
    with pytest.raises(ValueError, match="seeds must have num_envs = 2 entries"):
        nhtrack.PlantBatch(num_envs=2, seeds=[1])
    with pytest.raises(MemoryError, match="^num_envs: 1000000000000 robots would need"):
        nhtrack.PlantBatch(num_envs=10**12)
    with pytest.raises(ValueError, match="^q must have length 3"):
        b.reset_env(0, 1, q=[0.0, 0.0])
    # a robot of the batch is the Plant of the same seed, bit for bit
    p = nhtrack.Plant(nhtrack.Scenario.paper().with_values({"simulation.seed": 11}))
    b = nhtrack.PlantBatch(num_envs=3, seeds=[5, 11, 6])
    tau = np.array([[1.0, -1.0], [0.5, 2.0], [0.0, 0.0]])
    for _ in range(50):
        b.step(tau, 1e-3, 2)
        p.step(tau[1], 1e-3, 2)
    q, v = b.states()
    np.testing.assert_array_equal(q[1], p.state[0])
    np.testing.assert_array_equal(v[1], p.state[1])


def test_inputs_that_alias_the_outputs_and_odd_dtypes_are_fine_or_named():
    env = TrackingVectorEnv(1, copy=False)
    obs, info = env.reset(seed=0)
    env.step(obs[:, :2])  # a view of the batch's own output array: copied, not a clash
    env.step(info["q"][:, :2].astype(np.float32))
    env.step([[0, 0]])  # a list of ints
    b = nhtrack.PlantBatch(num_envs=3)
    b.set_task(100, 1e-3, 1, [1, 0.1, 1e-4], 10, 100)
    o = b.outputs()
    b.step_task(np.zeros((3, 2)), o["truncated"])  # last step's flags as the fresh mask
    o["obs"].flags.writeable = False
    with pytest.raises(ValueError, match="must stay writeable"):
        b.step_task(np.zeros((3, 2)), np.zeros(3, dtype=bool))
    with pytest.raises(ValueError, match=r"^tau must have shape \(3, 2\), got \(2,\)"):
        b.step(np.zeros(2), 1e-3)
    with pytest.raises(ValueError, match=r"^out must be a C-contiguous float64 array of shape \(3, 7\)"):
        b.observe(np.zeros((3, 7), dtype=np.float32), np.zeros(3))
    with pytest.raises(ValueError, match=r"seeds\[2\] must be an integer in \[0, 2\*\*64\)"):
        nhtrack.PlantBatch(num_envs=3, seeds=[1, 2, -3])
    with pytest.raises(ValueError, match="^seed must be an integer in"):
        b.reset_env(0, -1)
    with pytest.raises(ValueError, match="^substeps must be >= 1"):
        b.set_task(100, 1e-3, -1, [1, 0.1, 1e-4], 10, 100)
    with pytest.raises(ValueError, match="^weights must be 3 numbers, got 2"):
        b.set_task(100, 1e-3, 1, [1, 0.1], 10, 100)
    with pytest.raises(TypeError, match="^i must be an integer"):
        b.reset_env(True, 0)


def test_a_rejected_step_changes_nothing_and_an_ignored_action_may_be_anything():
    kw = dict(max_error=1e-6, initial_noise=0.5)  # every step terminates: always autoresetting
    a, b = TrackingVectorEnv(2, **kw), TrackingVectorEnv(2, **kw)
    for env in (a, b):
        env.reset(seed=0)
        env.step(np.zeros((2, 2)))
    a.step([[np.nan, 0.0], [np.inf, 0.0]])  # both restart this step: their actions are ignored
    b.step(np.zeros((2, 2)))
    a.reset(seed=3), b.reset(seed=3)
    a.step(np.zeros((2, 2))), b.step(np.zeros((2, 2)))
    c = TrackingVectorEnv(2, max_error=10.0)
    c.reset(seed=0)
    before = c.batch.states()[0].copy()
    with pytest.raises(ValueError, match=r"actions\[1, 0\] must be finite"):
        c.step([[0.0, 0.0], [np.nan, 0.0]])
    np.testing.assert_array_equal(c.batch.states()[0], before)
    with pytest.raises(ValueError, match=r"^seed\[1\] must be >= 0"):
        c.reset(seed=[0, -1])
    with pytest.raises(TypeError, match="^seed must be an integer"):
        c.reset(seed=1.5)
    np.testing.assert_array_equal(c.batch.states()[0], before)  # nothing was reset


def test_the_vector_env_pickles_and_continues_bit_for_bit():
    import pickle

    env = TrackingVectorEnv(3, nhtrack.Scenario.from_toml("uncertain_robot"), initial_noise=0.1)
    env.reset(seed=5)
    rng = np.random.default_rng(2)
    for _ in range(20):
        env.step(rng.uniform(-1, 1, (3, 2)))
    twin = pickle.loads(pickle.dumps(env))
    for _ in range(30):
        act = rng.uniform(-1, 1, (3, 2))
        for x, y in zip(env.step(act)[:4], twin.step(act)[:4]):
            np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(twin.batch.seeds, env.batch.seeds)


@pytest.mark.parametrize("name", [None, "uncertain_robot"])
def test_every_lanes_value_gives_the_same_episodes(name):
    # 11 robots: passes of 4 or 8 and robots left over; restarts, noise and one divergence
    n = 11
    scenario = short(name, 0.05)
    envs = {lanes: TrackingVectorEnv(n, scenario, initial_noise=0.1, torque_limit=1e6, lanes=lanes)
            for lanes in ("off", "auto", 1, 4, 8)}
    first = {k: e.reset(seed=3)[0] for k, e in envs.items()}
    for k in envs:
        np.testing.assert_array_equal(first[k], first["off"])
    rng = np.random.default_rng(1)
    diverged = 0
    for step in range(120):
        a = rng.uniform(-2.0, 2.0, (n, 2))
        a[6] = 1e6 if step < 60 else 0.0  # robot 6 drives off and restarts
        outs = {k: e.step(a) for k, e in envs.items()}
        want = outs["off"]
        for k, got in outs.items():
            for part, x, y in zip(("obs", "reward", "terminated", "truncated"), got[:4], want[:4]):
                np.testing.assert_array_equal(x, y, err_msg=f"{part}, lanes={k}, step {step}")
            for key in ("time", "q", "position_error", "diverged"):
                np.testing.assert_array_equal(got[4][key], want[4][key], err_msg=f"{key}, lanes={k}")
        diverged += int(want[2][6])
    if name is None:  # (the uncertain robot's torque limit keeps it within max_error)
        assert diverged >= 1  # robot 6 terminated at least once
    # the observation against an independent computation (numpy's trig and hypot)
    obs, _, _, _, info = outs["auto"]
    q = envs["auto"].batch.states()[0]
    qd = np.stack([2.0 * np.sin(info["time"]), -2.0 * np.cos(info["time"]), info["time"]], axis=1)
    e = qd[:, :2] - q[:, :2]
    c, s = np.cos(qd[:, 2]), np.sin(qd[:, 2])
    along, across = c * e[:, 0] + s * e[:, 1], -s * e[:, 0] + c * e[:, 1]
    heading = np.arctan2(np.sin(qd[:, 2] - q[:, 2]), np.cos(qd[:, 2] - q[:, 2]))
    live = ~info["diverged"]
    if name is None:  # the paper's sensors are exact: the observation is of the true state
        np.testing.assert_allclose(obs[live, 0], along[live], atol=1e-12)
        np.testing.assert_allclose(obs[live, 1], across[live], atol=1e-12)
        np.testing.assert_allclose(obs[live, 2], heading[live], atol=1e-12)
    np.testing.assert_allclose(info["position_error"], np.hypot(obs[:, 0], obs[:, 1]), rtol=1e-15)


def test_bad_lanes_are_named():
    with pytest.raises(ValueError, match="lanes"):
        TrackingVectorEnv(2, lanes=3)
    with pytest.raises(ValueError, match="lanes"):
        TrackingVectorEnv(2, lanes="fast")
    with pytest.raises(TypeError, match="lanes"):
        TrackingVectorEnv(2, lanes=4.0)
    b = nhtrack.PlantBatch(num_envs=2)
    with pytest.raises(ValueError, match="lanes"):
        b.step(np.zeros((2, 2)), 1e-3, lanes=16)
    assert b.states()[0].tolist() == nhtrack.PlantBatch(num_envs=2).states()[0].tolist()


def test_the_tracking_observation_is_written_out_and_names_bad_input():
    obs, p = nhtrack._core.tracking_observation([1.0, 2.0, 0.5], [0.3, 0.1], [0.0, 0.0, 7.0], [2.0, 1.0])
    c, s = np.cos(7.0), np.sin(7.0)
    np.testing.assert_allclose(obs[:2], [c * -1.0 + s * -2.0, -s * -1.0 + c * -2.0], atol=1e-15)
    assert obs[2] == pytest.approx(7.0 - 0.5 - 2 * np.pi, abs=1e-15)  # wrapped into (-pi, pi]
    assert obs[3:].tolist() == [0.3, 0.1, 2.0, 1.0]
    assert p == pytest.approx(np.hypot(obs[0], obs[1]), rel=1e-15)
    assert nhtrack._core.tracking_observation([0, 0, -np.pi], [0, 0], [0, 0, 0], [0, 0])[0][2] == np.pi
    car, _ = nhtrack._core.tracking_observation([0, 0, 0, 0.1], [0, 0], [0, 0, 0, 0.3], [1, 0])
    assert car.shape == (8,) and car[3] == pytest.approx(0.2)
    with pytest.raises(ValueError, match="qd"):
        nhtrack._core.tracking_observation([0, 0, 0], [0, 0], [0, 0, 0, 0], [0, 0])
    with pytest.raises(ValueError, match="vd"):
        nhtrack._core.tracking_observation([0, 0, 0], [0, 0], [0, 0, 0], [0])
    with pytest.raises(ValueError, match="q must have 3"):
        nhtrack._core.tracking_observation([0, 0], [0, 0], [0, 0], [0, 0])


def test_the_heading_error_is_itself_inside_and_stays_in_the_interval_outside():
    def heading(h):
        return nhtrack._core.tracking_observation([0.0, 0.0, 0.0], [0, 0], [0.0, 0.0, h], [0, 0])[0][2]

    inside = float(np.nextafter(-np.pi, 0.0))
    assert heading(inside) == inside and heading(np.pi) == np.pi and heading(-np.pi) == np.pi
    for h in [13 * np.pi, -5 * np.pi + 1e-15, -41 * np.pi, 40 * np.pi + 1e-12, 1e6, 123.4]:
        w = heading(h)
        assert -np.pi < w <= np.pi, h
        assert abs(w - np.arctan2(np.sin(h), np.cos(h))) < 1e-15 or abs(abs(w) - np.pi) < 1e-15, h


def test_a_step_reads_only_the_rows_of_the_robots_it_steps():
    b = nhtrack.PlantBatch(num_envs=3)
    tau = np.zeros((3, 2))
    tau[1] = np.nan
    b.step(tau, 1e-3, active=np.array([True, False, True]))
    assert b.states()[0][1].tolist() == nhtrack.PlantBatch(num_envs=3).states()[0][1].tolist()
    with pytest.raises(ValueError, match=r"tau\[1, 0\]"):
        b.step(tau, 1e-3)


def test_any_layout_of_actions_gives_the_same_step_and_the_step_says_when_some_robot_is_done():
    rng = np.random.default_rng(4)
    actions = [rng.uniform(-3.0, 3.0, (5, 2)) for _ in range(30)]
    layouts = {
        "C": lambda a: np.ascontiguousarray(a),
        "Fortran": lambda a: np.asfortranarray(a),  # (5, 2) in column order: read by index
        "transposed view": lambda a: np.ascontiguousarray(a.T).T,
        "strided view": lambda a: np.repeat(a, 2, axis=1)[:, ::2],
        "list": lambda a: a.tolist(),
    }
    runs = {}
    for name, layout in layouts.items():
        b = nhtrack.PlantBatch(num_envs=5)
        b.set_task(100.0, 1e-3, 1, [1.0, 0.1, 1e-4], 10.0, 25)
        fresh = np.zeros(5, dtype=np.bool_)
        out = b.outputs()
        rows = []
        for a in actions:
            done = b.step_task(layout(a), fresh)
            # the return value is whether some robot is now terminated or truncated
            assert done == bool((out["terminated"] | out["truncated"]).any())
            rows.append((out["obs"].copy(), out["terminated"].copy(), out["truncated"].copy(), done))
        runs[name] = rows
    assert any(done for *_, done in runs["C"]) and not all(done for *_, done in runs["C"])
    for name, rows in runs.items():
        for (o, te, tr, d), (o0, te0, tr0, d0) in zip(rows, runs["C"]):
            np.testing.assert_array_equal(o, o0, err_msg=name)
            assert (te == te0).all() and (tr == tr0).all() and d == d0, name
    # the vector env the same way; shared=True returns the same arrays every step (in a new
    # info dict each time), copy=False the same observation array only
    envs = {name: TrackingVectorEnv(5, copy=False, shared=True) for name in ("C", "Fortran")}
    for env in envs.values():
        env.reset(seed=2)
    first = envs["C"].step(actions[0])
    second = envs["C"].step(actions[1])
    assert all(x is y for x, y in zip(first[:4], second[:4])) and first[4] is not second[4]
    assert all(first[4][k] is second[4][k] for k in first[4])
    unshared = TrackingVectorEnv(5, copy=False)
    unshared.reset(seed=2)
    first, second = unshared.step(actions[0]), unshared.step(actions[1])
    assert first[0] is second[0] and not any(x is y for x, y in zip(first[1:4], second[1:4]))
    assert not any(first[4][k] is second[4][k] for k in first[4])
    envs["Fortran"].step(np.asfortranarray(actions[0]))
    envs["Fortran"].step(np.asfortranarray(actions[1]))
    np.testing.assert_array_equal(envs["Fortran"].step(np.asfortranarray(actions[2]))[0],
                                  envs["C"].step(actions[2])[0])


def assert_same_info(a, b, where=""):
    """Two Gymnasium vector infos equal: the same keys, arrays equal, nested dicts and object
    arrays of observations compared entry by entry."""
    assert set(a) == set(b), (where, sorted(set(a) ^ set(b)))
    for key in a:
        x, y = a[key], b[key]
        if isinstance(x, dict):
            assert_same_info(x, y, f"{where}{key}.")
        elif x.dtype == object:
            assert [None if v is None else v.tolist() for v in x] == \
                   [None if v is None else v.tolist() for v in y], where + key
        else:
            assert x.dtype == y.dtype, (where + key, x.dtype, y.dtype)
            np.testing.assert_array_equal(x, y, err_msg=where + key)


@pytest.mark.parametrize("name", [None, "car_lane_change"])
def test_every_autoreset_mode_is_sync_vector_envs_bit_for_bit(name):
    from gymnasium.vector import AutoresetMode, SyncVectorEnv

    scenario = short(name, 0.03)  # episodes of 30 steps, some ended early by max_error
    n = 6
    kwargs = dict(initial_noise=0.3, max_error=3.62)
    for mode in (AutoresetMode.SAME_STEP, AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED):
        for copy in (True, False):
            vec = TrackingVectorEnv(n, scenario, copy=copy, autoreset_mode=mode.value, **kwargs)
            ref = SyncVectorEnv([lambda: TrackingEnv(scenario, **kwargs) for _ in range(n)],
                                autoreset_mode=mode)
            assert vec.metadata["autoreset_mode"] is mode
            assert TrackingVectorEnv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
            (obs_v, info_v), (obs_r, info_r) = vec.reset(seed=3), ref.reset(seed=3)
            np.testing.assert_array_equal(obs_v, obs_r)
            rng = np.random.default_rng(1)
            finals = partial = 0
            for step in range(90):
                a = rng.uniform(-40.0, 40.0, (n, 2))
                out_v, out_r = vec.step(a), ref.step(a)
                for label, x, y in zip(("obs", "reward", "terminated", "truncated"), out_v[:4], out_r[:4]):
                    np.testing.assert_array_equal(x, y, err_msg=f"{mode} {label} step {step}")
                info_v, info_r = out_v[4], out_r[4]
                if mode is AutoresetMode.SAME_STEP:
                    assert_same_info(info_v, info_r, f"{mode} step {step}: ")
                    finals += int("final_obs" in info_r)
                else:
                    for key in ("time", "q", "position_error", "diverged"):
                        np.testing.assert_array_equal(info_v[key], info_r[key], err_msg=key)
                done = out_r[2] | out_r[3]
                if mode is AutoresetMode.DISABLED and done.any():
                    with pytest.raises(ValueError, match="has terminated or truncated"):
                        vec.step(a)
                    (o_v, i_v), (o_r, i_r) = (vec.reset(seed=list(range(50 + step, 50 + step + n)),
                                                        options={"reset_mask": done}),
                                              ref.reset(seed=list(range(50 + step, 50 + step + n)),
                                                        options={"reset_mask": done.copy()}))
                    np.testing.assert_array_equal(o_v[done], o_r[done])
                    assert_same_info(i_v, i_r, f"{mode} partial reset at step {step}: ")
                    partial += 1
            assert finals >= 3 or mode is not AutoresetMode.SAME_STEP
            assert partial >= 3 or mode is not AutoresetMode.DISABLED
    # a partial reset in the next-step mode: sub-env 1 starts over, the others go on
    vec = TrackingVectorEnv(3, scenario, **kwargs)
    ref = SyncVectorEnv([lambda: TrackingEnv(scenario, **kwargs) for _ in range(3)])
    vec.reset(seed=0), ref.reset(seed=0)
    for _ in range(5):
        vec.step(np.ones((3, 2))), ref.step(np.ones((3, 2)))
    mask = np.array([False, True, False])
    o_v, i_v = vec.reset(seed=9, options={"reset_mask": mask})
    o_r, i_r = ref.reset(seed=9, options={"reset_mask": mask.copy()})
    np.testing.assert_array_equal(o_v, o_r)
    assert_same_info(i_v, i_r, "partial reset: ")  # zeros for the sub-envs not reset
    for _ in range(5):
        np.testing.assert_array_equal(vec.step(np.ones((3, 2)))[0], ref.step(np.ones((3, 2)))[0])


def test_bad_autoreset_modes_and_reset_masks_are_named():
    with pytest.raises(ValueError, match="autoreset_mode must be an AutoresetMode or one of 'NextStep'"):
        TrackingVectorEnv(2, autoreset_mode="same_step")
    env = TrackingVectorEnv(2)
    env.reset(seed=0)
    for mask, error, text in [([True, False], TypeError, "must be a numpy array"),
                              (np.ones(3, bool), ValueError, r"must have shape \(2,\)"),
                              (np.ones(2, int), TypeError, "must have dtype bool"),
                              (np.zeros(2, bool), ValueError, "must have at least one True")]:
        with pytest.raises(error, match=r"options\['reset_mask'\] " + text):
            env.reset(options={"reset_mask": mask})


def test_wrappers_that_add_to_info_work_with_shared_arrays():
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    scenario = short(None, 0.003)  # episodes of 3 steps
    for copy, shared in ((False, True), (False, False), (True, False)):
        env = RecordEpisodeStatistics(TrackingVectorEnv(2, scenario, max_error=4.0, copy=copy, shared=shared))
        env.reset(seed=0)
        ends = []
        for _ in range(10):
            *_, truncated, info = env.step(np.zeros((2, 2)))
            assert ("episode" in info) == bool(truncated.any())  # only where an episode ended
            ends.append(bool(truncated.any()))
        assert ends.count(True) == 2  # steps 3 and 7 (step 4 restarts)


def test_plant_batch_observe_writes_what_the_task_writes():
    b = nhtrack.PlantBatch(num_envs=3)
    b.set_task(100.0, 1e-3, 1, [1.0, 0.1, 1e-4], 10.0, 100)
    b.step_task(np.full((3, 2), 0.5), np.zeros(3, dtype=bool))
    out, times = np.empty((3, 7)), np.empty(3)
    b.observe(out, times)
    np.testing.assert_array_equal(out, b.outputs()["obs"])
    np.testing.assert_array_equal(times, b.outputs()["time"])
    with pytest.raises(ValueError, match=r"^out must be a C-contiguous float64 array of shape \(3, 7\)"):
        b.observe(np.empty((3, 7)).astype(">f8"), times)


def test_a_step_that_fails_after_its_restarts_does_not_restart_again():
    scenario = short(None, 0.005)  # episodes of 5 steps
    a, b = TrackingVectorEnv(2, scenario, copy=False), TrackingVectorEnv(2, scenario, copy=False)
    z = np.zeros((2, 2))
    for env in (a, b):
        env.reset(seed=1)
        for _ in range(5):
            *_, truncated, _ = env.step(z)
    assert truncated.all()
    obs = a._out["obs"]
    obs.flags.writeable = False
    with pytest.raises(ValueError, match="must stay writeable"):
        a.step(z)  # the sub-envs restarted before the batch refused its read-only output
    obs.flags.writeable = True
    for _ in range(7):
        x, y = a.step(z), b.step(z)
        np.testing.assert_array_equal(x[0], y[0])
        np.testing.assert_array_equal(x[1], y[1])
        np.testing.assert_array_equal(x[4]["time"], y[4]["time"])
    # a reset that fails leaves no sub-env marked fresh: the next step steps them all
    obs.flags.writeable = False
    with pytest.raises(ValueError, match="must stay writeable"):
        a.reset(seed=4)
    obs.flags.writeable = True
    *_, info = a.step(z)
    assert (info["time"] > 0).all()


def test_odd_action_arrays_and_the_two_checks_say_the_same():
    env = TrackingVectorEnv(2)
    env.reset(seed=0)
    buf = np.zeros(4 * 8 + 1, dtype=np.uint8)
    misaligned = np.frombuffer(buf.data, np.float64, count=4, offset=1).reshape(2, 2)
    assert not misaligned.flags.aligned and misaligned.flags.c_contiguous
    reference = TrackingVectorEnv(2)
    reference.reset(seed=0)
    np.testing.assert_array_equal(env.step(misaligned)[0], reference.step(np.zeros((2, 2)))[0])
    # real numbers of any type, in an object array: a fraction, a Python int past 2^63
    from fractions import Fraction

    held = np.array([[Fraction(1, 2), 0], [2**70, -1]], dtype=object)
    np.testing.assert_array_equal(env.step(held)[0], reference.step(np.array([[0.5, 0.0], [2.0**70, -1.0]]))[0])
    # the same messages whether a sub-env restarts in this step (checked in Python) or not
    restarting = TrackingVectorEnv(2, torque_limit=1e6)
    restarting.reset(seed=0)
    for _ in range(300):  # sub-env 0 driven off: it restarts in the next step, sub-env 1 goes on
        if restarting.step([[1e6, 1e6], [0.0, 0.0]])[2][0]:
            break
    assert restarting._pending and restarting._autoreset.tolist() == [True, False]
    for bad, error in [([[0.0, 0.0], [np.nan, 0.0]], ValueError), ([[0.0, 0.0], [0.0, -np.inf]], ValueError),
                       (None, TypeError), (3.0, ValueError), ("ab", TypeError), (np.zeros((2, 3)), ValueError),
                       (np.zeros((2, 2), complex), TypeError), (np.array([[0, None]] * 2, dtype=object), TypeError),
                       ([["1", "2"]] * 2, TypeError), (np.ma.masked_array(np.zeros((2, 2)), mask=True), TypeError)]:
        messages = []
        for e in (env, restarting):
            with pytest.raises(error) as caught:
                e.step(bad)
            messages.append(str(caught.value))
        assert messages[0] == messages[1], messages
        assert messages[0].startswith("actions"), messages


def test_the_vector_env_module_imports_first(tmp_path):
    import subprocess
    import sys

    code = "from nhtrack.vector_env import TrackingVectorEnv; print(TrackingVectorEnv(1).num_envs)"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 0 and run.stdout.strip() == "1", run.stderr


def test_copy_false_shares_the_observations_only_as_gymnasium_does():
    from gymnasium.vector import SyncVectorEnv

    scenario = short(None, 0.002)
    kept = {}
    for label, env in [("nhtrack", TrackingVectorEnv(2, scenario, copy=False)),
                       ("sync", SyncVectorEnv([lambda: TrackingEnv(scenario)] * 2, copy=False))]:
        env.reset(seed=0)
        kept[label] = [env.step(np.ones((2, 2))) for _ in range(3)]
    for (*a, ia), (*b, ib) in zip(kept["nhtrack"], kept["sync"]):
        for x, y in zip(a[1:], b[1:]):  # rewards and flags kept as they were in their step
            np.testing.assert_array_equal(x, y)
        for key in ("time", "q", "position_error", "diverged"):
            np.testing.assert_array_equal(ia[key], ib[key])
    assert any(t.any() for *_, t, _ in kept["nhtrack"])
    with pytest.raises(ValueError, match="shared=True returns the batch's own arrays"):
        TrackingVectorEnv(2, shared=True)
    with pytest.raises(TypeError, match="^shared must be a bool"):
        TrackingVectorEnv(2, copy=False, shared=1)


def test_plant_batch_results_are_new_arrays_equal_to_the_outputs():
    b = nhtrack.PlantBatch(num_envs=3)
    with pytest.raises(ValueError, match="no task"):
        b.results(True)
    b.set_task(100.0, 1e-3, 1, [1.0, 0.1, 1e-4], 10.0, 100)
    b.step_task(np.full((3, 2), 0.5), np.zeros(3, dtype=bool))
    out = b.outputs()
    for copy_obs in (True, False):
        obs, reward, terminated, truncated, info = b.results(copy_obs)
        assert (obs is out["obs"]) == (not copy_obs)
        for got, key in [(obs, "obs"), (reward, "reward"), (terminated, "terminated"), (truncated, "truncated"),
                         (info["time"], "time"), (info["q"], "q"), (info["position_error"], "position_error"),
                         (info["diverged"], "diverged")]:
            assert got.dtype == out[key].dtype and got.shape == out[key].shape, key
            np.testing.assert_array_equal(got, out[key])
            if key != "obs" or copy_obs:
                assert not np.shares_memory(got, out[key]), key
        assert all(info[f"_{k}"].dtype == np.bool_ and info[f"_{k}"].all() and info[f"_{k}"].shape == (3,)
                   for k in ("time", "q", "position_error", "diverged"))
