"""The experiments behind the notebooks and the report, one module per notebook.

Each module defines its studies as functions of the mode (budgets from
``helpers.config.budget``) that run through the cached multi-seed runner, and
figure functions that draw their results. The notebooks call them, and
``python -m helpers.report`` calls the same functions for every figure in
``FIGURES`` (no second copy of any experiment).

``FIGURES`` maps a figure name (``figures/<name>.png``) to a function that
returns the matplotlib figure, running (or loading from the cache) what it needs.
``TABLES`` maps a table name to a function returning a list of row dicts.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from matplotlib.figure import Figure

FIGURES: dict[str, Callable[[], Figure]] = {}
TABLES: dict[str, Callable[[], list[dict[str, Any]]]] = {}


def figure(name: str) -> Callable[[Callable[[], Figure]], Callable[[], Figure]]:
    """Decorator: register a report figure under ``name``."""

    def register(fn: Callable[[], Figure]) -> Callable[[], Figure]:
        if name in FIGURES:
            raise ValueError(f"figure {name!r} registered twice")
        FIGURES[name] = fn
        return fn

    return register


def table(name: str) -> Callable[[Callable[[], list[dict[str, Any]]]], Callable[[], list[dict[str, Any]]]]:
    """Decorator: register a report table under ``name``."""

    def register(fn: Callable[[], list[dict[str, Any]]]) -> Callable[[], list[dict[str, Any]]]:
        if name in TABLES:
            raise ValueError(f"table {name!r} registered twice")
        TABLES[name] = fn
        return fn

    return register
