"""A term on a course made by ``python -m helpers.course init``, with nbgrader's own commands.

One course, its exchange inside it, notebook 00 (the smallest), and students with homes of their own:
the instructor generates and releases the assignment; alice fetches it, makes a slip in ``euler_step``
and writes an answer to a written question; carol hands in the right answers with the check cell
deleted; both submit; the instructor collects, autogrades, grades the written answers through
nbgrader's Gradebook, generates the feedback, regrades alice and generates it again with ``--force``,
and releases it; alice fetches her feedback. Then: the per-question export, the solutions release and
``zip_collect`` of two submissions downloaded from a learning platform.

Today's notebook 00 has no written question, so the course's copy gets one, with a model answer and a
rubric as the collection's convention writes them.
"""

from __future__ import annotations

import csv
import html
import os
import re
import subprocess
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path

import nbformat
import pytest

pytest.importorskip("nbgrader", reason="the instructor's tools: pip install -r requirements-instructor.txt")

from helpers.course import nbcourse  # noqa: E402
from helpers.course.preprocessors import MISSING  # noqa: E402
from tests.test_nbgrader import WRONG, solution_sources  # noqa: E402

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("course-cycle")]

NAME = "00_cartpole_environment"
ASSIGNMENT = NAME
EXERCISE, RIGHT, SLIP, HINT_WORDS = WRONG[NAME]
ANSWER_ID = "answer_clip"
MODEL = "The clip at one newton stops the controller: it asks for more force than the cart may apply."
ANSWER_CELL = f"""### BEGIN SOLUTION
{MODEL}

**Rubric** (2 points)
- 1 point: says the requested force exceeds the bound
- 1 point: says the clipped force is too small to bring the cart under the pole
### END SOLUTION"""
QUESTION = "**Why does the tilted start fail with the one-newton bound?** Answer in two sentences."
ALICE_ANSWER = "The controller wants more than 1 N, and the env clips it, so the cart cannot catch the pole."


def add_written_question(path: Path) -> None:
    """Append a question and a hand-graded answer cell (2 points, with a rubric) to the source notebook."""
    nb = nbformat.read(path, as_version=4)
    question = nbformat.v4.new_markdown_cell(QUESTION)
    question.metadata["nbgrader"] = {"grade": False, "grade_id": "question_clip", "locked": True,
                                     "schema_version": 3, "solution": False, "task": False}
    answer = nbformat.v4.new_markdown_cell(ANSWER_CELL)
    answer.metadata["nbgrader"] = {"grade": True, "grade_id": ANSWER_ID, "locked": False, "points": 2,
                                   "schema_version": 3, "solution": True, "task": False}
    nb.cells += [question, answer]
    nbformat.write(nb, path)


def run(cwd: Path, home: Path, *args: str) -> subprocess.CompletedProcess:
    """``nbgrader ARGS`` in ``cwd`` as the user whose home is ``home`` (grading mode from the course's config)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PG_MODE", "PG_STRICT", "PG_GRADING_MODE")}
    env["HOME"] = str(home)
    result = subprocess.run([sys.executable, "-m", "nbgrader", *args], cwd=cwd, env=env,
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, f"nbgrader {' '.join(args)} failed:\n{result.stdout[-3000:]}{result.stderr[-3000:]}"
    return result


@dataclass
class Term:
    root: Path
    course: Path
    instructor: Path
    students: dict[str, Path]
    points: dict[str, float]
    first_feedback: str

    def nbgrader(self, *args: str) -> subprocess.CompletedProcess:
        return run(self.course, self.instructor, *args)

    def student(self, who: str, *args: str) -> subprocess.CompletedProcess:
        return run(self.students[who], self.students[who], *args, f"--student={who}")


def student_home(root: Path, who: str, exchange: Path) -> Path:
    home = root / who
    home.mkdir()
    (home / "nbgrader_config.py").write_text(
        f"c = get_config()\nc.Exchange.root = {str(exchange)!r}\nc.CourseDirectory.course_id = 'policy-gradients'\n"
    )
    return home


def fill(path: Path, answers: dict[str, str], delete: str | None = None) -> None:
    nb = nbformat.read(path, as_version=4)
    if delete is not None:
        nb.cells = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") != delete]
    for cell in nb.cells:
        grade_id = cell.metadata.get("nbgrader", {}).get("grade_id")
        if grade_id in answers:
            cell.source = answers[grade_id]
    nbformat.write(nb, path)


def set_manual(course: Path, student: str, grade_id: str, score: float) -> None:
    """A hand grade, as the formgrader saves one."""
    from nbgrader.api import Gradebook

    with Gradebook(f"sqlite:///{course / 'gradebook.db'}", course_id="policy-gradients") as gb:
        grade = gb.find_grade(grade_id, NAME, ASSIGNMENT, student)
        grade.manual_score = score
        grade.needs_manual_grade = False
        gb.db.commit()


def hand_graded(path: Path) -> set[str]:
    """The grade ids of the notebook's hand-graded answers."""
    nb = nbformat.read(path, as_version=4)
    return {c.metadata["nbgrader"]["grade_id"] for c in nb.cells
            if c.metadata.get("nbgrader", {}).get("grade") and c.metadata["nbgrader"].get("solution")}


def source_points(path: Path) -> dict[str, float]:
    nb = nbformat.read(path, as_version=4)
    return {c.metadata["nbgrader"]["grade_id"]: float(c.metadata["nbgrader"]["points"])
            for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade")}


@pytest.fixture(scope="module")
def term(tmp_path_factory: pytest.TempPathFactory) -> Term:
    root = tmp_path_factory.mktemp("term")
    course = root / "course"
    nbcourse.init(course)
    source = course / "source" / ASSIGNMENT / f"{NAME}.ipynb"
    add_written_question(source)
    instructor = root / "instructor"
    instructor.mkdir()
    students = {who: student_home(root, who, course / nbcourse.EXCHANGE) for who in ("alice", "carol")}
    t = Term(root, course, instructor, students, source_points(source), "")

    t.nbgrader("generate_assignment", ASSIGNMENT)
    t.nbgrader("release_assignment", ASSIGNMENT)
    right = solution_sources(NAME)
    for who in students:
        t.student(who, "fetch_assignment", ASSIGNMENT)
    fetched = {who: home / ASSIGNMENT / f"{NAME}.ipynb" for who, home in students.items()}
    fill(fetched["alice"], {EXERCISE: right[EXERCISE].replace(RIGHT, SLIP), ANSWER_ID: ALICE_ANSWER})
    fill(fetched["carol"], {**right, ANSWER_ID: ALICE_ANSWER}, delete=f"check_{EXERCISE}")
    for who in students:
        t.student(who, "submit", ASSIGNMENT)

    t.nbgrader("collect", ASSIGNMENT)
    t.nbgrader("autograde", ASSIGNMENT)
    set_manual(course, "alice", ANSWER_ID, 1)
    set_manual(course, "carol", ANSWER_ID, 2)
    for other in hand_graded(source) - {ANSWER_ID}:  # the notebook's own written answers, graded in full
        for who in students:
            set_manual(course, who, other, t.points[other])
    t.nbgrader("generate_feedback", ASSIGNMENT)
    t.first_feedback = feedback_page(course, "alice")
    set_manual(course, "alice", ANSWER_ID, 2)  # regraded after a second look
    t.nbgrader("generate_feedback", ASSIGNMENT, "--force")
    t.nbgrader("release_feedback", ASSIGNMENT)
    t.student("alice", "fetch_feedback", ASSIGNMENT)
    return t


def feedback_page(course: Path, student: str) -> str:
    return (course / "feedback" / student / ASSIGNMENT / f"{NAME}.html").read_text()


def text_of(page: str) -> str:
    """The page's text, its tags and runs of spaces each one space, its lines kept."""
    return re.sub(r"[ \t]+", " ", html.unescape(re.sub(r"<[^>]+>", " ", page)))


def test_the_course_keeps_the_exchange_inside_it_with_safe_modes(term: Term):
    exchange = term.course / nbcourse.EXCHANGE
    assert (exchange / "policy-gradients" / "outbound" / ASSIGNMENT / f"{NAME}.ipynb").exists()
    assert exchange.stat().st_mode & 0o7777 == 0o1777, "the exchange lost its sticky bit"
    assert (term.course / "submitted").stat().st_mode & 0o077 == 0, "submissions readable by other users"
    assert (term.course / "gradebook.db").stat().st_mode & 0o077 == 0, "the gradebook readable by other users"
    ignored = (term.course / ".gitignore").read_text().split()
    assert {"submitted/", "autograded/", "feedback/", "gradebook.db", "exchange/"} <= set(ignored)


def test_scores_after_autograde_and_hand_grades(term: Term):
    from nbgrader.api import Gradebook

    source = term.course / "source" / ASSIGNMENT / f"{NAME}.ipynb"
    hand = hand_graded(source)
    checks = sum(v for k, v in term.points.items() if k not in hand)
    others = sum(v for k, v in term.points.items() if k in hand and k != ANSWER_ID)
    lost = term.points[f"check_{EXERCISE}"]
    with Gradebook(f"sqlite:///{term.course / 'gradebook.db'}", course_id="policy-gradients") as gb:
        alice = gb.find_submission_notebook(NAME, ASSIGNMENT, "alice")
        assert (alice.code_score, alice.max_code_score) == (checks - lost, checks)
        assert (alice.written_score, alice.max_written_score) == (2 + others, 2 + others)
        assert not alice.needs_manual_grade
    autograded = nbformat.read(term.course / "autograded" / "alice" / ASSIGNMENT / f"{NAME}.ipynb", as_version=4)
    printed = "".join(o.get("text", "") for c in autograded.cells for o in c.get("outputs", []))
    assert "Mode: fast" in printed, "autograde did not run in the course's grading mode"


def test_regrading_needs_force_and_the_student_receives_the_new_grade(term: Term):
    first, last = text_of(term.first_feedback), text_of(feedback_page(term.course, "alice"))
    assert re.search(r"Written response \(Score: 1\.0 / 2\.0\)", first), first[:2000]
    assert re.search(r"Written response \(Score: 2\.0 / 2\.0\)", last), last[:2000]
    fetched = list((term.students["alice"] / ASSIGNMENT / "feedback").glob(f"*/{NAME}.html"))
    assert len(fetched) == 1, "fetch_feedback brought no page (or several)"
    received = text_of(fetched[0].read_text())
    hint = next(line for line in received.splitlines() if f"[not yet] {EXERCISE}:" in line)
    assert HINT_WORDS in hint, hint
    assert "Written response (Score: 2.0 / 2.0)" in " ".join(received.split())
    assert ALICE_ANSWER in " ".join(received.split())
    assert MODEL not in received and "Rubric" not in received, "the model answer reached the student"


def test_a_deleted_check_cell_is_named_scored_zero_and_not_left_to_grade(term: Term):
    from nbgrader.api import Gradebook

    name = f"check_{EXERCISE}"
    with Gradebook(f"sqlite:///{term.course / 'gradebook.db'}", course_id="policy-gradients") as gb:
        grade = gb.find_grade(name, NAME, ASSIGNMENT, "carol")
        assert (grade.auto_score, grade.needs_manual_grade) == (0, False)
        assert not gb.find_submission_notebook(NAME, ASSIGNMENT, "carol").needs_manual_grade
        assert not gb.find_submission(ASSIGNMENT, "carol").needs_manual_grade
    page = " ".join(text_of(feedback_page(term.course, "carol")).split())
    assert MISSING.format(name=name, points=term.points[name]) in page


def test_feedback_reads_hints_wrap_and_every_image_has_alternative_text(term: Term):
    page = feedback_page(term.course, "alice")
    styles = " ".join(re.findall(r"<style[^>]*>(.*?)</style>", page, flags=re.S))
    rules = [rule.split("{", 1) for rule in styles.split("}") if "{" in rule]
    wraps = [selector for selector, body in rules if "output_stderr" in selector and "pre-wrap" in body]
    assert wraps, "no rule wraps the hints (stderr) in their box"
    images = re.findall(r"<img\b[^>]*>", page)
    assert images, "notebook 00's feedback shows no figure: nothing to check"
    for tag in images:
        alt = re.search(r'\balt="([^"]*)"', tag)
        assert alt and alt.group(1).strip(), f"an image without alternative text: {tag[:120]}"
        assert "No description has been provided" not in alt.group(1), "nbconvert's placeholder, not a description"


def test_export_gives_one_row_per_question_with_a_still_to_grade_flag(term: Term):
    from nbgrader.api import Gradebook

    with Gradebook(f"sqlite:///{term.course / 'gradebook.db'}", course_id="policy-gradients") as gb:
        grade = gb.find_grade(ANSWER_ID, NAME, ASSIGNMENT, "carol")
        grade.manual_score, grade.needs_manual_grade = None, True  # carol's answer back on the pile
        gb.db.commit()
    term.nbgrader("export", "--to=per_question.csv")
    with (term.course / "per_question.csv").open(newline="") as f:
        got = {(r["student"], r["grade_id"]): r for r in csv.DictReader(f)}
    assert set(got) == {(s, g) for s in ("alice", "carol") for g in term.points}
    assert got["alice", ANSWER_ID]["score"] == "2" and got["alice", ANSWER_ID]["still_to_grade"] == "no"
    assert got["carol", ANSWER_ID]["still_to_grade"] == "yes"
    assert got["carol", ANSWER_ID]["graded_by"] == "hand"
    assert got["alice", f"check_{EXERCISE}"]["score"] == "0"
    assert got["alice", f"check_{EXERCISE}"]["graded_by"] == "autograder"
    assert {r["max_score"] for (s, g), r in got.items() if g == ANSWER_ID} == {"2"}


def test_released_solutions_carry_no_markers_and_no_rubric(term: Term):
    term.nbgrader("generate_solution", ASSIGNMENT, "--force")
    nb = nbformat.read(term.course / "solution" / ASSIGNMENT / f"{NAME}.ipynb", as_version=4)
    text = "\n".join(c.source for c in nb.cells)
    assert "BEGIN SOLUTION" not in text and "END SOLUTION" not in text and "Rubric" not in text
    assert MODEL in text and "f = min(max(float(force), -1.0), 1.0)" in text, "the solutions lost the answers"


def test_zip_collect_files_two_downloaded_submissions(term: Term):
    released = term.course / "release" / ASSIGNMENT / f"{NAME}.ipynb"
    archive = term.course / "downloaded" / ASSIGNMENT / "archive"
    archive.mkdir(parents=True)
    with zipfile.ZipFile(archive / "platform_download.zip", "w") as z:
        for who in ("dan", "erin"):
            nb = nbformat.read(released, as_version=4)
            nb.metadata["handed_in_by"] = who
            z.writestr(f"{who}__{NAME}.ipynb", nbformat.writes(nb))
    term.nbgrader("zip_collect", ASSIGNMENT)
    for who in ("dan", "erin"):
        got = nbformat.read(term.course / "submitted" / who / ASSIGNMENT / f"{NAME}.ipynb", as_version=4)
        assert got.metadata["handed_in_by"] == who
