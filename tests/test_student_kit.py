"""The student kit (``python -m helpers.course student-kit OUT_DIR``): no answer in it, and it installs alone.

The leak test makes the release test's comparison (tests/test_repo.py) over every file of the kit: a line
of a solution region of a solved notebook (``### BEGIN SOLUTION`` ... ``### END SOLUTION``), 25 characters
or more in a written answer, 40 or more in code, not a comment, must not appear in it. The written answers
(model answers and rubrics) appear nowhere; the code exercises' solutions appear in no notebook and no
document, only in helpers/'s modules, which hold the references the checks compare against and the later
cells run (the README says so). The slow test installs the kit in a new virtual environment with the
README's one command and runs notebook 00 top to bottom in fast mode.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from helpers.config import REPO_ROOT
from helpers.course import kit

SOLUTIONS = REPO_ROOT / "notebooks" / "solutions"
SHORTEST = {"markdown": 25, "code": 40}
"""The release test's thresholds: shorter lines (``return x``, a heading) are not evidence of an answer."""


def solution_lines() -> list[tuple[str, str, str]]:
    """``(notebook, cell type, line)`` for every line of every solution region of the solved notebooks."""
    out = []
    for path in sorted(SOLUTIONS.glob("*.ipynb")):
        for cell in json.loads(path.read_text())["cells"]:
            source = "".join(cell["source"])
            for region in re.findall(r"### BEGIN SOLUTION\n(.*?)### END SOLUTION", source, re.S):
                for line in region.splitlines():
                    line = line.strip()
                    # a table's rule (|---|---|) is no text of an answer
                    if len(line) >= SHORTEST[cell["cell_type"]] and not line.startswith("#") and re.search(r"\w", line):
                        out.append((path.name, cell["cell_type"], line))
    return out


def notebook_cells(text: str) -> list[dict] | None:
    """The cells of a notebook's text (whatever the file is named), None if it is not one."""
    try:
        data = json.loads(text)
    except ValueError:
        return None
    return data["cells"] if isinstance(data, dict) and isinstance(data.get("cells"), list) else None


def file_lines(path: Path) -> set[str] | None:
    """The stripped lines of a text file (a notebook: of its cells' sources and outputs); None for a binary."""
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        return None
    cells = notebook_cells(text)
    if cells is not None:
        parts = ["".join(c["source"]) for c in cells]
        parts += ["".join(o.get("text", "")) for c in cells for o in c.get("outputs", [])]
        text = "\n".join(parts)
    return {line.strip() for line in text.splitlines()}


def leaks(kit_dir: Path) -> list[str]:
    """Every way the kit at ``kit_dir`` hands out an answer, one line each (none: it is clean)."""
    found = []
    solved = {p.name: p for p in SOLUTIONS.glob("*.ipynb")}
    lines = solution_lines()
    for path in sorted(p for p in kit_dir.rglob("*") if p.is_file()):
        rel = path.relative_to(kit_dir)
        if "solutions" in rel.parts:
            found.append(f"{rel}: a solutions folder in the kit")
        text = file_lines(path)
        cells = notebook_cells(path.read_text()) if text is not None else None
        if cells is not None and any(m in "".join(c["source"]) for c in cells for m in kit.SOLUTION_MARKERS):
            found.append(f"{rel}: a notebook with nbgrader's solution markers (a solved notebook)")
        if any(path.read_bytes() == solved_path.read_bytes() for solved_path in solved.values()):
            found.append(f"{rel}: a solved notebook itself")
        if text is None:
            if path.suffix != ".png":
                found.append(f"{rel}: a binary file the kit has no reason to hold")
            continue
        code_reference = rel.parts[0] == "helpers" and path.suffix == ".py"
        for notebook, cell_type, line in lines:
            if line in text and (cell_type == "markdown" or not code_reference):
                found.append(f"{rel}: holds a line of {notebook}'s solution ({cell_type}): {line[:100]}")
    return found


@pytest.fixture(scope="module")
def kit_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("kit") / "student-kit"
    assert kit.main([str(out)]) == 0
    return out


def test_the_comparison_has_answers_of_both_kinds_to_look_for():
    kinds = {cell_type for _, cell_type, _ in solution_lines()}
    assert kinds == {"markdown", "code"}


def test_the_kit_holds_no_model_answer_and_no_solved_notebook(kit_dir: Path):
    found = leaks(kit_dir)
    assert not found, "THE STUDENT KIT HANDS OUT ANSWERS:\n" + "\n".join(found)


def test_the_leak_test_sees_each_kind_of_leak(kit_dir: Path, tmp_path: Path):
    """A solved notebook, a model answer's line in a document and a solution's line in a notebook: each found."""
    answer = next(line for _, kind, line in solution_lines() if kind == "markdown")
    code = next(line for _, kind, line in solution_lines() if kind == "code")
    for name, plant in {
        "solved notebook": lambda k: shutil.copy(SOLUTIONS / "02_reinforce.ipynb", k / "notebooks" / "02_copy.ipynb"),
        "solved notebook renamed": lambda k: shutil.copy(SOLUTIONS / "04_discrete_actions.ipynb", k / "figures" / "x"),
        "answer in README": lambda k: (k / "README.md").write_text(f"notes\n{answer}\n"),
        "answer in a module": lambda k: (k / "helpers" / "notes.py").write_text(f'"""\n{answer}\n"""\n'),
        "code in a figure table": lambda k: (k / "figures" / "x.md").write_text(f"{code}\n"),
    }.items():
        leaky = tmp_path / name.replace(" ", "_")
        shutil.copytree(kit_dir, leaky)
        plant(leaky)
        assert leaks(leaky), f"the leak test missed a {name}"


def test_the_kit_has_every_student_notebook_and_the_figures_they_show(kit_dir: Path):
    assert {p.name for p in (kit_dir / "notebooks").glob("*.ipynb")} == {p.name for p in SOLUTIONS.glob("*.ipynb")}
    for path in (kit_dir / "notebooks").glob("*.ipynb"):
        for ref in set(re.findall(r"figures/([\w.-]+\.(?:png|csv|md))", path.read_text())):
            assert (kit_dir / "figures" / ref).is_file(), f"{path.name} names figures/{ref}, which the kit lacks"


def test_the_kit_holds_nothing_of_the_instructor_or_of_a_build(kit_dir: Path):
    names = {p.relative_to(kit_dir).as_posix() for p in kit_dir.rglob("*")}
    assert not [n for n in names if re.search(r"__pycache__|\.egg-info|\.pyc$|\.cache|\.ipynb_checkpoints", n)]
    assert not [n for n in names if n.startswith(("helpers/course", "tests", "benchmarks", ".ci"))]
    assert "helpers/exercises.py" not in names and "nbgrader_config.py" not in names


def requirement_names(path: Path) -> list[str]:
    """The packages a requirements file installs, following its ``-r`` includes."""
    names = []
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line.startswith("-r"):
            names += requirement_names(path.parent / line[2:].strip())
        elif line and not line.startswith("-"):
            assert "==" in line, f"{path.name}: {line} is not pinned"
            names.append(re.split(r"[\s<>=!~;\[]", line, maxsplit=1)[0].lower())
    return names


def test_the_kits_requirements_name_no_developer_tool(kit_dir: Path):
    names = requirement_names(kit_dir / "requirements.txt")
    assert "torch" in names and "jupyterlab" in names
    tools = set(names) & set(kit.DEVELOPER_TOOLS)
    assert not tools, f"the kit's requirements install developers' tools: {sorted(tools)}"
    assert (kit_dir / "requirements.txt").read_text().strip().splitlines()[-1] == "-e ."


def test_the_repositorys_requirements_add_the_tools_to_the_students_set():
    """One list of the students' pins: requirements.txt includes it, then adds the tools and the package."""
    students = requirement_names(REPO_ROOT / kit.STUDENT_REQUIREMENTS)
    developers = requirement_names(REPO_ROOT / "requirements.txt")
    assert developers[: len(students)] == students
    assert {"pytest", "ruff", "nbmake"} <= set(developers)


def test_helpers_finds_the_kits_figures(kit_dir: Path):
    """REPO_ROOT is the kit's folder, so the committed tables are read from the kit's figures/."""
    code = ("from helpers.config import REPO_ROOT; from helpers.plotting import read_full_run; "
            "print(REPO_ROOT); print(len(read_full_run('02_test_rewards')))")
    env = {**os.environ, "PYTHONPATH": str(kit_dir)}
    r = subprocess.run([sys.executable, "-c", code], cwd=kit_dir / "notebooks", env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    root, rows = r.stdout.split()
    assert Path(root) == kit_dir.resolve() and int(rows) > 0


@pytest.mark.parametrize("where", ["inside", "non-empty", "the repository"])
def test_an_out_dir_inside_the_repository_or_non_empty_is_refused(where: str, tmp_path: Path, capsys):
    out = {"inside": REPO_ROOT / "kit-out", "non-empty": tmp_path, "the repository": REPO_ROOT}[where]
    (tmp_path / "notes.txt").write_text("a student's work\n")
    assert kit.main([str(out)]) == 2
    err = capsys.readouterr().err
    assert ("inside the repository" if where != "non-empty" else "is not empty") in err
    assert not (REPO_ROOT / "kit-out").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]


def fake_repo(root: Path, notebook_source: str, pins: str) -> Path:
    """A repository with one student notebook and the given student pins, the rest copied from this one."""
    shutil.copytree(REPO_ROOT / "helpers", root / "helpers", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO_ROOT / "pyproject.toml", root)
    (root / "figures").mkdir()
    (root / "notebooks").mkdir()
    nb = {"cells": [{"cell_type": "code", "source": notebook_source, "metadata": {}, "outputs": []}]}
    (root / "notebooks" / "00_x.ipynb").write_text(json.dumps(nb))
    (root / kit.STUDENT_REQUIREMENTS).write_text(pins)
    return root


@pytest.mark.parametrize(
    ("source", "pins", "message"),
    [
        ("### BEGIN SOLUTION\nx = 1\n### END SOLUTION", "torch==2.13.0\n", "solution markers"),
        ("x = 1", "torch==2.13.0\npytest==9.2.0\n", "developers' tools \\(pytest\\)"),
        ("x = 1", "numpy==2.4.6\n", "pins no torch"),
    ],
)
def test_a_repository_that_would_leak_or_mislead_gives_no_kit(tmp_path: Path, source: str, pins: str, message: str):
    repo = fake_repo(tmp_path / "repo", source, pins)
    with pytest.raises(kit.KitError, match=message):
        kit.build(tmp_path / "out", repo)
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_a_new_venv_installs_the_kit_with_one_command_and_runs_notebook_00(kit_dir: Path, tmp_path: Path):
    """The README's command, ``pip install -r requirements.txt``, then notebook 00 in fast mode (nbconvert)."""
    kit_dir = Path(shutil.copytree(kit_dir, tmp_path / "kit"))  # pip leaves its build's metadata beside the sources
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PG_STRICT", "VIRTUAL_ENV")}
    env.update(PG_MODE="fast", PATH=f"{venv / 'bin'}{os.pathsep}{env['PATH']}", PG_CACHE_DIR=str(tmp_path / "cache"))
    start = time.perf_counter()
    r = subprocess.run(["pip", "install", "-q", "-r", "requirements.txt"], cwd=kit_dir, env=env,
                       capture_output=True, text=True, timeout=1800)
    print(f"\nthe kit installed in a new venv in {time.perf_counter() - start:.0f} s")
    assert r.returncode == 0, f"the kit's one install command failed:\n{r.stdout[-3000:]}{r.stderr[-3000:]}"

    listed = subprocess.run(["pip", "list", "--format=json"], env=env, capture_output=True, text=True, check=True)
    installed = {p["name"].lower() for p in json.loads(listed.stdout)}
    tools = installed & set(kit.DEVELOPER_TOOLS)
    assert not tools, f"the kit installs developers' tools: {sorted(tools)}"
    name = tomllib.loads((kit_dir / "pyproject.toml").read_text())["project"]["name"]
    assert name != "helpers" and name in installed, f"the package is not installed under its own name {name!r}"

    # notebook 00 as the student gets it, with one cell added at the end: which Python and which helpers ran it
    nb = json.loads((kit_dir / "notebooks" / "00_cartpole_environment.ipynb").read_text())
    nb["cells"].append({"cell_type": "code", "execution_count": None, "id": "kit-where", "metadata": {},
                        "outputs": [], "source": "import sys, helpers\nprint(sys.prefix)\nprint(helpers.__file__)"})
    run = kit_dir / "notebooks" / "kit_run_00.ipynb"
    run.write_text(json.dumps(nb))
    try:
        r = subprocess.run(["jupyter", "nbconvert", "--to", "notebook", "--execute", "--inplace",
                            "--ExecutePreprocessor.timeout=120", run.name], cwd=run.parent, env=env,
                           capture_output=True, text=True, timeout=1200)
        assert r.returncode == 0, f"notebook 00 failed in the kit's venv:\n{r.stderr[-4000:]}"
        where = "".join(json.loads(run.read_text())["cells"][-1]["outputs"][0]["text"]).split()
    finally:
        run.unlink()
    assert Path(where[0]).resolve() == venv.resolve(), f"the kernel ran {where[0]}, not the kit's venv"
    assert Path(where[1]).resolve().is_relative_to(kit_dir.resolve()), f"helpers came from {where[1]}"
