"""Generate the student notebooks from the solved ones, with nbgrader's own preprocessors.

The solved notebooks in ``notebooks/solutions/`` are the single source of
truth, and nbgrader's source notebooks as they are: their cells carry
nbgrader's metadata (exercise cells are autograded answers, check cells
autograded tests with points, answer cells manually graded answers with
points, the text and the set-up cell read-only), and their solution regions
are marked as nbgrader marks them::

    ### BEGIN SOLUTION
    ...
    ### END SOLUTION

The student notebooks in ``notebooks/`` are what ``nbgrader generate_assignment``
releases: this module runs the same preprocessors in the same order
(``RELEASE_STEPS``), leaving out only those that need a course directory
(header and footer, the gradebook). A test runs ``generate_assignment`` itself
in a temporary course and compares.

    python -m helpers.exercises           # write notebooks/*.ipynb
    python -m helpers.exercises --check   # exit 1 if they differ (CI)

nbgrader comes with the instructor's tools (``pip install -r requirements-instructor.txt``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import nbformat

from helpers.config import REPO_ROOT

SOLUTIONS = REPO_ROOT / "notebooks" / "solutions"
STUDENTS = REPO_ROOT / "notebooks"


def release_steps() -> list:
    """``nbgrader generate_assignment``'s preprocessors, in its order, less those that need a course."""
    try:
        from nbgrader.preprocessors import (
            CheckCellMetadata,
            ClearHiddenTests,
            ClearMarkScheme,
            ClearOutput,
            ClearSolutions,
            ComputeChecksums,
            LockCells,
        )
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise SystemExit(
            "generating the student notebooks needs nbgrader: pip install -r requirements-instructor.txt"
        ) from e
    return [
        LockCells,
        ClearSolutions,
        ClearOutput,
        CheckCellMetadata,
        ComputeChecksums,
        ClearHiddenTests,
        ClearMarkScheme,
        ComputeChecksums,
        CheckCellMetadata,
    ]


def student_notebook(path: Path) -> nbformat.NotebookNode:
    """The student version of the solved notebook at ``path``, as nbgrader releases it."""
    nb = nbformat.read(path, as_version=4)
    resources: dict = {"unique_key": path.stem, "metadata": {"name": path.stem, "path": str(path.parent)}}
    for step in release_steps():
        try:
            nb, resources = step().preprocess(nb, resources)
        except Exception as e:
            raise ValueError(f"{path.name}: nbgrader's {step.__name__} refused it: {e}") from e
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
    try:
        differ = generate(check=args.check)
    except ValueError as e:
        print(e, file=sys.stderr)
        return 2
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
