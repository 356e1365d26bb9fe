"""``python -m helpers.course grading-guide OUT_DIR``: what the grader keeps beside the formgrader.

Per assignment (one per notebook, as ``init`` makes them) a Markdown page and the same page in HTML:
every hand-graded answer (its grade_id, its points, the question, the model answer and the rubric),
then the autograded checks with their points, and the notebook's total points. The rubric follows the
collection's convention: inside the answer cell's solution region, after the model answer, a line
starting with ``**Rubric**`` and one bullet per point or part, each starting with "N point" or
"N points"; the bullets' points sum to the cell's nbgrader points (a mismatch is an error naming the
cell). An answer without a rubric is listed as "no rubric yet".

    python -m helpers.course grading-guide OUT_DIR                      # from notebooks/solutions/
    python -m helpers.course grading-guide OUT_DIR --course COURSE_DIR  # from a course's source/

The pages hold the model answers: keep them away from students.
"""

from __future__ import annotations

import argparse
import html
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

from helpers.config import REPO_ROOT

SOLUTIONS = REPO_ROOT / "notebooks" / "solutions"
BEGIN, END, RUBRIC = "### BEGIN SOLUTION", "### END SOLUTION", "**Rubric**"
BULLET = re.compile(r"^\s*[-*]\s+(?P<points>\d+(?:\.\d+)?)\s+points?\b")
HEADER_POINTS = re.compile(r"\((?P<points>\d+(?:\.\d+)?)\s+points?\)")
NO_RUBRIC = "no rubric yet"


class RubricError(ValueError):
    """A rubric that does not match its cell's points, or cannot be read."""


@dataclass
class Answer:
    """A hand-graded answer cell: ``rubric`` is None when the cell has none yet."""

    grade_id: str
    points: float
    question: str
    model: str
    rubric: str | None
    rubric_points: list[float] = field(default_factory=list)


@dataclass
class Check:
    grade_id: str
    points: float


@dataclass
class NotebookGuide:
    name: str
    answers: list[Answer]
    checks: list[Check]

    @property
    def hand_points(self) -> float:
        return sum(a.points for a in self.answers)

    @property
    def auto_points(self) -> float:
        return sum(c.points for c in self.checks)


def solution_region(source: str, where: str) -> tuple[str, str]:
    """(the text outside the solution region, the text inside it) of a cell's ``source``."""
    lines = source.splitlines()
    marks = [line.strip() for line in lines]
    if BEGIN not in marks or END not in marks or marks.index(BEGIN) > marks.index(END):
        raise RubricError(f"{where}: a hand-graded answer needs a {BEGIN} ... {END} region")
    start, stop = marks.index(BEGIN), marks.index(END)
    outside = "\n".join(lines[:start] + lines[stop + 1:]).strip()
    return outside, "\n".join(lines[start + 1: stop]).strip()


def split_rubric(inside: str, points: float, where: str) -> tuple[str, str | None, list[float]]:
    """(model answer, rubric text or None, each bullet's points) of a solution region; the bullets' points
    must sum to the cell's ``points`` (and to the points the ``**Rubric**`` line names, if it names any)."""
    lines = inside.splitlines()
    at = next((i for i, line in enumerate(lines) if line.lstrip().startswith(RUBRIC)), None)
    if at is None:
        return inside, None, []
    model, rubric = "\n".join(lines[:at]).strip(), lines[at:]
    bullets = [line for line in rubric[1:] if re.match(r"^\s*[-*]\s", line)]
    if not bullets:
        raise RubricError(f"{where}: its rubric has no bullets (one per point or part: '- 1 point: ...')")
    parts = []
    for line in bullets:
        match = BULLET.match(line)
        if match is None:
            raise RubricError(f"{where}: rubric bullet {line.strip()!r} does not start with 'N point' or 'N points'")
        parts.append(float(match["points"]))
    if abs(sum(parts) - points) > 1e-9:
        raise RubricError(f"{where}: the rubric's bullets sum to {sum(parts):g} points, the cell is worth {points:g}")
    named = HEADER_POINTS.search(rubric[0])
    if named and abs(float(named["points"]) - points) > 1e-9:
        raise RubricError(f"{where}: the rubric says {named['points']} points, the cell is worth {points:g}")
    return model, "\n".join(rubric).strip(), parts


def read_notebook(path: Path) -> NotebookGuide:
    """The hand-graded answers and the checks of the solved (source) notebook at ``path``."""
    nb = nbformat.read(path, as_version=4)
    answers, checks, previous = [], [], ""
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade") and meta.get("solution"):
            where = f"{path.name}, cell {meta.get('grade_id')!r}"
            points = float(meta.get("points", 0))
            outside, inside = solution_region(cell.source, where)
            model, rubric, parts = split_rubric(inside, points, where)
            answers.append(Answer(meta["grade_id"], points, outside or previous, model, rubric, parts))
        elif meta.get("grade"):
            checks.append(Check(meta["grade_id"], float(meta.get("points", 0))))
        if cell.cell_type == "markdown" and not meta.get("grade"):
            previous = cell.source.strip()
    return NotebookGuide(path.stem, answers, checks)


def _quote(text: str) -> str:
    """``text`` as a Markdown quote, its headings turned into bold lines (the guide keeps its own headings)."""
    lines = [re.sub(r"^#+\s+(.*)$", r"**\1**", line) for line in text.splitlines()]
    return "\n".join(f"> {line}" if line else ">" for line in lines)


def _points(value: float) -> str:
    return f"{value:g} point" + ("" if value == 1 else "s")


def markdown(assignment: str, notebooks: list[NotebookGuide]) -> str:
    """The grading guide of ``assignment`` as Markdown."""
    out = [f"# Grading guide: {assignment}", "",
           "For the grader only: it holds the model answers. Grade each answer in the formgrader by its rubric.", ""]
    for nb in notebooks:
        out += [f"## {nb.name}", "",
                f"Total {_points(nb.auto_points + nb.hand_points)}: {_points(nb.auto_points)} autograded (checks), "
                f"{_points(nb.hand_points)} graded by hand ({len(nb.answers)} "
                f"{'answer' if len(nb.answers) == 1 else 'answers'}).", ""]
        for a in nb.answers:
            out += [f"### `{a.grade_id}` ({_points(a.points)})", "", "**Question**", "", _quote(a.question) or "> -",
                    "", "**Model answer**", "", _quote(a.model) or "> (none written)", ""]
            out += [a.rubric, ""] if a.rubric else [f"**Rubric**: {NO_RUBRIC}.", ""]
        out += ["### Autograded checks", "", "| grade_id | points |", "|---|---|"]
        out += [f"| `{c.grade_id}` | {c.points:g} |" for c in nb.checks] or ["| (none) | 0 |"]
        out += [""]
    return "\n".join(out)


STYLE = """body{font-family:sans-serif;max-width:52em;margin:1em auto;padding:0 1em;line-height:1.45}
blockquote{border-left:4px solid #ccc;margin:0;padding:0 1em;color:#333}
table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 8px}
h3{border-top:1px solid #ddd;padding-top:.6em}code{background:#f3f3f3}"""


def to_html(title: str, text: str) -> str:
    """``text`` (Markdown) as a standalone HTML page, by the Markdown renderer nbconvert uses (mistune)."""
    import mistune

    body = mistune.create_markdown(plugins=["table"])(text)
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
            f"<style>{STYLE}</style></head><body>\n{body}</body></html>\n")


def source_assignments(course: Path | None) -> dict[str, list[Path]]:
    """Assignment -> its solved notebooks: a course's ``source/<assignment>/``, else one per notebook."""
    if course is None:
        return {p.stem: [p] for p in sorted(SOLUTIONS.glob("*.ipynb"))}
    source = Path(course) / "source"
    if not source.is_dir():
        raise RubricError(f"{course} has no source/ folder: is it a course made by `python -m helpers.course init`?")
    return {d.name: sorted(d.glob("*.ipynb")) for d in sorted(source.iterdir()) if d.is_dir()}


def write_guides(out: Path, assignments: dict[str, list[Path]]) -> list[Path]:
    """Write ``<assignment>.md`` and ``<assignment>.html`` under ``out`` for every assignment; return the paths.

    Every notebook is read (and its rubrics checked) before anything is written."""
    pages = {name: markdown(name, [read_notebook(p) for p in paths]) for name, paths in assignments.items()}
    out.mkdir(parents=True, exist_ok=True)
    out.chmod(0o700)  # it holds the model answers: the grader's alone on a shared machine
    written = []
    for name, text in pages.items():
        for path, body in ((out / f"{name}.md", text), (out / f"{name}.html", to_html(f"Grading guide: {name}", text))):
            path.write_text(body)
            path.chmod(0o600)
            written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m helpers.course grading-guide", description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", type=Path, help="where the pages go (keep it away from students)")
    parser.add_argument("--course", type=Path, default=None,
                        help="read a course's source/ instead of notebooks/solutions/")
    args = parser.parse_args(argv)
    try:
        written = write_guides(args.out_dir, source_assignments(args.course))
    except RubricError as e:
        print(f"grading-guide: {e}", file=sys.stderr)
        return 1
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
