"""Every study module has the parts of the template (helpers/studies/__init__.py); the report's registry is explicit."""

from __future__ import annotations

import ast
import dataclasses
import importlib
import re
import sys
import types

import pytest

import helpers.studies as studies
from helpers.config import REPO_ROOT


def source_tree(name: str) -> ast.Module:
    return ast.parse((REPO_ROOT / "helpers" / "studies" / f"{name}.py").read_text())


@pytest.mark.parametrize("name", studies.MODULES)
def test_a_study_has_the_templates_parts_in_order(name: str, monkeypatch: pytest.MonkeyPatch):
    module = importlib.import_module(f"helpers.studies.{name}")
    number = name.removeprefix("nb")
    # 3. the budget: a frozen dataclass, filled for each mode, and the mode changes it
    assert dataclasses.is_dataclass(module.Budget) and module.Budget.__dataclass_params__.frozen
    budgets = {}
    for mode in ("fast", "full"):
        monkeypatch.setenv("PG_MODE", mode)
        budgets[mode] = module.default_budget()
        assert isinstance(budgets[mode], module.Budget)
    assert budgets["fast"] != budgets["full"], f"{name}: the budget does not depend on the mode"
    # 7. the report's entries: plain mappings at the module's end, named after the notebook
    for kind in ("FIGURES", "TABLES"):
        entries = getattr(module, kind)
        assert isinstance(entries, dict) and all(callable(f) for f in entries.values())
        assert all(k.startswith(f"{number}_") for k in entries), f"{name}.{kind}: every name starts with {number}_"
    assert module.FIGURES, f"{name} draws no figure"
    tree = source_tree(name)
    # 2 and 4: a module that runs jobs names its cache once, and every run goes there
    runs = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", None) == "run"]
    if runs:
        assert isinstance(module.CACHE_NAME, str) and module.CACHE_NAME
        for call in runs:
            names = {k.arg: ast.unparse(k.value) for k in call.keywords}
            assert names.get("name") == "CACHE_NAME", f"{name}: the run() of line {call.lineno} is not in CACHE_NAME"
    # 5. statistics come from helpers.stats: no scipy.stats here
    assert not [n for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and (n.module or "").startswith("scipy")]


def test_every_function_the_template_text_names_exists():
    """A bare ``name()`` of the template is defined in every study (or in ``helpers.studies``); a dotted one imports."""
    named = re.findall(r"``([A-Za-z_][\w.]*)\(", studies.__doc__ or "")
    modules = [importlib.import_module(f"helpers.studies.{name}") for name in studies.MODULES]
    for name in named:
        if "." in name:
            module, _, attr = name.rpartition(".")
            assert callable(getattr(importlib.import_module(module), attr)), name
        elif not hasattr(studies, name):  # defined there, not imported from elsewhere
            missing = [m.__name__ for m in modules if getattr(getattr(m, name, None), "__module__", None) != m.__name__]
            assert not missing, f"the template names {name}(), which {missing} do not define"


def test_the_registry_merges_every_study_and_nothing_registers_itself():
    figures, tables = studies.registry()
    for name in studies.MODULES:
        module = sys.modules[f"helpers.studies.{name}"]
        assert module.FIGURES.items() <= figures.items() and module.TABLES.items() <= tables.items()
    assert len(figures) == sum(len(sys.modules[f"helpers.studies.{n}"].FIGURES) for n in studies.MODULES)
    assert not hasattr(studies, "FIGURES") and not hasattr(studies, "figure"), "no registration by decorator"


def test_a_name_registered_twice_is_an_error(monkeypatch: pytest.MonkeyPatch):
    for fake in ("fake_a", "fake_b"):
        module = types.ModuleType(f"helpers.studies.{fake}")
        module.FIGURES = {"99_same": lambda: None}
        module.TABLES = {}
        monkeypatch.setitem(sys.modules, module.__name__, module)
    monkeypatch.setattr(studies, "MODULES", ("fake_a", "fake_b"))
    with pytest.raises(ValueError, match=r"fake_b\.FIGURES: \['99_same'\] already registered"):
        studies.registry()
