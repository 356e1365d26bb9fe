"""``nbgrader export``: one CSV row per student and question, with a "still to grade" flag.

The course's nbgrader_config.py selects it (``c.ExportApp.plugin_class``)::

    nbgrader export                          # grades/grades_per_question.csv
    nbgrader export --to=week2.csv --assignment=02_reinforce

nbgrader's own CSV export (``--ExportApp.plugin_class=nbgrader.plugins.CsvExportPlugin``) gives one row
per student and assignment; this one says which answer earned what, and which are still to grade:
a written answer nobody has graded yet, whose score is not final.
"""

from __future__ import annotations

import csv
from collections.abc import Iterator
from pathlib import Path

from nbgrader.api import Gradebook
from nbgrader.plugins import ExportPlugin

COLUMNS = (
    "student", "assignment", "notebook", "grade_id", "graded_by", "score", "max_score",
    "needs_manual_grade", "still_to_grade",
)
DEFAULT_DESTINATION = "grades/grades_per_question.csv"


def rows(gradebook: Gradebook, assignments: list[str] | None = None,
         students: list[str] | None = None) -> Iterator[dict[str, object]]:
    """One row per grade of every submission (of ``assignments`` and ``students`` when given), in
    assignment, student, notebook order. ``graded_by`` is ``hand`` for a written answer (an nbgrader
    solution cell with points) and ``autograder`` for a check; ``still_to_grade`` is ``yes`` while nbgrader
    waits for a hand grade (the score then counts 0 in nbgrader's totals)."""
    for assignment in gradebook.assignments:
        if assignments and assignment.name not in assignments:
            continue
        for submission in sorted(assignment.submissions, key=lambda s: s.student.id):
            if students and submission.student.id not in students:
                continue
            for notebook in submission.notebooks:
                for grade in sorted(notebook.grades, key=lambda g: g.cell.id):
                    hand = grade.cell.cell_type == "markdown" or grade.name in _solution_names(notebook)
                    yield {
                        "student": submission.student.id,
                        "assignment": assignment.name,
                        "notebook": notebook.name,
                        "grade_id": grade.name,
                        "graded_by": "hand" if hand else "autograder",
                        "score": _number(grade.score),
                        "max_score": _number(grade.max_score),
                        "needs_manual_grade": "yes" if grade.needs_manual_grade else "no",
                        "still_to_grade": "yes" if grade.needs_manual_grade or grade.score is None else "no",
                    }


def _solution_names(notebook) -> set[str]:
    return {cell.name for cell in notebook.notebook.solution_cells}


def _number(value: float | None) -> str:
    return "" if value is None else f"{float(value):g}"


class QuestionCsvExportPlugin(ExportPlugin):
    """nbgrader export plugin: ``rows`` of the gradebook to the CSV ``--to`` (default ``DEFAULT_DESTINATION``)."""

    def export(self, gradebook: Gradebook) -> None:
        dest = self.to or DEFAULT_DESTINATION
        wanted = [str(a) for a in self.assignment] or None
        who = [str(s) for s in self.student] or None
        self.log.info("Exporting one row per question to %s", dest)
        Path(dest).parent.mkdir(mode=0o700, parents=True, exist_ok=True)  # grades are the instructor's alone
        with open(dest, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=COLUMNS)
            writer.writeheader()
            count = todo = 0
            for row in rows(gradebook, wanted, who):
                writer.writerow(row)
                count += 1
                todo += row["still_to_grade"] == "yes"
        self.log.info("%d rows, %d still to grade", count, todo)
