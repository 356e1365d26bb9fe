"""Imports: every module of helpers/ imports on its own, and helpers/ has no import cycle.

Importing alone: each module is imported in an interpreter where no other
helpers module was imported first, so a module that works only after some
other module has filled a registry, or that sits on a cycle which breaks when
it is entered from that side, fails here. To keep this fast, one interpreter
first imports the third-party packages helpers/ imports at module level
(torch, gymnasium, matplotlib, ...), then forks one child per module; each
child imports its module into a ``sys.modules`` that holds no helpers module.

No cycle: the import graph is read from the source with ``ast``: every
``import helpers.x`` and ``from helpers... import ...`` statement, at module
level or inside a function (a deferred import is still an edge of the cycle,
only a later one), with ``from helpers import x`` resolved to ``helpers.x``
when ``x`` is a submodule.
"""

from __future__ import annotations

import ast
import importlib.util
import json
import os
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest

pytestmark = pytest.mark.xdist_group("imports")  # one worker: its module fixtures are set up once

REPO_ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "helpers"


def module_files(root: Path = REPO_ROOT, package: str = PACKAGE) -> dict[str, Path]:
    """Dotted name -> source file of every module of ``package`` (packages by their ``__init__.py``)."""
    out = {}
    for path in sorted((root / package).rglob("*.py")):
        rel = path.relative_to(root).with_suffix("")
        parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
        if "__pycache__" not in parts:
            out[".".join(parts)] = path
    return out


def _imports(tree: ast.AST) -> Iterator[tuple[ast.Import | ast.ImportFrom, bool]]:
    """Every import statement of ``tree``, and whether it runs when the module is imported (not in a function)."""

    def visit(node: ast.AST, deferred: bool) -> Iterator[tuple[ast.Import | ast.ImportFrom, bool]]:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                yield child, not deferred
            inner = deferred or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            yield from visit(child, inner)

    yield from visit(tree, False)


def _absolute(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    """The module a ``from ... import`` statement reads from, relative imports resolved."""
    if not node.level:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph(root: Path = REPO_ROOT, package: str = PACKAGE) -> dict[str, set[str]]:
    """Module -> the modules of ``package`` it imports (module-level and function-level imports)."""
    files = module_files(root, package)
    graph: dict[str, set[str]] = {name: set() for name in files}
    for name, path in files.items():
        is_package = path.name == "__init__.py"
        for node, _ in _imports(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                source = _absolute(node, name, is_package)
                # ``from helpers import x``: the submodule helpers.x if there is one, else the package itself
                targets = [f"{source}.{a.name}" if f"{source}.{a.name}" in files else source for a in node.names]
            graph[name].update(t for t in targets if t in files and t != name)
    return graph


def third_party_imports(root: Path = REPO_ROOT, package: str = PACKAGE) -> list[str]:
    """The modules outside ``package`` that its modules import when they are imported (for preloading)."""
    found = set()
    for path in module_files(root, package).values():
        for node, at_import in _imports(ast.parse(path.read_text(), str(path))):
            if not at_import or (isinstance(node, ast.ImportFrom) and node.level):
                continue
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            found.update(n for n in names if n.split(".")[0] not in (package, "__future__", ""))
    return sorted(found)


def knots(graph: dict[str, set[str]]) -> list[set[str]]:
    """The strongly connected components of ``graph`` with more than one module: the modules on a cycle."""
    tarjan = Tarjan(graph)
    for v in sorted(graph):
        if v not in tarjan.index:
            tarjan.connect(v)
    return sorted(tarjan.components, key=min)


class Tarjan:
    """Tarjan's algorithm on ``graph``: ``connect`` visits a module and collects the components it closes."""

    def __init__(self, graph: dict[str, set[str]]) -> None:
        self.graph = graph
        self.index: dict[str, int] = {}
        self.low: dict[str, int] = {}
        self.stack: list[str] = []
        self.on_stack: set[str] = set()
        self.components: list[set[str]] = []

    def connect(self, v: str) -> None:
        """Number ``v``, visit what it imports, and close its component if ``v`` is its root."""
        self.index[v] = self.low[v] = len(self.index)
        self.stack.append(v)
        self.on_stack.add(v)
        for w in sorted(self.graph[v]):
            if w not in self.index:
                self.connect(w)
                self.low[v] = min(self.low[v], self.low[w])
            elif w in self.on_stack:
                self.low[v] = min(self.low[v], self.index[w])
        if self.low[v] == self.index[v]:
            self.close(v)

    def close(self, v: str) -> None:
        """Pop the component whose root is ``v`` off the stack; keep it if it has more than one module."""
        component = set()
        while True:
            w = self.stack.pop()
            self.on_stack.discard(w)
            component.add(w)
            if w == v:
                break
        if len(component) > 1:
            self.components.append(component)


def shortest_cycle(graph: dict[str, set[str]], knot: set[str]) -> list[str]:
    """``[a, b, ..., a]``, a shortest cycle through the first module of ``knot`` (breadth first)."""
    start = min(knot)
    parent: dict[str, str] = {}
    frontier = [start]
    while start not in parent:
        reached = []
        for v in frontier:
            for w in sorted(graph[v] & knot):
                if w not in parent:
                    parent[w] = v
                    reached.append(w)
        frontier = reached
    path = [start]
    while len(path) == 1 or path[-1] != start:
        path.append(parent[path[-1]])
    return path[::-1]


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle ``[a, b, ..., a]`` for each knot of ``graph``."""
    return [shortest_cycle(graph, knot) for knot in knots(graph)]


def describe(graph: dict[str, set[str]]) -> str:
    """Each knot of ``graph``: a cycle, and the other modules of the knot if there are more."""
    out = []
    for knot in knots(graph):
        cycle = shortest_cycle(graph, knot)
        rest = sorted(knot - set(cycle))
        out.append(" -> ".join(cycle) + (f" (other modules on cycles with these: {', '.join(rest)})" if rest else ""))
    return "; ".join(out)


# ------------------------------------------------------------------ the import graph


def test_helpers_has_no_import_cycle():
    graph = import_graph()
    assert graph["helpers"] == {"helpers.envs"}, "the graph should see helpers/__init__.py's import"
    cycles = find_cycles(graph)
    assert not cycles, f"import cycles in helpers/: {describe(graph)}"


def test_the_graph_sees_every_kind_of_import(tmp_path: Path):
    """The cycle finder on a made-up package: each kind of import closes a cycle it must name."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    files = {
        "__init__.py": "",
        "a.py": "from pkg.b import thing\n",  # from-import of a name
        "b.py": "def f():\n    import pkg.a\n\nthing = 1\n",  # deferred, in a function
        "c.py": "from pkg import d\n",  # from the package, a submodule
        "d.py": "from . import c\n",  # relative
        "e.py": "import pkg.sub.f as f\n",  # a dotted import
        "sub/__init__.py": "from pkg.sub.f import g\n",  # a package importing its submodule: no cycle
        "sub/f.py": "from ..e import f\n\ndef g():\n    pass\n",  # relative, two levels up
        "leaf.py": "import os\nfrom pkg import a\nimport pkg\n",
    }
    for rel, text in files.items():
        (pkg / rel).write_text(text)
    graph = import_graph(tmp_path, "pkg")
    assert graph["pkg.leaf"] == {"pkg", "pkg.a"}
    assert find_cycles(graph) == [
        ["pkg.a", "pkg.b", "pkg.a"],
        ["pkg.c", "pkg.d", "pkg.c"],
        ["pkg.e", "pkg.sub.f", "pkg.e"],
    ]
    assert describe(graph).startswith("pkg.a -> pkg.b -> pkg.a; ")
    graph["pkg.b"].clear()
    graph["pkg.d"].clear()
    graph["pkg.sub.f"].clear()
    assert find_cycles(graph) == []


# ------------------------------------------------------------------ each module alone

DRIVER = textwrap.dedent(
    """
    import importlib, json, os, sys, traceback

    preload, modules, out = json.loads(sys.argv[1]), json.loads(sys.argv[2]), sys.argv[3]
    for name in preload:
        try:
            importlib.import_module(name)
        except Exception:
            pass  # the module that needs it fails below, with its own traceback
    early = sorted(m for m in sys.modules if m == "helpers" or m.startswith("helpers."))
    results = {}
    for name in modules:
        if early:
            results[name] = f"third-party preloads imported {early}"
            continue
        sys.stdout.flush()
        sys.stderr.flush()
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: import one module, report, leave without cleanup
            os.close(read)
            try:
                importlib.import_module(name)
                message = ""
            except BaseException:
                message = traceback.format_exc()
            os.write(write, (message or "ok").encode())
            os._exit(0)
        os.close(write)
        chunks = []
        while chunk := os.read(read, 65536):
            chunks.append(chunk)
        os.close(read)
        _, status = os.waitpid(pid, 0)
        message = b"".join(chunks).decode()
        results[name] = None if message == "ok" else (message or f"the child died (wait status {status})")
    with open(out, "w") as f:
        json.dump(results, f)
    """
)


@pytest.fixture(scope="module")
def alone(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str | None]:
    """Module -> None if it imported alone, else the traceback."""
    modules = sorted(module_files())
    out = tmp_path_factory.mktemp("imports") / "results.json"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}
    if not hasattr(os, "fork"):  # one interpreter per module
        results = {}
        for name in modules:
            r = subprocess.run(
                [sys.executable, "-c", f"import {name}"],
                cwd=REPO_ROOT,
                env=env,
                capture_output=True,
                text=True,
                timeout=120,
            )
            results[name] = None if r.returncode == 0 else r.stderr
        return results
    r = subprocess.run(
        [sys.executable, "-c", DRIVER, json.dumps(third_party_imports()), json.dumps(modules), str(out)],
        cwd=REPO_ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(out.read_text())


def instructor_modules(root: Path = REPO_ROOT, package: str = PACKAGE) -> set[str]:
    """The modules that import nbgrader when they are imported: the instructor's tools, which a student's (and
    the other Pythons' test) environment does not install."""
    out = set()
    for name, path in module_files(root, package).items():
        for node, at_import in _imports(ast.parse(path.read_text(), str(path))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            if at_import and any(n.split(".")[0] == "nbgrader" for n in names):
                out.add(name)
    return out


HAS_NBGRADER = importlib.util.find_spec("nbgrader") is not None


@pytest.mark.parametrize("module", sorted(module_files()))
def test_module_imports_alone(alone: dict[str, str | None], module: str):
    if not HAS_NBGRADER and module in instructor_modules():
        pytest.skip(f"{module} needs the instructor's tools (pip install -r requirements-instructor.txt)")
    assert alone[module] is None, f"`import {module}` in a fresh interpreter failed:\n{alone[module]}"


def test_the_instructors_modules_are_found():
    assert "helpers.course.export" in instructor_modules()  # an nbgrader ExportPlugin
    assert "helpers.course.kit" not in instructor_modules()  # a student's kit builds without nbgrader


def test_importing_helpers_changes_no_matplotlib_setting():
    """Style is applied by a call (helpers.plotting.use_style), never as a side effect of an import."""
    code = (
        "import importlib, json, pkgutil, matplotlib\n"
        "before = {k: str(v) for k, v in matplotlib.rcParams.items()}\n"
        "import helpers\n"
        f"skip = {sorted(instructor_modules()) if not HAS_NBGRADER else []!r}\n"
        "for m in pkgutil.walk_packages(helpers.__path__, 'helpers.'):\n"
        "    if m.name not in skip:\n"
        "        importlib.import_module(m.name)\n"
        "after = {k: str(v) for k, v in matplotlib.rcParams.items()}\n"
        "print(json.dumps(sorted(k for k in before if before[k] != after[k])))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert json.loads(result.stdout.strip().splitlines()[-1]) == []
