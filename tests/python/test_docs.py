"""The documentation site builds without a warning, and its scenario reference covers the schema."""

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import nhtrack

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(not (ROOT / "mkdocs.yml").exists(),
                                reason="the documentation sources are in the repository, not the wheel")


def _flat(d, prefix=""):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _flat(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}"


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    if importlib.util.find_spec("mkdocs") is None:
        pytest.fail('the docs need mkdocs: pip install ".[test]" (or ".[docs]")')
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(out)],
                          cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "WARNING" not in proc.stderr, proc.stderr[-4000:]
    return out


def test_every_scenario_key_is_in_the_reference(site):
    page = (site / "scenarios" / "index.html").read_text()
    sections = re.split(r"<h2 id=", page)
    by_section = {}
    for part in sections[1:]:
        name = re.search(r"<code>\[([a-z_.]+)\]</code>", part)
        if name:
            by_section[name.group(1)] = part
    keys = set(_flat(nhtrack.Scenario.paper().to_dict())) | set(_flat(nhtrack.Scenario.car().to_dict()))
    missing = []
    for key in sorted(keys):
        section, leaf = key.rsplit(".", 1)
        if leaf == "kind" and section in ("reference", "planner"):
            leaf_found = "kind = " in by_section.get(section, "")
        else:
            leaf_found = f"<code>{leaf}</code>" in by_section.get(section, "")
        if not leaf_found:
            missing.append(key)
    assert not missing, f"keys with no row in the scenario reference: {missing}"
    # defaults are the package's: the car's wheelbase (no paper default: the unicycle has none)
    row = re.search(r"<tr>\s*<td><code>wheelbase</code></td>(.*?)</tr>", by_section["robot"], re.S)
    cells = re.findall(r"<td>(.*?)</td>", row.group(1), re.S)
    assert cells[1:] == ["", f"<code>{nhtrack.Scenario.car().get('robot.wheelbase')}</code>"], cells


def test_readme_sections_are_included_not_copied(site):
    paper = (site / "paper" / "index.html").read_text()
    assert "Chained form of the unicycle" in paper
    assert not (ROOT / "docs" / "paper.md").read_text().count("Chained form")
    api = (site / "python" / "index.html").read_text()
    assert "set_state" in api and "to_xarray" in api and "settling_time" in api
