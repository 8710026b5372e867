"""The stubs match the compiled module (stubtest), the package type-checks (mypy, also
``--strict``), and user code that passes numpy arrays is accepted by ``mypy --strict``."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import nhtrack

pytest.importorskip("mypy")

PACKAGE = Path(nhtrack.__file__).parent
PYTHON_ROOT = PACKAGE.parent


def _env():
    # the package as this test session imports it, for the type checker and for stubtest: an
    # installed one is found by mypy itself (a site-packages directory on PYTHONPATH would make
    # every module there a user module), a checkout's source tree is put on the path
    env = dict(os.environ)
    if PYTHON_ROOT.name not in ("site-packages", "dist-packages"):
        env["PYTHONPATH"] = os.pathsep.join([str(PYTHON_ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env.pop("MYPYPATH", None)
    return env


def _run(args, cwd):
    proc = subprocess.run([sys.executable, "-m", *args], cwd=cwd, env=_env(), capture_output=True, text=True)
    return proc.returncode, proc.stdout + proc.stderr


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One mypy cache for the module's runs, outside the source tree."""
    return tmp_path_factory.mktemp("mypy_cache")


def test_stubtest_finds_no_differences(tmp_path):
    code, out = _run(["mypy.stubtest", "nhtrack._core", "--mypy-config-file", os.devnull], tmp_path)
    assert code == 0, out


def test_the_package_type_checks_strictly(tmp_path, cache):
    # --strict only adds checks to mypy's default ones: clean here is clean there
    code, out = _run(["mypy", "--strict", "--config-file", os.devnull, "--cache-dir", str(cache), "-p", "nhtrack"],
                     tmp_path)
    assert code == 0, out


USER_CODE = """
    import numpy as np
    import numpy.typing as npt

    import nhtrack

    sim = nhtrack.Simulator(nhtrack.Scenario.paper(), mass=2.0)
    q0: npt.NDArray[np.float64] = np.array([3.0, 0.0, 0.5])
    sim.set_state(q0, np.zeros(2), weights=np.zeros((sim.nodes, 2)), time=0.0)
    traj: nhtrack.Trajectory = sim.run(t_end=0.1, dt=1e-3, log_every=10)
    q: npt.NDArray[np.float64] = traj.q
    final: float = float(np.abs(q[-1] - traj.q_ref[-1]).max())

    plant = nhtrack.Plant()
    plant.step(np.array([1.0, -1.0]), 1e-3)
    controller = nhtrack.Controller(nhtrack.Scenario.paper())
    tau: npt.NDArray[np.float64] = controller.update(0.0, *plant.measure())

    table = nhtrack.run_batch([nhtrack.Scenario.paper().with_values({"simulation.t_end": 0.1})],
                              keep="full")
    if table.trajectories is not None and table.arrays is not None:
        rows: int = len(table.trajectories[0]) + table.arrays["q"].shape[1]
    print(final, tau, table.rows, table.columns)

    m: nhtrack.Metrics = nhtrack.metrics(traj)
    settled: float | None = m.settling_time[0.1]
    rms: float = m.position.rms + m.last_third.heading_rms
    x: npt.NDArray[np.float64] = sim.evaluate().x
    step = controller.last
    if step is not None:
        held: npt.NDArray[np.float64] = step.tau
    s: nhtrack.Summary = nhtrack.summary(traj)
    print(settled, rms, x, s.final_error.norm, m.to_dict()["position"])
"""


def test_user_code_passes_mypy_strict(tmp_path, cache):
    user = tmp_path / "user.py"
    user.write_text(textwrap.dedent(USER_CODE))
    code, out = _run(["mypy", "--strict", "--config-file", os.devnull, "--cache-dir", str(cache), str(user)],
                     tmp_path)
    assert code == 0, out
    # and it runs as written
    proc = subprocess.run([sys.executable, str(user)], cwd=tmp_path, env=_env(), capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_the_stubs_are_what_mypy_reads(tmp_path, cache):
    """A control: the same checker rejects a wrong call, so the user code above was checked
    against the stubs, not against Any."""
    bad = tmp_path / "bad.py"
    bad.write_text("import nhtrack\n\nnhtrack.Simulator.paper().run(t_end='10')\nnhtrack.Scenario().no_such_method()\n")
    code, out = _run(["mypy", "--strict", "--config-file", os.devnull, "--cache-dir", str(cache), str(bad)],
                     tmp_path)
    assert code == 1, out
    assert 'incompatible type "str"' in out and '"Scenario" has no attribute "no_such_method"' in out, out
