"""The README's commands and Python example are the ones that work."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"


def blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", README.read_text(), flags=re.S)


def test_python_example_runs(capsys):
    code = blocks("python")
    assert code, "README has no python example"
    for src in code:
        exec(compile(src, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "||q - q_d|| at 10 s" in out


def test_ci_runs_the_readme_test_command():
    sh = blocks("sh")
    assert len(sh) >= 2
    test_command = sh[1].strip()
    ci = (ROOT / ".ci" / "run").read_text()
    assert test_command in ci.splitlines()


def test_readme_names_exactly_the_files_reproduce_writes(tmp_path):
    from nhtrack.reproduce import reproduce

    written = {Path(f).name for f in reproduce(tmp_path, t_end=0.2)["files"]}
    named = set(re.findall(r"`out/([\w.]+)`", README.read_text()))
    assert written == named == {p.name for p in tmp_path.iterdir()}
