"""``python -m nhtrack ablation --quick``: one entry per case, the upper bound succeeds, every
controller succeeds on the nominal plant, and the recorded activation is the logged one."""

import json
import subprocess
import sys

import numpy as np
import pytest

import nhtrack
from nhtrack.ablation import CONTROLLERS, QUICK_GRID, build_runs


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("ablation")
    proc = subprocess.run([sys.executable, "-m", "nhtrack", "ablation", "--quick", "--quiet", "--out", str(out)],
                          capture_output=True, text=True, check=True)
    return out, json.loads((out / "ablation.json").read_text()), proc.stdout


def test_one_entry_per_case(quick):
    out, result, _ = quick
    keys = {(r["controller"], r["mass_x"], r["inertia_x"], r["reference"], r["disturbance"]) for r in result["records"]}
    expected = len(CONTROLLERS) * len(QUICK_GRID) ** 2 * 2 * 2
    assert len(result["records"]) == expected == len(keys)
    lines = (out / "ablation.csv").read_text().splitlines()
    assert len(lines) == expected + 1
    for name in ("heatmap_circle.png", "heatmap_profile_disturbed.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"


def test_computed_torque_succeeds_on_every_plant(quick):
    _, result, _ = quick
    ct = [r for r in result["records"] if r["controller"] == "computed_torque"]
    assert ct and all(r["success"] for r in ct)


def test_every_controller_succeeds_on_the_nominal_plant(quick):
    _, result, _ = quick
    nominal = [r for r in result["records"] if r["mass_x"] == 1.0 and r["inertia_x"] == 1.0]
    assert {r["controller"] for r in nominal} == set(CONTROLLERS)
    failed = [(r["controller"], r["reference"], r["disturbance"]) for r in nominal if not r["success"]]
    assert not failed


def test_recorded_activation_is_the_max_of_the_logged_activations(quick):
    _, result, _ = quick
    paper_runs = [r for r in build_runs(quick=True) if r["controller"] == "paper"]
    logged = max(float(np.max(nhtrack.run_scenario(r["scenario"]).psi_max)) for r in paper_runs)
    assert result["paper_network"]["max_activation"] == logged
    assert 0.0 < logged < 1.0


def test_printed_table_carries_the_json_numbers(quick):
    _, result, stdout = quick
    per = result["summary"]["circle"]["computed_torque"]
    assert f"{per['successes']}/{per['plants']}" in stdout
    assert f"{result['paper_network']['max_activation']:.3e}" in stdout
