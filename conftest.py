"""Test-suite settings shared by tests/ and the notebooks nbmake executes.

The notebooks' kernels inherit this process's environment, so setting the
variables here is how every notebook under test runs in fast mode, and how the
solved notebooks (notebooks/solutions/) run with strict exercise checks.

A student notebook (notebooks/*.ipynb) is executed once: in JupyterLab by the
browser tests when they run (Chromium present, not deselected), else by nbmake.

``PG_MODE=full pytest notebooks/`` runs the notebooks in full mode: one cell may
then train for many minutes (notebook 05's PPO and SAC cell, about 13 on an idle
2-core machine), so the per-cell timeout is raised to ``FULL_MODE_CELL_TIMEOUT``.
"""

import os

import pytest

os.environ.setdefault("PG_MODE", "fast")

FULL_MODE_CELL_TIMEOUT = 3600
"""Seconds one notebook cell may take in full mode (fast mode keeps ``--nbmake-timeout``, 60 s)."""


def pytest_configure(config: pytest.Config) -> None:
    if os.environ["PG_MODE"] == "full" and getattr(config.option, "nbmake_timeout", None) is not None:
        config.option.nbmake_timeout = max(config.option.nbmake_timeout, FULL_MODE_CELL_TIMEOUT)


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item: pytest.Item) -> None:
    # A notebook kernel starts inside the test, so it sees the value set here.
    if item.path.suffix == ".ipynb":
        if item.path.parent.name == "solutions":
            os.environ["PG_STRICT"] = "1"
        else:
            os.environ.pop("PG_STRICT", None)


BROWSER_RUN = ("test_browser_notebooks.py", "test_student_notebook_runs_and_renders")
"""The browser test that runs each student notebook top to bottom, as a student does."""


@pytest.hookimpl(trylast=True)  # after -m and -k have deselected what they deselect
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    in_browser = {
        item.callspec.params["name"]
        for item in items
        if (item.path.name, getattr(item, "originalname", "")) == BROWSER_RUN and hasattr(item, "callspec")
    }
    skip = pytest.mark.skip(reason="run in JupyterLab by tests/browser/test_browser_notebooks.py instead")
    for item in items:
        if item.path.suffix == ".ipynb" and item.path.parent.name == "notebooks" and item.path.name in in_browser:
            item.add_marker(skip)
