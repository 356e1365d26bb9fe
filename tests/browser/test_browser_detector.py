"""The browser checks can fail: broken widgets, players and figures are flagged, working ones are not.

A working notebook (an episode player, the controller tuner, a figure) passes
with every item counted as rendered; a notebook with one broken output per
cell gets exactly one problem of the right kind per broken cell; and the
working notebook in a JupyterLab without the widget manager gets its widget
flagged (the static picture it falls back to is not the widget).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from labdriver import WIDGET_MANAGER, LabError, LabServer, rendered, require_browser, write_notebook

require_browser()

WORKING = [
    ("markdown", "# Working outputs: an episode, a widget, a figure"),
    ("code", "from helpers.config import describe\n\nprint(describe())"),
    ("code", "import matplotlib.pyplot as plt\n\nfrom helpers.rollout import linear_controller"),
    ("code", "from helpers.render import play_episode\n\n"
             "play_episode(linear_controller((1.0, 2.0, 30.0, 5.0)), max_steps=40)"),
    ("code", "from helpers.widgets import controller_tuner\n\ncontroller_tuner()"),
    ("code", "fig, ax = plt.subplots(figsize=(4, 2.5))\nax.plot([0, 1, 4, 9])\n"
             "ax.set(xlabel='t', ylabel='x')\nplt.show()"),
]  # fmt: skip
TUNER_CELL = 4

BROKEN = [
    ("code", "import re\nimport sys\nimport traceback\n\nfrom IPython.display import HTML, display\n\n"
             "from helpers.render import play_episode\nfrom helpers.rollout import linear_controller"),
    # 1: a widget view whose model the kernel never created
    ("code", "display({'application/vnd.jupyter.widget-view+json': {'model_id': 'f' * 32, 'version_major': 2,"
             " 'version_minor': 0}, 'text/plain': 'a widget'}, raw=True)"),
    # 2: an episode player without its scripts: the frames never reach the <img>
    ("code", "html = play_episode(linear_controller((1.0, 2.0, 30.0, 5.0)), max_steps=20).data\n"
             "HTML(re.sub(r'<script.*?</script>', '', html, flags=re.S))"),
    # 3: a PNG that is not one
    ("code", "display({'image/png': 'bm90IGEgcG5n', 'text/plain': 'a picture'}, raw=True)"),
    # 4: a figure that reached the page as its repr
    ("code", "display({'text/plain': '<Figure size 640x480 with 1 Axes>'}, raw=True)"),
    # 5: a traceback printed to stderr by code that carried on
    ("code", "try:\n    1 / 0\nexcept ZeroDivisionError:\n    traceback.print_exc(file=sys.stderr)"),
    # 6: an exception: Run All stops here
    ("code", "raise RuntimeError('broken on purpose')"),
    # 7: never reached
    ("code", "print('after the error')"),
]  # fmt: skip
BROKEN_EXPECTED = {
    (1, "widget"), (2, "animation"), (3, "image"), (4, "figure as text"),
    (5, "traceback"), (6, "error"), (7, "not run"),
}  # fmt: skip


def test_working_notebook_passes_and_everything_is_counted(open_notebook, lab_root: Path, screenshot_path: Path):
    write_notebook(lab_root / "fixtures" / "working.ipynb", WORKING)
    nb = open_notebook("fixtures/working.ipynb")
    nb.run_all()
    shot = nb.screenshot(screenshot_path)
    problems = nb.problems()
    assert not problems, "\n".join(map(str, problems)) + f"\nscreenshot: {shot}"
    counts = rendered(nb.inspect())
    assert counts["widgets"] >= 1 and counts["animations"] == 1 and counts["images"] >= 1, counts
    # The Jupyter news prompt is off: the setting is overridden, and no toast asks.
    notification = nb.server.api("/lab/api/settings/@jupyterlab/apputils-extension:notification")
    assert notification["schema"]["properties"]["fetchNews"]["default"] == "false"
    assert nb.page.get_by_text("Would you like to get notified about official Jupyter news?").count() == 0


def test_broken_outputs_are_each_flagged(open_notebook, lab_root: Path, screenshot_path: Path):
    write_notebook(lab_root / "fixtures" / "broken.ipynb", BROKEN)
    nb = open_notebook("fixtures/broken.ipynb")
    nb.run_all()
    nb.screenshot(screenshot_path)
    problems = nb.problems()
    found = {(p.cell, p.kind) for p in problems if p.kind != "javascript"}
    assert found == BROKEN_EXPECTED, "\n".join(map(str, problems))


@pytest.fixture
def lab_without_widgets(lab_root: Path, tmp_path: Path) -> Iterator[LabServer]:
    """A second server whose JupyterLab has the ipywidgets manager disabled."""
    server = LabServer.start(lab_root, tmp_path / "lab-no-widgets", disabled_extensions=[WIDGET_MANAGER])
    yield server
    server.stop()


def test_missing_widget_manager_is_flagged(open_notebook, lab_root: Path, lab_without_widgets: LabServer,
                                           screenshot_path: Path):  # fmt: skip
    write_notebook(lab_root / "fixtures" / "working.ipynb", WORKING)
    nb = open_notebook("fixtures/working.ipynb", server=lab_without_widgets)
    nb.run_all()
    nb.screenshot(screenshot_path)
    problems = nb.problems()
    assert [(p.cell, p.kind) for p in problems] == [(TUNER_CELL, "widget")], "\n".join(map(str, problems))
    assert "shown: image/png" in problems[0].detail


def test_a_cell_that_hangs_fails_the_run_instead_of_being_waited_out(open_notebook, lab_root: Path):
    cells = [("code", "print('ran')"), ("code", "import time\n\ntime.sleep(600)")]
    write_notebook(lab_root / "fixtures" / "hang.ipynb", cells)
    nb = open_notebook("fixtures/hang.ipynb")
    t0 = time.monotonic()
    with pytest.raises(LabError, match="a cell has run for more than 3 s"):
        nb.run_all(stall=3)
    assert time.monotonic() - t0 < 60, "the stall was noticed late"
