"""nbgrader preprocessors of the course (registered in nbgrader_config.py).

- ``RestoreMissingChecks`` (autograde): a check cell deleted from a submission is put back as a cell that
  names it and scores 0, so the submission does not wait for a hand grade that no box can give.
- ``FeedbackStyle`` (generate_feedback): long hints wrap inside their output box.
- ``FigureAltText`` (generate_feedback): every image output gets alternative text.
- ``StripSolutionMarkers`` (generate_solution): the solution markers and the rubrics leave the solutions.
"""

from __future__ import annotations

import re
from html import escape

from nbconvert.preprocessors import Preprocessor
from nbformat import NotebookNode
from nbformat.v4 import new_code_cell
from traitlets import Bool

BEGIN, END, RUBRIC = "### BEGIN SOLUTION", "### END SOLUTION", "**Rubric**"

MISSING = "[missing] {name}: this check cell was deleted from the submission, so it scores 0 of {points:g}."
"""What the put-back cell prints on stderr (nbgrader scores a test cell that writes to stderr 0)."""


def _grade_id(cell: NotebookNode) -> str | None:
    return cell.metadata.get("nbgrader", {}).get("grade_id")


def missing_check_cell(name: str, points: float) -> NotebookNode:
    """A locked test cell ``name`` worth ``points`` that says it was missing and scores 0."""
    message = MISSING.format(name=name, points=points)
    cell = new_code_cell(f"import sys\n\nprint({message!r}, file=sys.stderr)")
    cell.metadata = NotebookNode({
        "deletable": False,
        "editable": False,
        "nbgrader": {"grade": True, "grade_id": name, "locked": True, "points": points, "schema_version": 3,
                     "solution": False, "task": False},
    })
    return cell


def restore_missing_checks(nb: NotebookNode, source_order: list[str], checks: dict[str, float]) -> list[str]:
    """Insert a ``missing_check_cell`` for every check of ``checks`` (grade_id -> points) absent from ``nb``.

    Each goes after the nearest cell before it in ``source_order`` (the grade_ids of the source notebook, in
    order) that the submission still has, or first if none is left. Returns the restored grade_ids.
    """
    present = {_grade_id(c) for c in nb.cells} - {None}
    restored = []
    for name in source_order:
        if name not in checks or name in present:
            continue
        before = source_order[: source_order.index(name)]
        at = 0
        for i, cell in enumerate(nb.cells):
            if _grade_id(cell) in before:
                at = i + 1
        nb.cells.insert(at, missing_check_cell(name, checks[name]))
        present.add(name)
        restored.append(name)
    return restored


class RestoreMissingChecks(Preprocessor):
    """Autograde: put back each deleted check cell as one that names it and scores 0 (see ``restore_missing_checks``).

    Runs after nbgrader's ``OverwriteCells``, which restores the check cells that are there but leaves the
    deleted ones out: nbgrader then keeps their grades "needs manual grade" with no box to clear them.
    """

    enabled = Bool(True).tag(config=True)

    def preprocess(self, nb: NotebookNode, resources: dict) -> tuple[NotebookNode, dict]:
        from nbgrader.api import Gradebook

        info = resources["nbgrader"]
        with Gradebook(info["db_url"]) as gb:
            source = gb.find_notebook(info["notebook"], info["assignment"])
            order = [cell.name for cell in source.source_cells]
            solutions = {cell.name for cell in source.solution_cells}
            checks = {
                cell.name: float(cell.max_score)
                for cell in source.grade_cells
                if cell.cell_type == "code" and cell.name not in solutions
            }
        for name in restore_missing_checks(nb, order, checks):
            self.log.warning("%s: check cell %s was deleted; it scores 0", info["notebook"], name)
        return nb, resources


FEEDBACK_CSS = """
/* helpers.course: a check's hint (stderr) and every other text output wrap inside their box. nbgrader's
   feedback page widens the prompt to 21ex while the output keeps calc(100% - 14ex): the output may shrink. */
div.output_area div.output_subarea { flex: 1 1 0; min-width: 0; max-width: none; }
div.output_area pre, div.output_stderr pre, div.output_text pre {
  white-space: pre-wrap;
  overflow-wrap: break-word;
  word-break: normal;
}
div.output_area img { max-width: 100%; height: auto; }
"""


class FeedbackStyle(Preprocessor):
    """generate_feedback: add ``FEEDBACK_CSS`` to the page's inlined styles (after nbconvert's ``CSSHTMLHeader``)."""

    enabled = Bool(True).tag(config=True)

    def preprocess(self, nb: NotebookNode, resources: dict) -> tuple[NotebookNode, dict]:
        inlining = resources.setdefault("inlining", {})
        inlining["css"] = [*inlining.get("css", []), FEEDBACK_CSS]
        return nb, resources


IMAGE_TYPES = ("image/png", "image/jpeg")
FULL_RUN = re.compile(r"show_full_run\(\s*[\"']([\w.-]+)[\"']")


def _first_sentence(markdown: str, limit: int = 160) -> str:
    """The first heading or sentence of ``markdown``, without its markup."""
    block = next((b for b in markdown.strip().split("\n\n") if b.strip()), "")
    heading = block.lstrip().startswith("#")
    text = re.sub(r"\[([^]]*)\]\([^)]*\)", r"\1", block.splitlines()[0] if heading and block else block)
    text = " ".join(re.sub(r"[#*`$]", "", text).split())
    if not heading:
        text = re.split(r"(?<=[a-z)\]][.?!:])\s", text, maxsplit=1)[0]
    return text if len(text) <= limit else text[: limit - 1].rstrip() + "…"


def alt_text(cell: NotebookNode, context: str) -> str:
    """Alternative text for an image of code cell ``cell`` with no alt of its own.

    A committed figure shown with ``show_full_run("name")`` is named as the committed full run's
    ``figures/name.png``; any other image is the figure the cell drew. ``context`` (the text of the
    markdown cell before it) says what the figure is about.
    """
    committed = FULL_RUN.search(cell.source)
    what = (
        f"The committed full run's figure figures/{committed.group(1)}.png"
        if committed
        else "Figure drawn by this cell"
    )
    about = _first_sentence(context)
    return f"{what}: {about}" if about else what


class FigureAltText(Preprocessor):
    """generate_feedback: give every PNG or JPEG output, and every ``<img>`` of an HTML output (an animation's
    player), without alternative text one (``alt_text``).

    nbconvert's templates read an image's alt text from the output's metadata (``metadata[mime]["alt"]``);
    an alt text already there is kept.
    """

    enabled = Bool(True).tag(config=True)

    def preprocess(self, nb: NotebookNode, resources: dict) -> tuple[NotebookNode, dict]:
        context = ""
        for cell in nb.cells:
            if cell.cell_type == "markdown":
                context = cell.source
                continue
            for output in cell.get("outputs", []):
                data = output.get("data", {})
                for mime in IMAGE_TYPES:
                    if mime in data:
                        meta = output.setdefault("metadata", NotebookNode()).setdefault(mime, NotebookNode())
                        meta.setdefault("alt", alt_text(cell, context))
                if "text/html" in data:
                    data["text/html"] = html_with_alt("".join(data["text/html"]), alt_text(cell, context))
        return nb, resources


IMG_WITHOUT_ALT = re.compile(r"<img\b(?![^>]*\balt\s*=)", re.IGNORECASE)


def html_with_alt(markup: str, alt: str) -> str:
    """``markup`` with ``alt`` given to every ``<img>`` that has no alt text (e.g. an animation's frame)."""
    return IMG_WITHOUT_ALT.sub(lambda _: f'<img alt="{escape(alt, quote=True)}"', markup)


def strip_solution_markers(source: str) -> str:
    """``source`` without its solution marker lines, and without each rubric (a line starting ``**Rubric**``
    inside a solution region, up to the region's end)."""
    out, inside, rubric = [], False, False
    for line in source.splitlines(keepends=True):
        marker = line.strip()
        if marker == BEGIN:
            inside, rubric = True, False
        elif marker == END:
            inside = rubric = False
        elif inside and line.lstrip().startswith(RUBRIC):
            rubric = True
        elif not rubric:
            out.append(line)
    return "".join(out).strip("\n")


class StripSolutionMarkers(Preprocessor):
    """generate_solution: every cell without its solution markers and rubric (``strip_solution_markers``)."""

    enabled = Bool(True).tag(config=True)

    def preprocess_cell(self, cell: NotebookNode, resources: dict, index: int) -> tuple[NotebookNode, dict]:
        if BEGIN in cell.source:
            cell.source = strip_solution_markers(cell.source)
        return cell, resources
