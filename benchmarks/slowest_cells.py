"""The slowest cells of every notebook in fast mode, from an empty cache: the margin under nbmake's timeout.

Executes each notebook (the student versions and the solved ones) with nbclient,
the engine nbmake uses, one at a time, in fast mode, with a new empty cache
(``PG_CACHE_DIR`` in a temporary folder, so every study computes), and times
every cell on the executor's clock. Prints the slowest ``--top`` cells of each
notebook and, last, the slowest of all beside the per-cell timeout of the test
suite (``--nbmake-timeout`` in pyproject.toml). Seconds are printed, never
asserted; the load average is printed too, since the machine may be shared.

    python benchmarks/slowest_cells.py [--top 3] [--only 02_reinforce ...]
"""

from __future__ import annotations

import argparse
import os
import re
import tempfile
import time
from datetime import datetime
from pathlib import Path

import nbformat
from nbclient import NotebookClient

REPO_ROOT = Path(__file__).resolve().parents[1]


def cell_seconds(path: Path, cache: Path) -> list[tuple[float, int, str]]:
    """(seconds, cell index, first line) of every code cell of ``path``, run in fast mode."""
    nb = nbformat.read(path, as_version=4)
    os.environ.update(PG_MODE="fast", PG_CACHE_DIR=str(cache))
    if path.parent.name == "solutions":
        os.environ["PG_STRICT"] = "1"
    else:
        os.environ.pop("PG_STRICT", None)
    NotebookClient(nb, timeout=600, resources={"metadata": {"path": str(path.parent)}}, record_timing=True).execute()
    out = []
    for i, cell in enumerate(nb.cells):
        timing = cell.metadata.get("execution", {})
        if cell.cell_type == "code" and "shell.execute_reply" in timing:
            start = datetime.fromisoformat(timing["iopub.execute_input"].replace("Z", "+00:00"))
            end = datetime.fromisoformat(timing["shell.execute_reply"].replace("Z", "+00:00"))
            out.append(((end - start).total_seconds(), i, cell.source.strip().splitlines()[0][:60]))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top", type=int, default=3, help="cells to show per notebook")
    parser.add_argument("--only", nargs="*", default=None, help="notebook names (without .ipynb)")
    args = parser.parse_args()
    timeout = re.search(r"--nbmake-timeout=(\d+)", (REPO_ROOT / "pyproject.toml").read_text())
    paths = [p for folder in ("notebooks", "notebooks/solutions") for p in sorted((REPO_ROOT / folder).glob("*.ipynb"))]
    paths = [p for p in paths if args.only is None or p.stem in args.only]
    print(f"load average at the start: {os.getloadavg()[0]:.1f} (cores: {os.cpu_count()})")
    slowest: tuple[float, str] = (0.0, "")
    for path in paths:
        with tempfile.TemporaryDirectory() as cache:
            t0 = time.perf_counter()
            cells = sorted(cell_seconds(path, Path(cache)), reverse=True)
            total = time.perf_counter() - t0
        name = path.relative_to(REPO_ROOT / "notebooks")
        print(f"{name}: {total:.1f} s in all; slowest cells: "
              + "; ".join(f"[{i}] {s:.1f} s `{line}`" for s, i, line in cells[: args.top]))
        if cells and cells[0][0] > slowest[0]:
            slowest = (cells[0][0], f"{name} cell {cells[0][1]}")
    print(f"slowest cell of all: {slowest[0]:.1f} s ({slowest[1]}); per-cell timeout of the tests: "
          f"{timeout.group(1) if timeout else '?'} s")
    print(f"load average at the end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
