"""Fixtures of the browser tests: one JupyterLab server and one Chromium per pytest process.

Every test here is marked ``browser`` and put in one of ``BROWSER_GROUPS`` xdist groups,
in turn (with ``--dist loadgroup`` each group runs in one worker, against one server):
two groups let two of the workers share the browser tests, whose waits for JupyterLab
would otherwise make one worker the suite's critical path.
Without Debian's Chromium at /usr/bin/chromium each test module skips itself
from one line of labdriver.py (``require_browser``), so the summary says it once.
A failing test's report names its screenshot (under test-artifacts/browser/)
and the server's log.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from labdriver import LabServer, Notebook, copy_notebooks, launch_chromium

HERE = Path(__file__).resolve().parent
NOTEBOOK_KEY = pytest.StashKey[Notebook]()
SHOT_KEY = pytest.StashKey[Path]()


BROWSER_GROUPS = 2


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    browser = [item for item in items if HERE in item.path.parents]
    for k, item in enumerate(browser):
        item.add_marker(pytest.mark.browser)
        item.add_marker(pytest.mark.xdist_group(f"browser-{k % BROWSER_GROUPS}"))


@pytest.fixture(scope="session")
def lab_root(tmp_path_factory: pytest.TempPathFactory, pytestconfig: pytest.Config) -> Path:
    """The server's root: a copy of the repository's notebooks/ and a folder for test notebooks."""
    root = tmp_path_factory.mktemp("lab-root")
    copy_notebooks(pytestconfig.rootpath / "notebooks", root / "notebooks")
    (root / "fixtures").mkdir()
    return root


@pytest.fixture(scope="session")
def lab_server(lab_root: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[LabServer]:
    server = LabServer.start(lab_root, tmp_path_factory.mktemp("lab-server"))
    yield server
    server.stop()


@pytest.fixture(scope="session")
def browser() -> Iterator[object]:
    from playwright.sync_api import sync_playwright

    pw = sync_playwright().start()
    try:
        chromium = launch_chromium(pw)
        yield chromium
        chromium.close()
    finally:
        pw.stop()


@pytest.fixture
def screenshot_path(request: pytest.FixtureRequest) -> Path:
    """Where this test's screenshot goes (test-artifacts/browser/<test name>.png)."""
    name = re.sub(r"[^\w.-]+", "_", request.node.name).strip("_")
    path = request.config.rootpath / "test-artifacts" / "browser" / f"{name}.png"
    path.unlink(missing_ok=True)
    request.node.stash[SHOT_KEY] = path
    return path


@pytest.fixture
def open_notebook(
    request: pytest.FixtureRequest, browser: object, lab_server: LabServer, screenshot_path: Path
) -> Iterator[Callable[..., Notebook]]:
    """``open_notebook(path, server=lab_server)`` opens a notebook in a fresh browser page."""
    opened: list[tuple[Notebook, LabServer]] = []

    def open_(path: str, server: LabServer = lab_server) -> Notebook:
        nb = Notebook.open(browser, server, path)  # type: ignore[arg-type]
        opened.append((nb, server))
        request.node.stash[NOTEBOOK_KEY] = nb
        return nb

    yield open_
    for nb, server in opened:
        nb.close()
        server.shutdown_kernels()


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> Iterator[None]:
    report = yield
    if report.when == "call" and report.failed and SHOT_KEY in item.stash:
        shot = item.stash[SHOT_KEY]
        nb = item.stash.get(NOTEBOOK_KEY, None)
        if nb is not None and not shot.exists():
            try:
                nb.screenshot(shot)
            except Exception as exc:  # noqa: BLE001 - the report matters more than the picture
                report.sections.append(("browser screenshot", f"could not take it: {exc}"))
        if shot.exists():
            report.sections.append(("browser screenshot", str(shot)))
        if nb is not None:
            report.sections.append(("jupyter lab log (last lines)", nb.server.log_tail()))
    return report
