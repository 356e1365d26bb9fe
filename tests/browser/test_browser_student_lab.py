"""Students' JupyterLab shows no instructor-only UI (nbgrader's formgrader and assignment creation).

Students install requirements.txt, which has no nbgrader. Where nbgrader is installed (the
instructor's tools, as in CI, or a shared JupyterHub), the student's JupyterLab is configured as
the README says (labdriver.STUDENT_*); the instructor's JupyterLab, without that configuration,
has the instructor UI, which shows that the check can fail.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
from labdriver import INSTRUCTOR_COMMANDS, LabServer, require_browser

require_browser()


def commands(browser: object, server: LabServer) -> list[str]:
    page = browser.new_page()
    try:
        page.goto(f"{server.base}/lab?reset&token={server.token}", timeout=120_000)
        page.wait_for_function("() => window.jupyterapp && window.jupyterapp.commands.listCommands().length > 0",
                               timeout=120_000, polling=250)
        page.wait_for_selector(".lm-MenuBar-itemLabel", timeout=60_000)
        return page.evaluate("() => window.jupyterapp.commands.listCommands()")
    finally:
        page.close()


def test_the_students_lab_has_no_instructor_commands(browser: object, lab_server: LabServer):
    found = [c for c in commands(browser, lab_server) if c in INSTRUCTOR_COMMANDS]
    assert not found, f"the students' JupyterLab offers nbgrader's instructor UI: {found}"


@pytest.mark.skipif(importlib.util.find_spec("nbgrader") is None, reason="nbgrader (the instructor's tools) absent")
def test_the_instructors_lab_has_them(browser: object, lab_root: Path, tmp_path: Path):
    server = LabServer.start(lab_root, tmp_path / "lab-instructor", student=False)
    try:
        found = set(commands(browser, server)) & set(INSTRUCTOR_COMMANDS)
    finally:
        server.stop()
    assert found == set(INSTRUCTOR_COMMANDS)
