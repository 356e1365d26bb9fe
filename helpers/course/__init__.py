"""The instructor's commands: the student kit, the nbgrader course, the grading guide.

    python -m helpers.course student-kit OUT_DIR   # what a student gets: no model answer in it
    python -m helpers.course init COURSE_DIR       # an nbgrader course for the whole collection
    python -m helpers.course grading-guide OUT_DIR # rubrics and model answers, for the grader only

Each command lives in its own module (``kit``, ``nbcourse``, ``guide``) and parses its own arguments;
``python -m helpers.course COMMAND --help`` tells them.
"""

from __future__ import annotations

COMMANDS: dict[str, tuple[str, str]] = {
    "student-kit": ("helpers.course.kit", "what a student gets: notebooks, figures, the package, their requirements"),
    "init": ("helpers.course.nbcourse", "an nbgrader course for the whole collection, its exchange inside it"),
    "grading-guide": ("helpers.course.guide", "each hand-graded answer's rubric and model answer, per assignment"),
}
"""Each command: the module whose ``main(argv)`` runs it, and one line for ``--help``."""
