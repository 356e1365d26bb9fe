"""The experiments behind the notebooks and the report, one module per notebook.

Every module ``helpers/studies/nbNN.py`` has the same parts, in this order, so
that reading one teaches how to read (and extend) the others:

1. **What it asks**: the module docstring names the notebook's questions.
2. **Names**: ``CACHE_NAME``, the cache folder of its runs, named after the
   module (``"nbNN"``; a module that trains nothing has none), and the arms it
   compares, each written once, in one table of its arms (a short name, the
   label of figures and tables, a group, the config or job): the orders,
   groups and labels of its figures and tables are derived from that table,
   so that adding an arm is adding a row (``nb03.ARMS``).
3. **Budget**: ``Budget``, a frozen dataclass of everything the mode changes
   (seeds, episodes, steps), and ``default_budget()``, which fills it from
   ``helpers.config.budget(fast=..., full=...)``: fast and full side by side,
   in one place.
4. **Runs**: functions that build the configs and call
   ``helpers.experiments.run(..., name=CACHE_NAME)``; each takes an optional
   ``Budget``. The results are ``helpers.results.TrainResult`` records.
5. **Rows**: ``*_rows`` functions, the tables' rows from the results; the
   statistics come from ``helpers.stats``, never computed here.
6. **Figures**: functions returning a matplotlib figure.
7. **The report's entries**: ``FIGURES`` and ``TABLES``, plain mappings from a
   name (``NN_...``, the file ``figures/NN_....png`` or ``.csv``) to the
   function that makes it, at the end of the module; and ``CLAIMS``, a tuple
   of ``helpers.claims.Claim``: the comparative claims of the notebook's prose,
   checked on the per-seed tables (a module without claims may leave it out).

The notebooks call these functions, and ``python -m helpers.report`` calls the
same ones for every entry of ``registry()`` (no second copy of any experiment).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from matplotlib.figure import Figure

from helpers.claims import Claim

MODULES: tuple[str, ...] = ("nb01", "nb02", "nb03", "nb04", "nb05")
"""The study modules, in the notebooks' order."""


def registry() -> tuple[dict[str, Callable[[], Figure]], dict[str, Callable[[], list[dict[str, Any]]]]]:
    """Every study's ``FIGURES`` and ``TABLES``, merged (importing the modules).

    A figure and a table may share a name (``NN_x.png`` beside ``NN_x.csv``); two figures, or two tables, may not.
    """
    figures: dict[str, Callable[[], Figure]] = {}
    tables: dict[str, Callable[[], list[dict[str, Any]]]] = {}
    for name in MODULES:
        module = importlib.import_module(f"{__name__}.{name}")
        for kind, merged in (("FIGURES", figures), ("TABLES", tables)):
            entries = getattr(module, kind)
            twice = set(entries) & set(merged)
            if twice:
                raise ValueError(f"helpers.studies.{name}.{kind}: {sorted(twice)} already registered")
            merged.update(entries)
    return figures, tables


def claims() -> tuple[Claim, ...]:
    """Every study's ``CLAIMS`` (none for a module that has no ``CLAIMS``), in the notebooks' order.

    Each must be a ``helpers.claims.Claim`` of its own notebook (``nb02`` holds notebook 02's claims) on a table a
    study writes (``registry()``), and an id is used once per notebook.
    """
    _, tables = registry()
    collected: list[Claim] = []
    for name in MODULES:
        module = importlib.import_module(f"{__name__}.{name}")
        entries = getattr(module, "CLAIMS", ())
        for claim in entries:
            if not isinstance(claim, Claim):
                raise TypeError(f"helpers.studies.{name}.CLAIMS holds {claim!r}, not a helpers.claims.Claim")
            if claim.notebook != name[2:]:
                raise ValueError(f"helpers.studies.{name}.CLAIMS: {claim.where} belongs to notebook "
                                 f"{claim.notebook}, not {name[2:]}")
            if claim.table not in tables:
                raise ValueError(f"helpers.studies.{name}.CLAIMS: {claim.where} reads table {claim.table!r}, which no "
                                 "study's TABLES writes")
            if any(c.notebook == claim.notebook and c.id == claim.id for c in collected):
                raise ValueError(f"helpers.studies.{name}.CLAIMS: {claim.where} is listed twice")
            collected.append(claim)
    return tuple(collected)
