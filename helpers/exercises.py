"""Generate the student notebooks from the solved ones.

The solved notebooks in ``notebooks/solutions/`` are the single source of
truth. Solution regions are marked the way nbgrader marks them::

    ### BEGIN SOLUTION
    ...
    ### END SOLUTION

In a code cell the region becomes ``# YOUR CODE HERE`` and
``raise NotImplementedError()`` (at the region's indentation); in a markdown
cell it becomes ``YOUR ANSWER HERE``. Outputs and execution counts are
dropped. An instructor who uses nbgrader can use the solved notebooks as its
source notebooks directly.

    python -m helpers.exercises           # write notebooks/*.ipynb
    python -m helpers.exercises --check   # exit 1 if they differ (CI)
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import nbformat

from helpers.config import REPO_ROOT

BEGIN, END = "### BEGIN SOLUTION", "### END SOLUTION"
SOLUTIONS = REPO_ROOT / "notebooks" / "solutions"
STUDENTS = REPO_ROOT / "notebooks"
_REGION = re.compile(
    r"^(?P<indent>[ \t]*)" + re.escape(BEGIN) + r"[^\n]*\n.*?^[ \t]*" + re.escape(END) + r"[^\n]*(\n|$)",
    re.S | re.M,
)


class MarkerError(ValueError):
    """Unbalanced or nested solution markers."""


def strip_solutions(source: str, cell_type: str, where: str = "") -> str:
    """The student version of one cell's source."""
    if source.count(BEGIN) != source.count(END):
        raise MarkerError(f"{where}: {source.count(BEGIN)} '{BEGIN}' but {source.count(END)} '{END}'")

    def replace(m: re.Match[str]) -> str:
        ind = m.group("indent")
        if BEGIN in m.group(0)[len(ind) + len(BEGIN) :]:
            raise MarkerError(f"{where}: nested solution regions")
        tail = "\n" if m.group(0).endswith("\n") else ""
        if cell_type == "code":
            return f"{ind}# YOUR CODE HERE\n{ind}raise NotImplementedError(){tail}"
        return f"{ind}YOUR ANSWER HERE{tail}"

    return _REGION.sub(replace, source)


def student_notebook(path: Path) -> nbformat.NotebookNode:
    """The student version of the solved notebook at ``path``."""
    nb = nbformat.read(path, as_version=4)
    for i, cell in enumerate(nb.cells):
        cell.source = strip_solutions(cell.source, cell.cell_type, f"{path.name} cell {i}")
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
        cell.metadata.pop("nbgrader", None)
    return nb


def render(nb: nbformat.NotebookNode) -> str:
    return nbformat.writes(nb) + "\n"


def generate(check: bool = False, src: Path = SOLUTIONS, dst: Path = STUDENTS) -> list[Path]:
    """Write (or, with ``check``, compare) every student notebook; return the ones that differ."""
    differ = []
    sources = sorted(src.glob("*.ipynb"))
    for path in sources:
        target = dst / path.name
        text = render(student_notebook(path))
        current = target.read_text() if target.exists() else None
        if current != text:
            differ.append(target)
            if not check:
                target.write_text(text)
    expected = {p.name for p in sources}
    orphans = [p for p in dst.glob("*.ipynb") if p.name not in expected]
    return differ + orphans


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Generate student notebooks from notebooks/solutions/.")
    parser.add_argument("--check", action="store_true", help="only compare; exit 1 on any difference")
    args = parser.parse_args(argv)
    differ = generate(check=args.check)
    for p in differ:
        state = "orphan (no solved notebook)" if not (SOLUTIONS / p.name).exists() else (
            "out of date" if args.check else "written"
        )
        print(f"{p.relative_to(REPO_ROOT)}: {state}")
    if args.check and differ:
        print("run `python -m helpers.exercises` to regenerate the student notebooks", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
