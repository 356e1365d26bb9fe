"""Repository hygiene: clean notebooks, student notebooks in sync, ruff."""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import nbformat
import pytest

from helpers.config import REPO_ROOT
from helpers.exercises import generate

NOTEBOOKS = sorted((REPO_ROOT / "notebooks").rglob("*.ipynb"))
NOTEBOOKS = [p for p in NOTEBOOKS if ".ipynb_checkpoints" not in p.parts]


def test_there_are_notebooks():
    assert any(p.name.startswith("00_") for p in NOTEBOOKS)


@pytest.fixture(scope="module")
def unstripped() -> set[str]:
    """The notebooks ``nbstripout --verify`` would strip (one run for all of them)."""
    result = subprocess.run(
        [sys.executable, "-m", "nbstripout", "--verify", *map(str, NOTEBOOKS)], capture_output=True, text=True
    )
    dirty = set(re.findall(r"would have stripped (.+)", result.stdout))
    assert (result.returncode == 0) == (not dirty), result.stdout + result.stderr
    return dirty


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: str(p.relative_to(REPO_ROOT)))
def test_committed_notebooks_carry_no_outputs(path: Path, unstripped: set[str]):
    assert str(path) not in unstripped, f"{path.name} has outputs: run `nbstripout {path}`"
    nb = json.loads(path.read_text())
    assert all(c.get("execution_count") is None for c in nb["cells"] if c["cell_type"] == "code")


def test_student_notebooks_are_generated_from_solutions():
    pytest.importorskip("nbgrader", reason="the instructor's tools: pip install -r requirements-instructor.txt")
    differ = generate(check=True)
    assert not differ, f"out of date: {[p.name for p in differ]}; run `python -m helpers.exercises`"


def test_every_solved_notebook_has_a_student_twin():
    solved = {p.name for p in (REPO_ROOT / "notebooks" / "solutions").glob("*.ipynb")}
    students = {p.name for p in (REPO_ROOT / "notebooks").glob("*.ipynb")}
    assert solved == students


def test_generation_detects_drift(tmp_path: Path):
    pytest.importorskip("nbgrader", reason="the instructor's tools: pip install -r requirements-instructor.txt")
    src, dst = tmp_path / "solutions", tmp_path / "students"
    src.mkdir()
    dst.mkdir()
    shutil.copy(REPO_ROOT / "notebooks" / "solutions" / "00_cartpole_environment.ipynb", src / "a.ipynb")
    assert generate(src=src, dst=dst) == [dst / "a.ipynb"]  # written
    assert generate(check=True, src=src, dst=dst) == []
    student = (dst / "a.ipynb").read_text()
    assert "### BEGIN SOLUTION" not in student and "raise NotImplementedError()" in student
    (dst / "a.ipynb").write_text(student.replace("import", "imp0rt", 1))
    assert generate(check=True, src=src, dst=dst) == [dst / "a.ipynb"]


def test_a_solution_region_outside_a_solution_cell_is_refused_by_name(tmp_path: Path):
    """nbgrader's own check, with the notebook named: markers need the cell's nbgrader metadata."""
    pytest.importorskip("nbgrader", reason="the instructor's tools: pip install -r requirements-instructor.txt")
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "language": "python", "display_name": "Python 3"}
    nb.cells = [nbformat.v4.new_code_cell("def f():\n    ### BEGIN SOLUTION\n    return 1\n    ### END SOLUTION")]
    (tmp_path / "solutions").mkdir()
    nbformat.write(nb, tmp_path / "solutions" / "x.ipynb")
    with pytest.raises(ValueError, match=r"x\.ipynb: nbgrader's ClearSolutions refused it: .*non-solution cell"):
        generate(src=tmp_path / "solutions", dst=tmp_path)


def test_ruff_checks_complexity():
    import tomllib

    lint = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["tool"]["ruff"]["lint"]
    assert "C901" in lint["select"] and lint["mccabe"]["max-complexity"] <= 10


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
            lines.append(line.split("  #", 1)[0].strip())
    return lines


def _shown_commands(markdown: str) -> set[str]:
    """Every command a reader of ``markdown`` sees: the lines of its code blocks and its inline code spans."""
    return set(_code_block_lines(markdown)) | set(re.findall(r"`([^`\n]+)`", markdown))


def _ci_readme_block() -> list[str]:
    ci = (REPO_ROOT / ".ci" / "run").read_text().split("# --- the README's commands", 1)[1]
    ci = ci.split("# --- end of the README's commands", 1)[0].splitlines()[1:]
    return [c.strip() for c in ci if c.strip() and not c.strip().startswith("#")]


def _installed_files(commands: list[str] | set[str]) -> set[str]:
    """The requirements files of this repository that ``pip install -r FILE`` commands install."""
    files = {m.group(1) for c in commands if (m := re.fullmatch(r"pip install -r (\S+)", c))}
    return {f for f in files if (REPO_ROOT / f).is_file()}


def test_ci_runs_the_readme_commands():
    """.ci/run's README block shows a reader nothing new, installs what the README installs, then runs the tests."""
    readme = (REPO_ROOT / "README.md").read_text()
    ci = _ci_readme_block()
    assert ci and ci[-1] == "pytest" and "pytest" in _code_block_lines(readme), "CI and the README end with pytest"
    for command in ci:
        assert command in _shown_commands(readme), f"README.md does not show `{command}`, which .ci/run runs"
    missing = _installed_files(_code_block_lines(readme)) - _installed_files(ci)
    assert "requirements.txt" in _installed_files(ci) and not missing, f".ci/run does not install {missing}"


def _requirement_lines(name: str) -> list[str]:
    lines = [ln.split("#")[0].strip() for ln in (REPO_ROOT / name).read_text().splitlines()]
    return [ln for ln in lines if ln]


def _requirements(name: str) -> list[str]:
    """The lines of a requirements file, each ``-r FILE`` replaced by FILE's own (recursively)."""
    out = []
    for line in _requirement_lines(name):
        out += _requirements(line[2:].strip()) if line.startswith("-r") else [line]
    return out


def test_requirements_pin_every_direct_dependency():
    reqs = _requirements("requirements.txt")
    assert reqs[-1] == "-e ."
    assert "torch==2.13.0" in reqs
    for req in reqs[:-1]:
        assert "==" in req, f"{req} is not pinned"


def test_instructor_tools_are_pinned_and_kept_out_of_the_students_install():
    """nbgrader (and its JupyterLab menus) comes only with requirements-instructor.txt."""
    assert not any(r.lower().startswith("nbgrader") for r in _requirements("requirements.txt"))
    reqs = _requirement_lines("requirements-instructor.txt")
    assert reqs[0] == "-r requirements.txt" and "nbgrader==0.9.6" in reqs
    for req in reqs[1:]:
        assert "==" in req, f"{req} is not pinned"


@pytest.mark.parametrize(("mode", "given", "expected"), [("fast", 60, 60), ("full", 60, 3600), ("full", 7200, 7200)])
def test_full_mode_raises_the_cell_timeout(monkeypatch, mode: str, given: int, expected: int):
    """``PG_MODE=full pytest notebooks/`` gives a long cell the time it needs; fast mode keeps 60 s."""
    spec = importlib.util.spec_from_file_location("root_conftest", REPO_ROOT / "conftest.py")
    root_conftest = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(root_conftest)
    monkeypatch.setenv("PG_MODE", mode)
    config = SimpleNamespace(option=SimpleNamespace(nbmake_timeout=given))
    root_conftest.pytest_configure(config)
    assert config.option.nbmake_timeout == expected


def _supported_pythons() -> list[str]:
    text = (REPO_ROOT / "pyproject.toml").read_text()
    return re.findall(r'"Programming Language :: Python :: (3\.\d+)"', text)


def test_supported_pythons_are_declared_tested_and_documented():
    """pyproject's classifiers, requires-python, the CI's loop and the README name the same versions."""
    versions = _supported_pythons()
    assert versions == ["3.11", "3.12", "3.13"]
    pyproject = (REPO_ROOT / "pyproject.toml").read_text()
    assert 'requires-python = ">=3.11,<3.14"' in pyproject
    ci = (REPO_ROOT / ".ci" / "run").read_text()
    assert f"for version in {' '.join(versions)}; do" in ci
    readme = (REPO_ROOT / "README.md").read_text()
    lists = re.findall(r"Python (3\.\d+(?:(?:, | and | or )3\.\d+)*)", readme)
    named = {v for found in lists for v in re.findall(r"3\.\d+", found)}
    assert lists and named == set(versions), f"README.md names Python {sorted(named)}, pyproject {versions}"


def test_no_notebook_shows_an_output_widget():
    """An ipywidgets.Output makes nbclient-based executors stall (see helpers/widgets.py): use an Image."""
    for path in NOTEBOOKS:
        for cell in json.loads(path.read_text())["cells"]:
            source = "".join(cell["source"])
            assert not re.search(r"\b(W|widgets|ipywidgets)\.Output\(", source), f"{path.name}: {source[:80]}"
    widgets_src = (REPO_ROOT / "helpers" / "widgets.py").read_text()
    assert "W.Output(" not in widgets_src


def test_check_cells_pass_only_the_name_and_the_students_function():
    """The reference and the hidden cases are looked up inside helpers, never imported into a notebook."""
    from helpers.checks import EXERCISES, lookup

    called = set()
    for path in NOTEBOOKS:
        for cell in json.loads(path.read_text())["cells"]:
            source = "".join(cell["source"])
            assert not re.search(r"\breference_\w+|Reference\w+|\w+_CASES\b", source), f"{path.name}: {source[:120]}"
            for name, arg in re.findall(r"\bexercise\(\s*\"(\w+)\",\s*([^)]*)\)", source):
                assert arg.strip() == name, f"{path.name}: exercise({name!r}, {arg}) should pass {name} alone"
                called.add(name)
    assert called == set(EXERCISES), f"exercises without a check cell: {set(EXERCISES) - called}"
    for name in EXERCISES:
        reference, cases = lookup(name)
        assert callable(reference) and len(cases) >= 2, name


def test_fast_mode_cell_timeout_fails_a_hang_within_a_minute():
    """nbmake's per-cell timeout: a hang fails after a minute instead of passing after five."""
    addopts = re.search(r'addopts = "([^"]*)"', (REPO_ROOT / "pyproject.toml").read_text()).group(1)
    assert "--nbmake-timeout=60" in addopts.split()


def test_the_licences_are_stated_in_the_files_the_metadata_and_the_readme():
    import importlib.metadata

    distributions = importlib.metadata.packages_distributions()["helpers"]  # whatever the install is named
    for name in distributions:
        assert importlib.metadata.metadata(name)["License-Expression"] == "MIT AND CC-BY-4.0", name
    assert "MIT License" in (REPO_ROOT / "LICENSE").read_text()
    assert "CC BY 4.0" in (REPO_ROOT / "LICENSE-CONTENT.md").read_text()
    readme = (REPO_ROOT / "README.md").read_text()
    for words in ("MIT", "`LICENSE`", "CC BY 4.0", "`LICENSE-CONTENT.md`"):
        assert words in readme, f"README.md does not name {words}"


def _solution_regions(source: str) -> list[str]:
    return re.findall(r"### BEGIN SOLUTION\n(.*?)### END SOLUTION", source, re.S)


@pytest.mark.parametrize("name", sorted(p.name for p in (REPO_ROOT / "notebooks" / "solutions").glob("*.ipynb")))
def test_no_answer_regions_text_is_in_the_student_notebook(name: str):
    """The student version asks: no line of an answer (or of a solved exercise) appears anywhere in it."""
    solved = json.loads((REPO_ROOT / "notebooks" / "solutions" / name).read_text())
    student = "\n".join(
        "".join(c["source"]) for c in json.loads((REPO_ROOT / "notebooks" / name).read_text())["cells"]
    )
    student_lines = {line.strip() for line in student.splitlines()}
    for cell in solved["cells"]:
        for region in _solution_regions("".join(cell["source"])):
            shortest = 25 if cell["cell_type"] == "markdown" else 40
            for line in region.splitlines():
                line = line.strip()
                if len(line) >= shortest and not line.startswith("#"):
                    assert line not in student_lines, f"{name}: the student notebook contains an answer's line: {line}"


def test_every_course_question_has_an_answer_cell():
    """Q1.1-Q4 of the course (COURSE_FACTS.md) each get a manually graded answer cell in the solved notebooks."""
    answers = {}
    for path in sorted((REPO_ROOT / "notebooks" / "solutions").glob("*.ipynb")):
        for cell in json.loads(path.read_text())["cells"]:
            meta = cell["metadata"].get("nbgrader", {})
            if meta.get("solution") and meta.get("grade") and cell["cell_type"] == "markdown":
                answers[meta["grade_id"]] = (path.name, meta["points"])
                assert _solution_regions("".join(cell["source"])), f"{path.name}: {meta['grade_id']} has no answer"
    for question in ("q1_1", "q1_2", "q2_1", "q2_2", "q3", "q4"):
        assert f"answer_{question}" in answers, f"no answer cell for {question}"
