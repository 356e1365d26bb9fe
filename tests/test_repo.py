"""Repository hygiene: clean notebooks, student notebooks in sync, ruff."""

from __future__ import annotations

import importlib.util
import json
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from helpers.config import REPO_ROOT
from helpers.exercises import MarkerError, generate, strip_solutions

NOTEBOOKS = sorted((REPO_ROOT / "notebooks").rglob("*.ipynb"))
NOTEBOOKS = [p for p in NOTEBOOKS if ".ipynb_checkpoints" not in p.parts]


def test_there_are_notebooks():
    assert any(p.name.startswith("00_") for p in NOTEBOOKS)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: str(p.relative_to(REPO_ROOT)))
def test_committed_notebooks_carry_no_outputs(path: Path):
    result = subprocess.run(
        [sys.executable, "-m", "nbstripout", "--verify", str(path)], capture_output=True, text=True
    )
    assert result.returncode == 0, f"{path.name} has outputs: run `nbstripout {path}`"
    nb = json.loads(path.read_text())
    assert all(c.get("execution_count") is None for c in nb["cells"] if c["cell_type"] == "code")


def test_student_notebooks_are_generated_from_solutions():
    differ = generate(check=True)
    assert not differ, f"out of date: {[p.name for p in differ]}; run `python -m helpers.exercises`"


def test_every_solved_notebook_has_a_student_twin():
    solved = {p.name for p in (REPO_ROOT / "notebooks" / "solutions").glob("*.ipynb")}
    students = {p.name for p in (REPO_ROOT / "notebooks").glob("*.ipynb")}
    assert solved == students


def test_strip_solutions_keeps_indentation_and_text_around():
    src = "def f(x):\n    ### BEGIN SOLUTION\n    return x\n    ### END SOLUTION\n\nprint(f(1))\n"
    out = strip_solutions(src, "code")
    assert out == "def f(x):\n    # YOUR CODE HERE\n    raise NotImplementedError()\n\nprint(f(1))\n"
    assert strip_solutions("A:\n### BEGIN SOLUTION\nsecret\n### END SOLUTION\n", "markdown") == (
        "A:\nYOUR ANSWER HERE\n"
    )


def test_strip_solutions_rejects_unbalanced_markers():
    with pytest.raises(MarkerError):
        strip_solutions("### BEGIN SOLUTION\nx = 1\n", "code")


def test_generation_detects_drift(tmp_path: Path):
    src, dst = tmp_path / "solutions", tmp_path / "students"
    src.mkdir()
    dst.mkdir()
    shutil.copy(NOTEBOOKS[0] if NOTEBOOKS[0].parent.name == "solutions" else
                REPO_ROOT / "notebooks" / "solutions" / NOTEBOOKS[0].name, src / "a.ipynb")
    assert generate(src=src, dst=dst) == [dst / "a.ipynb"]  # written
    assert generate(check=True, src=src, dst=dst) == []
    (dst / "a.ipynb").write_text((dst / "a.ipynb").read_text().replace("import", "imp0rt", 1))
    assert generate(check=True, src=src, dst=dst) == [dst / "a.ipynb"]


def test_ruff_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).parent / "ruff")
    result = subprocess.run([ruff, "check", str(REPO_ROOT)], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def _code_block_lines(markdown: str) -> list[str]:
    lines, inside = [], False
    for line in markdown.splitlines():
        if line.startswith("```"):
            inside = not inside
            continue
        if inside:
            lines.append(line.strip())
    return lines


def test_ci_runs_exactly_the_readme_commands():
    readme = _code_block_lines((REPO_ROOT / "README.md").read_text())
    ci = (REPO_ROOT / ".ci" / "run").read_text().split("# --- the README's commands", 1)[1].splitlines()[1:]
    ci_commands = [c.strip() for c in ci if c.strip() and not c.startswith("#")]
    assert ci_commands == ["pip install -r requirements.txt", "pytest"]
    for command in ci_commands:
        assert command in readme, f"README.md does not show `{command}` in a code block"


def test_requirements_pin_every_direct_dependency():
    lines = [ln.split("#")[0].strip() for ln in (REPO_ROOT / "requirements.txt").read_text().splitlines()]
    reqs = [ln for ln in lines if ln]
    assert reqs[-1] == "-e ."
    assert "torch==2.13.0" in reqs
    for req in reqs[:-1]:
        assert "==" in req, f"{req} is not pinned"


@pytest.mark.parametrize(("mode", "given", "expected"), [("fast", 300, 300), ("full", 300, 3600), ("full", 7200, 7200)])
def test_full_mode_raises_the_cell_timeout(monkeypatch, mode: str, given: int, expected: int):
    """``PG_MODE=full pytest notebooks/`` gives a long cell the time it needs; fast mode keeps 300 s."""
    spec = importlib.util.spec_from_file_location("root_conftest", REPO_ROOT / "conftest.py")
    root_conftest = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(root_conftest)
    monkeypatch.setenv("PG_MODE", mode)
    config = SimpleNamespace(option=SimpleNamespace(nbmake_timeout=given))
    root_conftest.pytest_configure(config)
    assert config.option.nbmake_timeout == expected
