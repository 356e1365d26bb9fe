"""The instructor's workflow, end to end, with nbgrader itself.

A temporary course is built from notebooks/solutions/ as the README's
"Teaching with this collection" lays it out: ``generate_assignment`` releases
the student notebooks (they must equal notebooks/*.ipynb), three students
hand in notebooks 00 and 02 (solved; one wrong answer per notebook, with every
check cell replaced by ``pass``), a third notebook 00 untouched and a fourth
notebook 00 solved with its check cell deleted; ``autograde`` scores them in fast mode and
``generate_feedback`` writes the pages they get back. Each notebook is graded
in a course of its own, so the two gradings can run side by side.
"""

from __future__ import annotations

import html
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

pytest.importorskip("nbgrader", reason="the instructor's tools: pip install -r requirements-instructor.txt")

from helpers.config import REPO_ROOT  # noqa: E402

SOLUTIONS = REPO_ROOT / "notebooks" / "solutions"
GRADED = ["00_cartpole_environment", "02_reinforce"]
WRONG = {
    # notebook: (exercise, the solution's line, the slip a student makes instead, words of its hint)
    "00_cartpole_environment": ("euler_step", "f = min(max(float(force), -1.0), 1.0)", "f = float(force)", "clip"),
    "02_reinforce": ("discounted_returns", "g = rewards[t] + gamma * g", "g = rewards[t] + g", "gamma"),
}


def nbgrader(course: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PG_MODE": "fast"}
    env.pop("PG_STRICT", None)
    result = subprocess.run(
        [sys.executable, "-m", "nbgrader", *args], cwd=course, env=env, capture_output=True, text=True, timeout=600
    )
    assert result.returncode == 0, f"nbgrader {' '.join(args)} failed:\n{result.stdout[-3000:]}{result.stderr[-3000:]}"
    return result


def make_course(root: Path, assignment: str, names: list[str]) -> Path:
    (root / "source" / assignment).mkdir(parents=True)
    for name in names:
        shutil.copy(SOLUTIONS / f"{name}.ipynb", root / "source" / assignment)
    (root / "nbgrader_config.py").write_text((REPO_ROOT / "nbgrader_config.py").read_text())
    return root


def solution_sources(name: str) -> dict[str, str]:
    nb = nbformat.read(SOLUTIONS / f"{name}.ipynb", as_version=4)
    return {
        c.metadata["nbgrader"]["grade_id"]: c.source
        for c in nb.cells
        if c.metadata.get("nbgrader", {}).get("solution")
    }


def submit(
    course: Path, student: str, name: str, fill: dict[str, str], edit_checks: bool = False, delete_checks: bool = False
) -> None:
    nb = nbformat.read(course / "release" / "pg" / f"{name}.ipynb", as_version=4)
    if delete_checks:
        nb.cells = [c for c in nb.cells if not c.metadata.get("nbgrader", {}).get("grade")]
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("solution") and meta["grade_id"] in fill:
            cell.source = fill[meta["grade_id"]]
        if edit_checks and meta.get("grade") and cell.cell_type == "code":
            exercise = meta["grade_id"].removeprefix("check_")
            cell.source = f"pass  # {exercise}'s check removed by the student"
    folder = course / "submitted" / student / "pg"
    folder.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, folder / f"{name}.ipynb")


def wrong_fill(name: str) -> dict[str, str]:
    """The solutions of notebook ``name`` with its WRONG slip in one exercise."""
    fill = solution_sources(name)
    exercise, right, slip, _ = WRONG[name]
    assert right in fill[exercise], f"{name}: the solution of {exercise} no longer contains {right!r}"
    fill[exercise] = fill[exercise].replace(right, slip)
    return fill


def check_points(name: str, exercise: str) -> float:
    """The nbgrader points of the check cell of ``exercise`` in the solved notebook ``name``."""
    nb = nbformat.read(SOLUTIONS / f"{name}.ipynb", as_version=4)
    return next(c.metadata["nbgrader"]["points"] for c in nb.cells
                if c.metadata.get("nbgrader", {}).get("grade_id") == f"check_{exercise}")


def check_output(course: Path, student: str, name: str, exercise: str) -> str:
    """What the check cell of ``exercise`` printed to stderr when it was autograded."""
    nb = nbformat.read(course / "autograded" / student / "pg" / f"{name}.ipynb", as_version=4)
    cell = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == f"check_{exercise}")
    return "".join(o.get("text", "") for o in cell.outputs if o.get("name") == "stderr")


def scores(course: Path) -> dict[tuple[str, str], tuple[float, float]]:
    from nbgrader.api import Gradebook, MissingEntry

    out = {}
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
        for student in ("solved", "one_wrong", "untouched", "deleted_checks"):
            for name in WRONG:
                try:
                    nb = gb.find_submission_notebook(name, "pg", student)
                except MissingEntry:
                    continue
                out[student, name] = (nb.code_score, nb.max_code_score)
    return out


def test_generate_assignment_releases_the_committed_student_notebooks(tmp_path):
    names = sorted(p.stem for p in SOLUTIONS.glob("*.ipynb"))
    course = make_course(tmp_path, "pg", names)
    nbgrader(course, "generate_assignment", "pg", "--force")
    for name in names:
        released = nbformat.read(course / "release" / "pg" / f"{name}.ipynb", as_version=4)
        committed = nbformat.read(REPO_ROOT / "notebooks" / f"{name}.ipynb", as_version=4)
        assert released == committed, f"notebooks/{name}.ipynb is not nbgrader's release: python -m helpers.exercises"


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xdist_group(f"nbgrader-{n}")) for n in GRADED])
def test_autograde_and_feedback(name: str, tmp_path: Path):
    course = make_course(tmp_path, "pg", [name])
    nbgrader(course, "generate_assignment", "pg", "--force")
    submit(course, "solved", name, solution_sources(name))
    submit(course, "one_wrong", name, wrong_fill(name), edit_checks=True)
    if name == GRADED[0]:  # what a student hands in without answers, or without check cells: on one notebook
        submit(course, "untouched", name, {})
        submit(course, "deleted_checks", name, solution_sources(name), delete_checks=True)
    nbgrader(course, "autograde", "pg", "--create")
    nbgrader(course, "generate_feedback", "pg")

    got = scores(course)
    maximum = got["solved", name][1]
    assert maximum >= 1
    assert got["solved", name] == (maximum, maximum)
    # one check fails: its points are lost although the student replaced every check cell with `pass`
    assert got["one_wrong", name] == (maximum - check_points(name, WRONG[name][0]), maximum)
    if name == GRADED[0]:
        assert got["untouched", name] == (0, maximum)
        # right answers whose check cells were deleted: the checks are not there to pass, so no points
        assert got["deleted_checks", name] == (0, maximum)

    exercise, _, slip, words = WRONG[name]
    printed = check_output(course, "one_wrong", name, exercise)
    hint = printed.splitlines()[0] if printed else ""
    assert hint.startswith(f"[not yet] {exercise}: ") and words in hint, f"{name}: {slip!r} got {printed!r}"
    assert "not attempted" not in hint and "raised" not in hint, hint
    page = html.unescape((course / "feedback" / "one_wrong" / "pg" / f"{name}.html").read_text())
    assert hint in page, f"{name}: the hint is not in the feedback page"
    if name == GRADED[0]:
        untouched = html.unescape((course / "feedback" / "untouched" / "pg" / f"{name}.html").read_text())
        assert f"[not yet] {exercise}: not attempted yet" in untouched
