"""Evidence on the page: every committed table a solved notebook's prompt names is displayed by a cell of it.

A prompt is a markdown cell's text outside its solution region (the model answers and rubrics are the grader's).
A table is named as ``figures/NN_name.csv`` or ``NN_name.csv``, or by its bare name ``NN_name`` when that is a
table of figures/ and no figure (a figure's name is also a figure's, which ``show_full_run`` displays). A table is
displayed when a code cell calls ``show_full_run_table("NN_name", ...)`` at its top level (not under an ``if``,
a loop or a function, so that it shows in both modes, whatever the run).
"""

from __future__ import annotations

import ast
import json
import re
from pathlib import Path

import pytest

from helpers.config import REPO_ROOT

SOLUTIONS = REPO_ROOT / "notebooks" / "solutions"
FIGURES = REPO_ROOT / "figures"
NOTEBOOKS = sorted(p for p in SOLUTIONS.glob("[0-9][0-9]_*.ipynb"))

_REGION = re.compile(r"^[ \t]*### BEGIN SOLUTION.*?^[ \t]*### END SOLUTION[^\n]*$", re.S | re.M)
_CSV = re.compile(r"\b(\d\d_[A-Za-z0-9_]+)\.csv\b")
_BARE = re.compile(r"(?<![\w/.])(\d\d_[A-Za-z0-9_]+)(?![\w.])")
_BLOCKS = (ast.If, ast.For, ast.While, ast.With, ast.Try, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef,
           ast.Lambda, ast.IfExp, ast.comprehension, ast.ListComp, ast.DictComp, ast.SetComp, ast.GeneratorExp)


def tables_only(figures: Path = FIGURES) -> set[str]:
    """The committed tables that are no figure's name too."""
    return {p.stem for p in figures.glob("*.csv")} - {p.stem for p in figures.glob("*.png")}


def named_tables(markdown: str, bare: set[str]) -> set[str]:
    """The tables a prompt names: ``NN_name.csv`` (with or without ``figures/``), or a bare name in ``bare``."""
    prompt = _REGION.sub("", markdown)
    return set(_CSV.findall(prompt)) | {m for m in _BARE.findall(prompt) if m in bare}


def _code(source: str) -> str:
    """A code cell's source without IPython's magics and shell lines (which are no Python)."""
    return "\n".join("" if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines())


def displayed_tables(source: str) -> set[str]:
    """The tables a code cell displays: ``show_full_run_table("name", ...)`` calls outside any block."""
    tree = ast.parse(_code(source))
    parents: dict[ast.AST, ast.AST] = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}

    def top_level(node: ast.AST) -> bool:
        while node in parents:
            node = parents[node]
            if isinstance(node, _BLOCKS):
                return False
        return True

    found = set()
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call) or not node.args:
            continue
        func = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", None)
        first = node.args[0]
        if (func == "show_full_run_table" and isinstance(first, ast.Constant) and isinstance(first.value, str)
                and top_level(node)):
            found.add(first.value)
    return found


def missing_displays(path: Path, figures: Path = FIGURES) -> dict[str, list[int]]:
    """The tables the notebook's prompts name that no code cell of it displays: {table: [markdown cell indices]}."""
    cells = json.loads(path.read_text())["cells"]
    bare = tables_only(figures)
    named: dict[str, list[int]] = {}
    shown: set[str] = set()
    for i, cell in enumerate(cells):
        source = "".join(cell["source"])
        if cell["cell_type"] == "markdown":
            for name in named_tables(source, bare):
                named.setdefault(name, []).append(i)
        elif cell["cell_type"] == "code":
            shown |= displayed_tables(source)
    return {name: where for name, where in sorted(named.items()) if name not in shown}


def test_there_are_six_solved_notebooks():
    assert len(NOTEBOOKS) == 6


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_table_a_prompt_names_is_displayed(path: Path):
    missing = missing_displays(path)
    assert not missing, f"{path.name}: tables named by a prompt but displayed by no cell (show_full_run_table): " + \
        "; ".join(f"{name} (named in cell {', '.join(map(str, where))})" for name, where in missing.items())


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_table_a_prompt_names_is_committed(path: Path):
    cells = json.loads(path.read_text())["cells"]
    named = set().union(*(named_tables("".join(c["source"]), tables_only()) for c in cells
                          if c["cell_type"] == "markdown"))
    absent = sorted(n for n in named if not (FIGURES / f"{n}.csv").exists())
    assert not absent, f"{path.name}: a prompt names tables figures/ does not hold: {absent}"


# --- the test itself can fail -----------------------------------------------------------------------------------

def _notebook(tmp_path: Path, cells: list[tuple[str, str]]) -> Path:
    path = tmp_path / "99_x.ipynb"
    path.write_text(json.dumps({"cells": [{"cell_type": t, "source": s, "metadata": {}} for t, s in cells]}))
    return path


@pytest.fixture
def figures(tmp_path: Path) -> Path:
    out = tmp_path / "figures"
    out.mkdir()
    for name in ("99_table.csv", "99_both.csv", "99_both.png", "99_other.csv"):
        (out / name).write_text("a\n1\n")
    return out


def test_a_named_table_that_no_cell_displays_is_reported(tmp_path: Path, figures: Path):
    path = _notebook(tmp_path, [("markdown", "Quote `figures/99_table.csv` and 99_other.csv."),
                                ("code", "plotting.show_full_run_table('99_other')")])
    assert missing_displays(path, figures) == {"99_table": [0]}


def test_a_display_under_a_condition_or_in_a_function_does_not_count(tmp_path: Path, figures: Path):
    for code in ("if fast:\n    show_full_run_table('99_table')", "def f():\n    show_full_run_table('99_table')",
                 "[show_full_run_table(n) for n in ['99_table']]", "show_full_run_table(name)"):
        path = _notebook(tmp_path, [("markdown", "See 99_table.csv."), ("code", code)])
        assert missing_displays(path, figures) == {"99_table": [0]}, code
    path = _notebook(tmp_path, [("markdown", "See 99_table.csv."),
                                ("code", "%matplotlib inline\n"
                                         "display(plotting.show_full_run_table('99_table', ['a']))")])
    assert missing_displays(path, figures) == {}


def test_bare_names_count_for_tables_only_and_answers_do_not_count(tmp_path: Path, figures: Path):
    answer = "Prompt.\n### BEGIN SOLUTION\nFrom 99_other.csv.\n### END SOLUTION"
    path = _notebook(tmp_path, [("markdown", "The table 99_table and the figure 99_both."), ("markdown", answer)])
    assert missing_displays(path, figures) == {"99_table": [0]}
