"""The one switch between fast mode and full mode, read in one place.

``PG_MODE=fast`` (CI, a first look) or ``PG_MODE=full`` (class, the report).
Unset means full; the test suite sets fast (see ``conftest.py``). Notebooks take
every budget from here, e.g. ``episodes = budget(fast=60, full=1000)``, so
switching modes never means editing cells.

``PG_GRADING_MODE`` is the mode of a notebook graded by nbgrader: it counts only
while nbgrader executes the notebook (nbgrader sets ``NBGRADER_EXECUTION`` in the
kernel's environment for ``autograde`` and ``validate``), and then wins over
``PG_MODE``. A course's ``nbgrader_config.py`` sets it, so grading runs fast while a
JupyterLab started in the course folder (which reads that file too) stays in full mode.

``PG_STRICT=1`` turns a failed exercise check into an error instead of a
fallback to the reference (the test suite sets it for the solved notebooks).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Literal, TypeVar

MODE_VAR = "PG_MODE"
GRADING_MODE_VAR = "PG_GRADING_MODE"
GRADING_VAR = "NBGRADER_EXECUTION"
STRICT_VAR = "PG_STRICT"
CACHE_VAR = "PG_CACHE_DIR"

T = TypeVar("T")


def mode() -> Literal["fast", "full"]:
    """The current mode, from ``$PG_MODE`` (default ``full``), or ``$PG_GRADING_MODE`` while nbgrader grades."""
    var = MODE_VAR
    if os.environ.get(GRADING_VAR) and os.environ.get(GRADING_MODE_VAR):
        var = GRADING_MODE_VAR
    value = os.environ.get(var, "full").strip().lower()
    if value not in ("fast", "full"):
        raise ValueError(f"{var} must be 'fast' or 'full', got {value!r}")
    return "fast" if value == "fast" else "full"


def is_fast() -> bool:
    return mode() == "fast"


def budget(fast: T, full: T) -> T:
    """``fast`` in fast mode, ``full`` in full mode."""
    return fast if is_fast() else full


def strict() -> bool:
    """True when failed exercise checks must raise (solved notebooks under test)."""
    return os.environ.get(STRICT_VAR, "") not in ("", "0", "false", "False")


REPO_ROOT = Path(__file__).resolve().parent.parent


def cache_dir() -> Path:
    """Where experiment results are cached (``$PG_CACHE_DIR``, default ``<repo>/.cache``)."""
    return Path(os.environ.get(CACHE_VAR, REPO_ROOT / ".cache"))


def describe() -> str:
    """One line for the top of a notebook: the mode and how to change it."""
    other = "full" if is_fast() else "fast"
    line = f"Mode: {mode()} (set {MODE_VAR}={other} before starting Jupyter for the {other} run)"
    if is_fast():
        line += (
            ".\nFast mode is a smoke test: small budgets, so the numbers this notebook prints mean little; where the"
            "\ntext quotes numbers, they are the committed full run's (figures/results.md), shown beside each figure."
        )
    return line
