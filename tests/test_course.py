"""The course's pieces on their own: ``init``, the grading mode, the grading guide and the preprocessors.

The whole term, with nbgrader's commands, is tests/test_course_cycle.py.
"""

from __future__ import annotations

import os
from pathlib import Path

import nbformat
import pytest

from helpers import config
from helpers.course import guide, nbcourse
from helpers.course.preprocessors import (
    MISSING,
    alt_text,
    html_with_alt,
    missing_check_cell,
    restore_missing_checks,
    strip_solution_markers,
)

pytest.importorskip("nbgrader", reason="the instructor's tools: pip install -r requirements-instructor.txt")


# --- init ---------------------------------------------------------------------------------------------------------

def test_init_makes_one_assignment_per_solved_notebook(tmp_path: Path):
    course = tmp_path / "course"
    found = nbcourse.init(course)
    solved = sorted((config.REPO_ROOT / "notebooks" / "solutions").glob("*.ipynb"))
    assert sorted(found) == [p.stem for p in solved]
    for path in solved:
        copy = course / "source" / path.stem / path.name
        assert copy.read_bytes() == path.read_bytes(), f"{copy} is not notebooks/solutions/{path.name}"
    assert (course / "exchange").is_dir() and (course / ".gitignore").is_file()


@pytest.mark.parametrize("what", ["folder with a file", "file"])
def test_init_refuses_a_course_dir_in_use(tmp_path: Path, what: str):
    course = tmp_path / "course"
    if what == "file":
        course.write_text("notes")
    else:
        course.mkdir()
        (course / "gradebook.db").write_text("")
    with pytest.raises(nbcourse.CourseError, match="init never overwrites"):
        nbcourse.init(course)
    assert nbcourse.main([str(course)]) == 2


def test_init_accepts_an_empty_folder(tmp_path: Path):
    (tmp_path / "course").mkdir()
    assert nbcourse.main([str(tmp_path / "course")]) == 0
    assert (tmp_path / "course" / "nbgrader_config.py").exists()


def load_course_config(course: Path, monkeypatch: pytest.MonkeyPatch):
    """The course's nbgrader_config.py as nbgrader (and a JupyterLab with its server extension) loads it."""
    from traitlets.config.loader import PyFileConfigLoader

    for var in (config.MODE_VAR, config.GRADING_MODE_VAR, config.GRADING_VAR):
        monkeypatch.delenv(var, raising=False)
    return PyFileConfigLoader("nbgrader_config.py", path=str(course)).load_config()


def test_the_course_config_puts_the_exchange_in_the_course(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    course = tmp_path / "course"
    nbcourse.init(course)
    cfg = load_course_config(course, monkeypatch)
    assert Path(cfg.Exchange.root) == (course / "exchange").resolve()
    assert cfg.CourseDirectory.course_id == "policy-gradients"
    assert cfg.ExportApp.plugin_class == "helpers.course.export.QuestionCsvExportPlugin"


def test_fast_grading_applies_to_nbgrader_executions_only(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    course = tmp_path / "course"
    nbcourse.init(course)
    load_course_config(course, monkeypatch)
    # a JupyterLab started in the course folder: its kernels inherit this environment
    assert config.MODE_VAR not in os.environ
    assert config.mode() == "full"
    monkeypatch.setenv(config.GRADING_VAR, "autograde")  # what nbgrader autograde sets for its kernels
    assert config.mode() == "fast"


@pytest.mark.parametrize(
    ("env", "expected"),
    [
        ({}, "full"),
        ({"PG_MODE": "fast"}, "fast"),
        ({"PG_GRADING_MODE": "fast"}, "full"),
        ({"PG_GRADING_MODE": "fast", "PG_MODE": "full"}, "full"),
        ({"PG_GRADING_MODE": "fast", "NBGRADER_EXECUTION": "autograde"}, "fast"),
        ({"PG_GRADING_MODE": "full", "PG_MODE": "fast", "NBGRADER_EXECUTION": "autograde"}, "full"),
        ({"PG_MODE": "fast", "NBGRADER_EXECUTION": "autograde"}, "fast"),
    ],
)
def test_mode_reads_the_grading_mode_only_under_nbgrader(env: dict, expected: str, monkeypatch: pytest.MonkeyPatch):
    for var in (config.MODE_VAR, config.GRADING_MODE_VAR, config.GRADING_VAR):
        monkeypatch.delenv(var, raising=False)
    for var, value in env.items():
        monkeypatch.setenv(var, value)
    assert config.mode() == expected


def test_a_bad_grading_mode_is_named(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv(config.GRADING_VAR, "autograde")
    monkeypatch.setenv(config.GRADING_MODE_VAR, "quick")
    with pytest.raises(ValueError, match="PG_GRADING_MODE must be 'fast' or 'full', got 'quick'"):
        config.mode()


# --- the grading guide -----------------------------------------------------------------------------------------------

RUBRIC = """**Rubric** (3 points)
- 1 point: names the variance (evidence: figures/02_test_rewards.csv, the medians)
- 2 points: says why the baseline helps"""


def answer_cell(grade_id: str, points: float, body: str, question: str = "") -> nbformat.NotebookNode:
    text = (question + "\n\n" if question else "") + f"### BEGIN SOLUTION\n{body}\n### END SOLUTION"
    cell = nbformat.v4.new_markdown_cell(text)
    cell.metadata["nbgrader"] = {"grade": True, "grade_id": grade_id, "locked": False, "points": points,
                                 "schema_version": 3, "solution": True, "task": False}
    return cell


def check_cell(grade_id: str, points: float) -> nbformat.NotebookNode:
    cell = nbformat.v4.new_code_cell(f'{grade_id} = exercise("{grade_id}", {grade_id})')
    cell.metadata["nbgrader"] = {"grade": True, "grade_id": grade_id, "locked": True, "points": points,
                                 "schema_version": 3, "solution": False, "task": False}
    return cell


def small_notebook(path: Path, answers: list[nbformat.NotebookNode]) -> Path:
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("**Why does the baseline help?** Two sentences."), answers[0],
                check_cell("check_returns", 2), *answers[1:], check_cell("check_loss", 1)]
    nbformat.write(nb, path)
    return path


def test_the_guide_lists_answers_rubrics_checks_and_totals(tmp_path: Path):
    nb = small_notebook(tmp_path / "07_small.ipynb", [
        answer_cell("answer_baseline", 3, "It lowers the variance.\n\n" + RUBRIC),
        answer_cell("answer_open", 1, "Any honest attempt.", question="**Your own words.** What did you see?"),
    ])
    [md, page] = guide.write_guides(tmp_path / "out", {"small": [nb]})
    text = md.read_text()
    assert "`answer_baseline` (3 points)" in text and "`answer_open` (1 point)" in text
    assert "> **Why does the baseline help?** Two sentences." in text, "the question of the cell before"
    assert "> **Your own words.** What did you see?" in text, "the question inside the cell"
    assert "> It lowers the variance." in text and "- 2 points: says why the baseline helps" in text
    assert f"**Rubric**: {guide.NO_RUBRIC}." in text.split("`answer_open`")[1], "answer_open has no rubric"
    assert "| `check_returns` | 2 |" in text and "| `check_loss` | 1 |" in text
    assert "Total 7 points: 3 points autograded (checks), 4 points graded by hand (2 answers)." in text
    assert "<li>2 points: says why the baseline helps</li>" in page.read_text()


@pytest.mark.parametrize(
    ("rubric", "message"),
    [
        ("**Rubric** (3 points)\n- 1 point: names it\n- 1 point: explains it", "sum to 2 points, the cell is worth 3"),
        ("**Rubric** (2 points)\n- 1 point: a\n- 2 points: b", "the rubric says 2 points, the cell is worth 3"),
        ("**Rubric**\n- one point: names it", "does not start with 'N point'"),
        ("**Rubric** (3 points)", "has no bullets"),
    ],
)
def test_a_rubric_that_does_not_add_up_names_the_cell(tmp_path: Path, rubric: str, message: str,
                                                       capsys: pytest.CaptureFixture):
    course = tmp_path / "course"
    (course / "source" / "small").mkdir(parents=True)
    small_notebook(course / "source" / "small" / "07_small.ipynb", [answer_cell("answer_baseline", 3, "A.\n" + rubric)])
    with pytest.raises(guide.RubricError, match=message) as error:
        guide.write_guides(tmp_path / "out", guide.source_assignments(course))
    assert "07_small.ipynb, cell 'answer_baseline'" in str(error.value)
    assert not (tmp_path / "out").exists(), "a guide was written although a rubric is wrong"
    assert guide.main([str(tmp_path / "out"), "--course", str(course)]) == 1
    assert "answer_baseline" in capsys.readouterr().err


def test_an_answer_without_its_solution_region_is_named(tmp_path: Path):
    cell = answer_cell("answer_x", 1, "")
    cell.source = "An answer someone wrote without the markers."
    with pytest.raises(guide.RubricError, match="cell 'answer_x'.*BEGIN SOLUTION"):
        guide.read_notebook(small_notebook(tmp_path / "07_small.ipynb", [cell]))


def test_the_guide_reads_every_solved_notebook(tmp_path: Path):
    written = guide.write_guides(tmp_path, guide.source_assignments(None))
    solved = sorted((config.REPO_ROOT / "notebooks" / "solutions").glob("*.ipynb"))
    assert sorted(p.name for p in written) == sorted(f"{p.stem}{ext}" for p in solved for ext in (".md", ".html"))
    for path in solved:
        nb = nbformat.read(path, as_version=4)
        hand = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("solution")
                and c.metadata["nbgrader"].get("grade")]
        text = (tmp_path / f"{path.stem}.md").read_text()
        assert all(f"`{c.metadata['nbgrader']['grade_id']}`" in text for c in hand)


# --- the preprocessors -----------------------------------------------------------------------------------------------

def test_strip_solution_markers_keeps_the_answer_and_drops_the_rubric():
    source = "Question.\n### BEGIN SOLUTION\nThe model answer.\n\n" + RUBRIC + "\n### END SOLUTION\nAfter."
    assert strip_solution_markers(source) == "Question.\nThe model answer.\n\nAfter."
    code = "def f(x):\n    ### BEGIN SOLUTION\n    return 2 * x\n    ### END SOLUTION"
    assert strip_solution_markers(code) == "def f(x):\n    return 2 * x"


def test_restore_missing_checks_puts_each_deleted_check_back_in_its_place():
    nb = nbformat.v4.new_notebook()
    order = ["setup", "euler_step", "check_euler_step", "other", "check_other"]
    nb.cells = [nbformat.v4.new_code_cell(name) for name in ("setup", "euler_step", "other")]
    for cell in nb.cells:
        cell.metadata["nbgrader"] = {"grade_id": cell.source}
    restored = restore_missing_checks(nb, order, {"check_euler_step": 2.0, "check_other": 1.0})
    assert restored == ["check_euler_step", "check_other"]
    assert [c.metadata["nbgrader"]["grade_id"] for c in nb.cells] == order
    assert nb.cells[2].metadata["nbgrader"]["points"] == 2.0 and nb.cells[2].metadata["nbgrader"]["grade"]
    assert MISSING.format(name="check_euler_step", points=2.0) in nb.cells[2].source
    assert restore_missing_checks(nb, order, {"check_euler_step": 2.0, "check_other": 1.0}) == []


def test_the_put_back_check_scores_zero_without_a_hand_grade():
    from nbgrader.utils import determine_grade

    cell = missing_check_cell("check_euler_step", 2.0)
    cell.outputs = [nbformat.v4.new_output("stream", name="stderr", text=MISSING.format(name="x", points=2))]
    assert determine_grade(cell) == (0, 2.0)


def test_alt_text_names_the_committed_figure_or_the_drawn_one():
    shown = nbformat.v4.new_code_cell('show_full_run("02_lr_sweep")')
    drawn = nbformat.v4.new_code_cell("plt.plot(x)\nplt.show()")
    context = "## 3. The learning rate\n\nThe sweep over **five** rates. More text."
    assert alt_text(shown, context) == "The committed full run's figure figures/02_lr_sweep.png: 3. The learning rate"
    expected = "Figure drawn by this cell: The sweep over five rates."
    assert alt_text(drawn, "The sweep over **five** rates. More.") == expected


def test_html_with_alt_describes_only_the_images_without_one():
    markup = '<div><img id="frame" src="x.png"/><img alt="kept" src="y.png"></div>'
    got = html_with_alt(markup, 'Episode "0"')
    assert got == '<div><img alt="Episode &quot;0&quot;" id="frame" src="x.png"/><img alt="kept" src="y.png"></div>'


def test_every_hand_graded_answer_of_the_collection_has_a_rubric_that_adds_up():
    """The solved notebooks themselves: no answer without its rubric, every rubric worth the cell's points."""
    for path in sorted((config.REPO_ROOT / "notebooks" / "solutions").glob("*.ipynb")):
        notebook = guide.read_notebook(path)  # raises RubricError on a rubric that does not add up
        missing = [a.grade_id for a in notebook.answers if a.rubric is None]
        assert not missing, f"{path.name}: no rubric for {missing}"
        assert all(sum(a.rubric_points) == a.points for a in notebook.answers)


def test_what_students_must_not_read_is_the_instructors_alone(tmp_path: Path):
    """On a machine students share: the folders of submissions and grades, and the grading guide's pages."""
    course = tmp_path / "course"
    nbcourse.init(course)
    for name in ("downloaded", "grades", "submitted", "source"):
        assert (course / name).stat().st_mode & 0o777 == 0o700, name
    assert "grades/" in (course / ".gitignore").read_text().split()
    written = guide.write_guides(tmp_path / "guide", guide.source_assignments(course))
    assert (tmp_path / "guide").stat().st_mode & 0o777 == 0o700
    assert written and all(p.stat().st_mode & 0o777 == 0o600 for p in written)
