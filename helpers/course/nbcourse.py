"""``python -m helpers.course init COURSE_DIR``: an nbgrader course for the whole collection.

One assignment per notebook, named as the notebook (``source/02_reinforce/02_reinforce.ipynb``): each
notebook is a week's work with its own due date, released, collected, graded and returned on its own
(nbgrader keeps due dates, late penalties and feedback per assignment).

The course gets the repository's ``nbgrader_config.py`` (fast grading, the course's preprocessors, the
per-question export, zip_collect's file names) and its own lines: the exchange inside the course
(``COURSE_DIR/exchange``). Its modes keep students out of the instructor's files on a shared machine:
the course directory can be traversed but not listed, the folders of model answers, submissions,
grades and feedback (and the gradebook) are the instructor's alone, and the exchange is sticky and
world-writable like /tmp (nbgrader needs every student to write there; the sticky bit keeps one user
from moving another's files).
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from helpers.config import REPO_ROOT

SOLUTIONS = REPO_ROOT / "notebooks" / "solutions"
CONFIG = REPO_ROOT / "nbgrader_config.py"
EXCHANGE = "exchange"
PRIVATE = ("source", "release", "submitted", "autograded", "feedback", "solution", "downloaded", "grades")
"""The instructor's folders (nbgrader's names; ``downloaded/`` for zip_collect, ``grades/`` for the exports), made
private before anything fills them: students share the machine."""
COURSE_MODE, PRIVATE_MODE, EXCHANGE_MODE, GRADEBOOK_MODE = 0o711, 0o700, 0o1777, 0o600

GITIGNORE = """\
# Student data and what nbgrader makes from it: never in the course's repository.
submitted/
autograded/
feedback/
downloaded/
grades/
exchange/
gradebook.db
gradebook.db-journal
release/
solution/
*.zip
.ipynb_checkpoints/
__pycache__/
"""

COURSE_CONFIG = """

# --- this course (written by python -m helpers.course init) ---
# The exchange is inside the course (not /usr/local/share/nbgrader/exchange): a student's
# nbgrader_config.py names the same folder (c.Exchange.root) and course id.
c.Exchange.root = os.path.join(os.path.dirname(os.path.abspath(__file__)), {exchange!r})
"""


class CourseError(ValueError):
    """The course cannot be made where it was asked for."""


def assignments(solutions: Path = SOLUTIONS) -> dict[str, Path]:
    """Assignment name -> solved notebook: one assignment per notebook, named as the notebook."""
    found = {p.stem: p for p in sorted(solutions.glob("*.ipynb"))}
    if not found:
        raise CourseError(f"no solved notebooks in {solutions}")
    return found


def init(course: Path, solutions: Path = SOLUTIONS) -> dict[str, Path]:
    """Make the course at ``course`` (which must not exist, or be an empty folder); return its assignments."""
    course = Path(course)
    if course.exists() and (not course.is_dir() or any(course.iterdir())):
        what = "a file" if not course.is_dir() else "a folder that is not empty"
        raise CourseError(f"{course} is {what}: give a new folder for the course (init never overwrites one)")
    found = assignments(solutions)
    try:
        import nbgrader  # noqa: F401 (the course is nbgrader's: check before making anything)
    except ImportError as e:
        raise CourseError("a course needs nbgrader: pip install -r requirements-instructor.txt") from e
    course.mkdir(parents=True, exist_ok=True)
    course.chmod(COURSE_MODE)
    for name in PRIVATE:
        (course / name).mkdir(mode=PRIVATE_MODE)
        (course / name).chmod(PRIVATE_MODE)
    for name, path in found.items():
        (course / "source" / name).mkdir()
        shutil.copy(path, course / "source" / name / path.name)
    (course / EXCHANGE).mkdir()
    (course / EXCHANGE).chmod(EXCHANGE_MODE)
    (course / "nbgrader_config.py").write_text(CONFIG.read_text() + COURSE_CONFIG.format(exchange=EXCHANGE))
    (course / ".gitignore").write_text(GITIGNORE)
    _gradebook(course, list(found))
    return found


def _gradebook(course: Path, names: list[str]) -> None:
    """The gradebook with every assignment in it (due dates: ``nbgrader db assignment add NAME --duedate=...``)."""
    from nbgrader.api import Gradebook

    db = course / "gradebook.db"
    with Gradebook(f"sqlite:///{db}", course_id=_course_id()) as gb:
        for name in names:
            gb.update_or_create_assignment(name)
    db.chmod(GRADEBOOK_MODE)


def _course_id() -> str:
    """The course id the repository's nbgrader_config.py sets."""
    for line in CONFIG.read_text().splitlines():
        if line.startswith("c.CourseDirectory.course_id"):
            return line.split("=", 1)[1].strip().strip("\"'")
    raise CourseError(f"{CONFIG} sets no c.CourseDirectory.course_id")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m helpers.course init", description=__doc__.splitlines()[0])
    parser.add_argument("course_dir", type=Path, help="a new (or empty) folder for the course")
    args = parser.parse_args(argv)
    try:
        found = init(args.course_dir)
    except CourseError as e:
        print(f"init: {e}", file=sys.stderr)
        return 2
    print(f"{args.course_dir}: course {_course_id()!r}, {len(found)} assignments: {', '.join(found)}")
    print(f"exchange: {args.course_dir / EXCHANGE}; next: cd {args.course_dir} && nbgrader generate_assignment NAME")
    return 0


if __name__ == "__main__":
    sys.exit(main())
