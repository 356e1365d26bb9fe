"""JupyterLab in headless Chromium, driven the way a student uses it, and what went wrong.

``LabServer`` starts ``jupyter lab`` from this Python on loopback, with a free
port, a token, a temporary root, configuration and settings directory (the
Jupyter news prompt turned off) and ``PG_MODE=fast``. ``Notebook`` opens a
notebook in a Playwright page, runs it from the menu (Run > Run All Cells),
waits until every cell has run, and ``problems()`` lists what a student would
see broken: tracebacks, error outputs, widgets that did not render, an
episode player without its frames or controls, figures that are not images.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Page

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",  # tests run as root
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
    # Nothing but the local server resolves (matplotlib's player links a CDN stylesheet).
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
]
WIDGET_MANAGER = "@jupyter-widgets/jupyterlab-manager"

# Bounded waits, generous for a busy 2-core machine (seconds).
SERVER_START_S = 120
PAGE_LOAD_S = 180
KERNEL_READY_S = 180
RUN_ALL_S = 900  # a whole notebook, on a busy machine
CELL_STALL_S = 3600 if os.environ.get("PG_MODE") == "full" else 60  # one cell, as nbmake's per-cell timeout
CELL_S = 300
SETTLE_S = 60
ACTION_MS = 60_000  # Playwright's default for one click or wait
MAX_SHOT_HEIGHT = 30_000  # px; a longer notebook is cut at the bottom

SETTINGS_OVERRIDES = {
    # No "Would you like to get notified about official Jupyter news?" prompt, no update check.
    "@jupyterlab/apputils-extension:notification": {"fetchNews": "false", "checkForUpdates": False},
}


def require_browser() -> None:
    """Skip the calling test module (from this one line, so pytest's summary says it once) without Chromium."""
    import importlib.util

    import pytest

    if not CHROMIUM.is_file():
        reason = f"browser tests need Debian's Chromium at {CHROMIUM} (apt-get install chromium)"
    elif importlib.util.find_spec("playwright") is None:
        reason = "browser tests need the playwright package (pip install -r requirements.txt)"
    else:
        return
    pytest.skip(reason, allow_module_level=True)


class LabError(RuntimeError):
    """JupyterLab did not start, load, or finish in time."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def copy_notebooks(src: Path, dst: Path) -> Path:
    """Copy a notebooks folder (without checkpoints) so the browser never writes to the repository."""
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    return dst


def write_notebook(path: Path, cells: list[tuple[str, str]]) -> Path:
    """A notebook of ``(cell_type, source)`` pairs, with the Python 3 kernelspec."""
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3 (ipykernel)", "language": "python"}
    new = {"code": nbformat.v4.new_code_cell, "markdown": nbformat.v4.new_markdown_cell}
    nb.cells = [new[kind](source) for kind, source in cells]
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, path)
    return path


# --------------------------------------------------------------------------- server
STUDENT_DISABLED_EXTENSIONS = ["@jupyter/nbgrader:formgrader", "@jupyter/nbgrader:create-assignment"]
"""nbgrader's instructor-only JupyterLab plugins (a student's install has no nbgrader at all)."""
STUDENT_SERVER_CONFIG = {"ServerApp": {"jpserver_extensions": {"nbgrader.server_extensions.formgrader": False}}}
"""nbgrader's instructor-only server extension, disabled."""
INSTRUCTOR_COMMANDS = ("nbgrader:open-formgrader", "nbgrader:open-formgrader-local", "nbgrader:open-create-assignment")
"""The commands through which nbgrader's instructor UI opens in JupyterLab."""


@dataclass
class LabServer:
    root: Path
    port: int
    token: str
    process: subprocess.Popen
    log_path: Path

    @classmethod
    def start(
        cls, root: Path, workdir: Path, disabled_extensions: Sequence[str] = (), student: bool = True
    ) -> LabServer:
        """``jupyter lab`` serving ``root``; everything it writes goes under ``workdir``.

        ``student``: configured as the README tells an instructor to configure students' JupyterLab
        where nbgrader is installed (``STUDENT_DISABLED_EXTENSIONS``, ``STUDENT_SERVER_CONFIG``).
        """
        workdir.mkdir(parents=True, exist_ok=True)
        settings = workdir / "app-settings"
        settings.mkdir(exist_ok=True)
        (settings / "overrides.json").write_text(json.dumps(SETTINGS_OVERRIDES, indent=2))
        disabled = list(disabled_extensions) + (STUDENT_DISABLED_EXTENSIONS if student else [])
        if disabled:
            (settings / "page_config.json").write_text(json.dumps({"disabledExtensions": disabled}))
        config_dir = workdir / "jupyter-config"
        config_dir.mkdir(exist_ok=True)
        if student:
            (config_dir / "jupyter_server_config.json").write_text(json.dumps(STUDENT_SERVER_CONFIG))
        port, token = free_port(), secrets.token_hex(24)
        env = dict(os.environ)
        for var in ("PG_STRICT", "MPLBACKEND", "JUPYTER_PATH", "JUPYTER_CONFIG_PATH"):
            env.pop(var, None)  # the student notebooks, as a student runs them
        env.update(
            PG_MODE="fast",
            JUPYTER_CONFIG_DIR=str(config_dir),
            JUPYTER_DATA_DIR=str(workdir / "jupyter-data"),
            JUPYTER_RUNTIME_DIR=str(workdir / "jupyter-runtime"),
            IPYTHONDIR=str(workdir / "ipython"),
            PATH=os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")]),
        )
        cmd = [
            sys.executable, "-m", "jupyter", "lab", "--no-browser", "--allow-root",
            "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={port}", "--ServerApp.port_retries=0",
            f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={root}",
            f"--LabApp.app_settings_dir={settings}",
            "--LabApp.news_url=None",
            "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
            "--LabApp.extension_manager=readonly",
            "--LabApp.expose_app_in_browser=True",  # window.jupyterapp: read the notebook model
        ]  # fmt: skip
        log_path = workdir / "jupyter-lab.log"
        with open(log_path, "w") as log:
            process = subprocess.Popen(
                cmd, env=env, cwd=root, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
            )
        server = cls(root, port, token, process, log_path)
        try:
            server._wait_ready()
        except BaseException:
            server.stop()
            raise
        return server

    @property
    def base(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def url(self, path: str, workspace: str | None = None) -> str:
        """The page opening ``path``; in its own, empty, ``workspace`` (no tabs restored from earlier pages)."""
        lab = f"lab/workspaces/{workspace}" if workspace else "lab"
        return f"{self.base}/{lab}/tree/{path}?reset&token={self.token}"

    def api(self, path: str, method: str = "GET") -> Any:
        """JSON from the server's REST API at ``/api/<path>`` (or ``/<path>`` when ``path`` starts with "/")."""
        url = f"{self.base}{path}" if path.startswith("/") else f"{self.base}/api/{path}"
        req = urllib.request.Request(url, method=method, headers={"Authorization": f"token {self.token}"})
        with urllib.request.urlopen(req, timeout=30) as resp:
            body = resp.read()
        return json.loads(body) if body else None

    def log_tail(self, lines: int = 30) -> str:
        try:
            return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-lines:])
        except OSError:
            return ""

    def _wait_ready(self) -> None:
        deadline = time.monotonic() + SERVER_START_S
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise LabError(f"jupyter lab exited with code {self.process.returncode}:\n{self.log_tail()}")
            try:
                self.api("status")
                return
            except (urllib.error.URLError, ConnectionError, TimeoutError):
                time.sleep(0.5)
        raise LabError(f"jupyter lab did not answer within {SERVER_START_S} s:\n{self.log_tail()}")

    def shutdown_kernels(self) -> None:
        """Shut down every kernel (one notebook's kernel must not slow the next one)."""
        try:
            for kernel in self.api("kernels"):
                self.api(f"kernels/{kernel['id']}", method="DELETE")
        except (urllib.error.URLError, ConnectionError, TimeoutError, OSError):
            pass

    def stop(self) -> None:
        """Shut the kernels and the server down; terminate, then kill, the server's process group."""
        if self.process.poll() is None:
            self.shutdown_kernels()
            try:
                self.api("shutdown", method="POST")
            except (urllib.error.URLError, ConnectionError, TimeoutError, OSError):
                pass
        for sig, wait in ((None, 20), (signal.SIGTERM, 15), (signal.SIGKILL, 10)):
            if sig is not None:
                try:
                    os.killpg(self.process.pid, sig)  # the session started for this server only
                except ProcessLookupError:
                    return
            try:
                self.process.wait(wait)
                return
            except subprocess.TimeoutExpired:
                continue


def launch_chromium(playwright: Any) -> Browser:
    return playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS, headless=True)


# --------------------------------------------------------------------------- page
# JavaScript run in the page, on JupyterLab's own objects (exposed as window.jupyterapp).
_JS_PANEL = """
(path) => {
  const app = window.jupyterapp;
  const w = app && app.shell.currentWidget;
  return !!(w && w.content && w.content.model && w.sessionContext && w.context && w.context.path === path);
}
"""

_JS_STATE = """
() => {
  const panel = window.jupyterapp.shell.currentWidget;
  const kernel = panel.sessionContext.session && panel.sessionContext.session.kernel;
  const cells = panel.content.widgets.filter(c => c.model.type === 'code');
  const pending = cells.filter(c => {
    const p = c.node.querySelector('.jp-InputPrompt');
    return p && p.textContent.includes('*');
  }).length;
  return {
    kernel: kernel ? kernel.status : 'none',
    code: cells.length,
    executed: cells.filter(c => c.model.executionCount !== null).length,
    pending: pending,
  };
}
"""

_JS_SETTLED = """
() => {
  const nb = window.jupyterapp.shell.currentWidget.content.node;
  const text = nb.innerText;
  if (text.includes('Loading widget...')) return false;
  for (const img of nb.querySelectorAll('.jp-OutputArea img')) {
    if (!img.complete) return false;
  }
  return true;
}
"""

# One record per cell: what the kernel sent (the model) next to what the page shows (the DOM).
_JS_INSPECT = """
() => {
  const panel = window.jupyterapp.shell.currentWidget;
  const rendermime = panel.content.rendermime;
  const imgOk = img => !!img && img.complete && img.naturalWidth > 0 && img.naturalHeight > 0;
  return panel.content.widgets.map((cell, index) => {
    const m = cell.model;
    const rec = {index, type: m.type, source: m.sharedModel.getSource(), count: null, outputs: []};
    if (m.type !== 'code') return rec;
    rec.count = m.executionCount;
    const children = cell.outputArea ? Array.from(cell.outputArea.widgets) : [];
    for (let j = 0; j < m.outputs.length; j++) {
      const o = m.outputs.get(j);
      const data = o.data || {};
      const node = children[j] ? children[j].node : null;
      const out = {
        type: o.type,
        mimes: Object.keys(data),
        preferred: rendermime.preferredMimeType(data, 'any') || null,
        name: o.type === 'stream' ? (o.toJSON().name || '') : '',
        text: node ? node.innerText.slice(0, 4000) : '',
        ename: o.type === 'error' ? (o.toJSON().ename || '') : '',
        evalue: o.type === 'error' ? (o.toJSON().evalue || '') : '',
        domMime: null, widgetView: false, images: [], animations: [], plain: '',
        htmlAnimation: typeof data['text/html'] === 'string' && data['text/html'].includes('class="animation"'),
      };
      if (typeof data['text/plain'] === 'string') out.plain = data['text/plain'].slice(0, 300);
      if (node) {
        const rendered = node.querySelector('.jp-OutputArea-output');
        out.domMime = rendered ? (rendered.getAttribute('data-mime-type') || null) : null;
        out.widgetView = !!node.querySelector('.jupyter-widgets');
        out.images = Array.from(node.querySelectorAll('img'))
          .filter(img => !img.closest('.animation'))
          .map(img => ({ok: imgOk(img), w: img.naturalWidth, h: img.naturalHeight}));
        out.animations = Array.from(node.querySelectorAll('div.animation')).map(div => {
          const img = div.querySelector('img');
          const slider = div.querySelector('input.anim-slider');
          const titles = Array.from(div.querySelectorAll('button')).map(b => b.title);
          return {img: imgOk(img), frames: slider ? Number(slider.max) + 1 : 0, buttons: titles};
        });
      }
      rec.outputs.push(out);
    }
    return rec;
  });
}
"""

PLAYER_BUTTONS = ("Play", "Pause", "Play backwards", "Next frame", "Previous frame")
FIGURE_AS_TEXT = re.compile(r"^<Figure size \S+ with \d+ Axes>$")


@dataclass(frozen=True)
class Problem:
    """Something broken a student would see in the notebook: ``kind`` names the check that caught it."""

    cell: int
    kind: str  # "not run", "error", "traceback", "widget", "animation", "image", "figure as text", "javascript"
    detail: str

    def __str__(self) -> str:
        where = f"cell {self.cell}" if self.cell >= 0 else "page"
        return f"{where}: {self.kind}: {self.detail}"


def find_problems(cells: Iterable[dict], page_errors: Sequence[str] = ()) -> list[Problem]:
    """The problems in one inspected notebook (``_JS_INSPECT``'s records)."""
    found: list[Problem] = []
    for cell in cells:
        if cell["type"] != "code":
            continue
        i = cell["index"]
        if cell["count"] is None and cell["source"].strip():
            found.append(Problem(i, "not run", "no execution count (run stopped before it, or it never finished)"))
        for out in cell["outputs"]:
            found.extend(_output_problems(i, out))
    found.extend(Problem(-1, "javascript", err) for err in page_errors)
    return found


def rendered(cells: Iterable[dict]) -> dict[str, int]:
    """How many working widget views, episode players and images the page shows."""
    counts = {"widgets": 0, "animations": 0, "images": 0}
    for cell in cells:
        for out in cell["outputs"]:
            counts["widgets"] += bool(out["widgetView"]) and "Error displaying widget" not in out["text"]
            counts["animations"] += sum(a["img"] and a["frames"] > 1 for a in out["animations"])
            counts["images"] += sum(img["ok"] for img in out["images"])
    return counts


def _output_problems(i: int, out: dict) -> list[Problem]:
    """What is wrong with output ``out`` of cell ``i``: its errors, widgets, images, players, figures shown as text."""
    return [problem for kind in _OUTPUT_CHECKS for problem in kind(i, out)]


def _error_problems(i: int, out: dict) -> list[Problem]:
    """An error output, or a traceback printed on a stream."""
    found = []
    if out["type"] == "error":
        found.append(Problem(i, "error", f"{out['ename']}: {out['evalue']}"[:300]))
    if out["type"] == "stream" and "Traceback" in out["text"]:
        found.append(Problem(i, "traceback", f"a traceback on {out['name'] or 'a stream'}: {out['text'][-300:]!r}"))
    return found


def _widget_problems(i: int, out: dict) -> list[Problem]:
    """A widget that failed, is still loading, or was displayed without a view."""
    text = out["text"]
    if "Error displaying widget" in text:
        return [Problem(i, "widget", text.strip().splitlines()[0][:200])]
    if "Loading widget..." in text:
        return [Problem(i, "widget", "still 'Loading widget...'")]
    if "application/vnd.jupyter.widget-view+json" in out["mimes"] and not out["widgetView"]:
        shown = out["domMime"] or out["preferred"] or "nothing"
        return [Problem(i, "widget", f"a widget was displayed but no widget view rendered (shown: {shown})")]
    return []


def _image_problems(i: int, out: dict) -> list[Problem]:
    """An image/png output without an <img>, and every <img> that did not load."""
    found = []
    if out["preferred"] == "image/png" and not out["images"]:
        found.append(Problem(i, "image", "an image/png output has no <img>"))
    for img in out["images"]:  # figures, and pictures inside widgets (the tuner's plot)
        if not img["ok"]:
            found.append(Problem(i, "image", f"an <img> did not load (natural size {img['w']}x{img['h']})"))
    return found


def _animation_problems(i: int, out: dict) -> list[Problem]:
    """An episode player that is missing, shows no frame or one, or lacks its controls."""
    found = []
    if out["htmlAnimation"] and not out["animations"]:
        found.append(Problem(i, "animation", "an episode player was sent but is not on the page"))
    for anim in out["animations"]:
        missing = [b for b in PLAYER_BUTTONS if b not in anim["buttons"]]
        if not anim["img"]:
            found.append(Problem(i, "animation", "the episode player shows no frame (its script did not run?)"))
        elif anim["frames"] < 2:
            found.append(Problem(i, "animation", f"the episode player has {anim['frames']} frame(s)"))
        if missing:
            found.append(Problem(i, "animation", f"the episode player lacks its controls: {', '.join(missing)}"))
    return found


def _figure_text_problems(i: int, out: dict) -> list[Problem]:
    """A figure shown as its text repr instead of drawn."""
    if out["preferred"] == "text/plain" and FIGURE_AS_TEXT.match(out["plain"].strip()):
        return [Problem(i, "figure as text", f"{out['plain'].strip()} shown as text, not drawn")]
    return []


_OUTPUT_CHECKS = (_error_problems, _widget_problems, _image_problems, _animation_problems, _figure_text_problems)
"""The checks of one output, in the order their problems are listed."""


@dataclass
class Notebook:
    """One notebook open in JupyterLab, in one browser page."""

    page: Page
    server: LabServer
    path: str
    page_errors: list[str] = field(default_factory=list)
    panel_id: str = ""

    @classmethod
    def open(cls, browser: Browser, server: LabServer, path: str) -> Notebook:
        """Open ``path`` (relative to the server root) and wait for its kernel to be idle."""
        context = browser.new_context(viewport={"width": 1400, "height": 1000})
        context.set_default_timeout(ACTION_MS)
        page = context.new_page()
        nb = cls(page, server, path)
        page.on("pageerror", lambda exc: nb.page_errors.append(str(exc)[:300]))
        page.goto(server.url(path, workspace=f"t{secrets.token_hex(6)}"), timeout=PAGE_LOAD_S * 1000)
        page.wait_for_function(_JS_PANEL, arg=path, timeout=PAGE_LOAD_S * 1000, polling=250)
        nb.panel_id = page.evaluate("() => window.jupyterapp.shell.currentWidget.id")
        nb._wait_kernel_ready()
        page.evaluate("() => window.jupyterapp.commands.execute('application:toggle-left-area')")
        return nb

    def close(self) -> None:
        try:
            self.page.context.close()
        except Exception:  # noqa: BLE001 - the browser may already be gone
            pass

    def _state(self) -> dict:
        return self.page.evaluate(_JS_STATE)

    def _wait_kernel_ready(self) -> None:
        deadline = time.monotonic() + KERNEL_READY_S
        while time.monotonic() < deadline:
            dialog = self.page.locator(".jp-Dialog .jp-mod-accept")
            if dialog.count():  # "Select Kernel" for a notebook without kernelspec: take the default
                dialog.first.click()
            if self._state()["kernel"] == "idle":
                return
            time.sleep(0.5)
        raise LabError(f"{self.path}: the kernel was not idle within {KERNEL_READY_S} s:\n{self.server.log_tail()}")

    # ------------------------------------------------------------------ running
    def run_all(self, timeout: float = RUN_ALL_S, stall: float = CELL_STALL_S) -> dict:
        """Run > Run All Cells, then wait until the kernel is idle and no cell is queued."""
        self.menu("Run", "runmenu:run-all")
        return self.wait_idle(timeout, expect_all=True, stall=stall)

    def menu(self, menu: str, command: str) -> None:
        """Click ``menu`` in the menu bar, then its item for ``command``."""
        self.page.locator(".lm-MenuBar-itemLabel", has_text=re.compile(f"^{re.escape(menu)}$")).click()
        self.page.locator(f'.lm-Menu-item[data-command="{command}"]').click()

    def wait_idle(self, timeout: float, expect_all: bool = False, stall: float = CELL_STALL_S) -> dict:
        """Wait until nothing is queued and the kernel has been idle for a moment.

        A run that stops at an error leaves later cells unexecuted but idle; that
        ends the wait too (``problems`` then reports the cells that did not run).
        A cell that runs for more than ``stall`` seconds (``CELL_STALL_S``: 60 in
        fast mode, as nbmake's per-cell timeout) fails the wait, so a hang is
        reported in a minute.
        """
        deadline = time.monotonic() + timeout
        time.sleep(0.5)
        idle_since = None
        state = self._state()
        progress = (state["executed"], time.monotonic())  # a cell that runs for ``stall`` s fails, as in nbmake
        while time.monotonic() < deadline:
            state = self._state()
            if state["kernel"] in ("dead", "unknown"):
                raise LabError(f"{self.path}: the kernel died ({state}):\n{self.server.log_tail()}")
            if state["executed"] != progress[0]:
                progress = (state["executed"], time.monotonic())
            elif state["pending"] and time.monotonic() - progress[1] > stall:
                raise LabError(f"{self.path}: a cell has run for more than {stall:.0f} s ({state})")
            done = state["pending"] == 0 and state["kernel"] == "idle"
            if done and expect_all and state["executed"] == state["code"]:
                return state
            if done:
                idle_since = idle_since or time.monotonic()
                if time.monotonic() - idle_since > 3.0:
                    return state
            else:
                idle_since = None
            time.sleep(0.5)
        raise LabError(f"{self.path}: still running after {timeout:.0f} s ({state})")

    def settle(self, timeout: float = SETTLE_S) -> None:
        """Let widgets and images finish rendering (bounded; ``problems`` reports what did not)."""
        try:
            self.page.wait_for_function(_JS_SETTLED, timeout=timeout * 1000, polling=250)
        except Exception:  # noqa: BLE001 - a timeout here is reported as a problem, not raised
            pass
        self.page.wait_for_timeout(500)

    def inspect(self) -> list[dict]:
        return self.page.evaluate(_JS_INSPECT)

    def problems(self) -> list[Problem]:
        self.settle()
        return find_problems(self.inspect(), self.page_errors)

    # ------------------------------------------------------------------ editing
    def find_cell(self, *patterns: str) -> int:
        """The first code cell whose source matches every regular expression in ``patterns``."""
        for cell in self.inspect():
            if cell["type"] == "code" and all(re.search(p, cell["source"]) for p in patterns):
                return int(cell["index"])
        raise LookupError(f"{self.path}: no code cell matches {patterns!r}")

    def _cell(self, index: int):
        return self.page.locator(f"[id='{self.panel_id}'] .jp-Notebook .jp-Cell").nth(index)

    def select(self, index: int) -> None:
        """Make cell ``index`` the active cell (by clicking into it)."""
        self._cell(index).locator(".cm-content").click()

    def type_into(self, index: int, source: str) -> None:
        """Replace the text of cell ``index`` as a student does: click it, select all, paste."""
        editor = self._cell(index).locator(".cm-content")
        editor.click()
        self.page.keyboard.press("ControlOrMeta+a")
        self.page.keyboard.insert_text(source)
        got = self.page.evaluate(
            "(i) => window.jupyterapp.shell.currentWidget.content.widgets[i].model.sharedModel.getSource()", index
        )
        if got.strip() != source.strip():
            raise LabError(f"typing into cell {index} gave {got!r}, not {source!r}")

    def run_cell(self, index: int, timeout: float = CELL_S) -> str:
        """Click cell ``index``, Shift+Enter, wait until it has run; return the text of its outputs."""
        before = self.inspect()[index]["count"]
        self._cell(index).locator(".cm-content").click()
        self.page.keyboard.press("Shift+Enter")
        deadline = time.monotonic() + timeout
        while True:
            cell, state = self.inspect()[index], self._state()
            if cell["count"] not in (None, before) and state["pending"] == 0 and state["kernel"] == "idle":
                break
            if time.monotonic() > deadline:
                raise LabError(f"{self.path}: cell {index} had not run after {timeout:.0f} s ({state})")
            time.sleep(0.3)
        self.settle(timeout=10)
        return "\n".join(o["text"] for o in self.inspect()[index]["outputs"])

    # ------------------------------------------------------------------ pictures
    def screenshot(self, path: Path) -> Path:
        """The whole notebook in one picture: grow the window to the notebook's height, then shoot."""
        path.parent.mkdir(parents=True, exist_ok=True)
        width = (self.page.viewport_size or {"width": 1400})["width"]
        for _ in range(4):  # cells drawn for the first time change the height: repeat until it holds
            dims = self.page.evaluate(
                """() => {
                  const nb = window.jupyterapp.shell.currentWidget.content;
                  const outer = nb.node.querySelector('.jp-WindowedPanel-outer') || nb.node;
                  outer.scrollTop = 0;
                  const last = nb.widgets.length ? nb.widgets[nb.widgets.length - 1].node : null;
                  const bottom = last ? last.getBoundingClientRect().bottom - outer.getBoundingClientRect().top : 0;
                  return {content: Math.ceil(bottom) + 40, client: outer.clientHeight, inner: window.innerHeight};
                }"""
            )
            if dims["content"] <= dims["client"] or dims["inner"] >= MAX_SHOT_HEIGHT:
                break
            height = min(MAX_SHOT_HEIGHT, dims["inner"] - dims["client"] + dims["content"])
            self.page.set_viewport_size({"width": width, "height": height})
            self.settle(timeout=20)
        self.page.screenshot(path=str(path), full_page=True, timeout=120_000)
        return path
