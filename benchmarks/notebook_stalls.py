"""Stalls of notebook execution: the widget notebooks run again and again, two at a time, on busy cores.

Executes notebooks 00 and 04 (the two that display ipywidgets) with nbclient, the
engine nbmake, nbconvert and nbgrader use, two kernels at a time, while
``--burners`` processes spin on the CPU. Each run records the seconds of every
cell. A run *stalled* when one of its cells took more than ``--slack`` seconds
longer than the same cell's median over all runs: the work did not need that
time, the executor waited for a message that had already arrived (or hit the
cell timeout). The script prints one line per run and the count of stalls, per
notebook, and exits 1 when there was any.

    python benchmarks/notebook_stalls.py [--runs 30] [--timeout 60] [--burners 2]

Before the fix (helpers.widgets showing its plots through an ``ipywidgets.Output``)
this reported stalls in the interactive cells; run it on an older checkout to
see them. ``--pattern output`` runs, instead of the course's notebooks, a small
notebook that displays a figure into an Output widget, the pattern the fix
removed, against ``--pattern image`` (the same figure as an Image widget, what
helpers.widgets does now): the mechanism, side by side with the fix, on any checkout.

    python benchmarks/notebook_stalls.py                    # the course's widget notebooks
    python benchmarks/notebook_stalls.py --pattern output   # the removed pattern, alone
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ["00_cartpole_environment.ipynb", "04_discrete_actions.ipynb"]


def burn(stop: mp.synchronize.Event) -> None:
    """Keeps one core busy until ``stop`` is set."""
    x = 0
    while not stop.is_set():
        for _ in range(100_000):
            x += 1


PATTERNS = {
    "output": "out = W.Output()\ndisplay(out)\nwith out:\n    out.clear_output(wait=True)\n    display(fig)",
    "image": "display(W.Image(value=png, format='png'))",
}
"""The cell each ``--pattern`` runs: a figure shown through an Output widget, or as an Image widget."""

PATTERN_SETUP = """import io
import ipywidgets as W
import matplotlib.pyplot as plt
from IPython.display import display
fig, ax = plt.subplots()
ax.plot([0, 1], [0, 1])
buf = io.BytesIO()
fig.savefig(buf, format="png")
png = buf.getvalue()
plt.close(fig)"""


def pattern_notebook(pattern: str, folder: Path) -> Path:
    """A notebook of one set-up cell and five cells of ``PATTERNS[pattern]``."""
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(PATTERN_SETUP)] + [
        nbformat.v4.new_code_cell(PATTERNS[pattern]) for _ in range(5)
    ]
    path = folder / f"pattern_{pattern}.ipynb"
    nbformat.write(nb, path)
    return path


def execute(path: str, timeout: int) -> tuple[str, float, list[float], str]:
    """Executes one notebook in a fresh kernel: (name, seconds, seconds per code cell, error or "")."""
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError

    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=timeout, kernel_name="python3")
    started: dict[int, float] = {}
    cells: dict[int, float] = {}

    def on_start(cell, cell_index):  # the executor's clock, not the kernel's: a stall is the executor waiting
        started[cell_index] = time.perf_counter()

    def on_done(cell, cell_index, execute_reply):
        cells[cell_index] = time.perf_counter() - started[cell_index]

    client.on_cell_start = on_start
    client.on_cell_executed = on_done
    error = ""
    start = time.perf_counter()
    try:
        client.execute(cwd=str(Path(path).parent))
    except CellTimeoutError:
        error = "cell timeout"
    except CellExecutionError as e:
        error = f"cell error: {str(e).splitlines()[-1][:80] if str(e) else type(e).__name__}"
    seconds = time.perf_counter() - start
    code = [i for i, c in enumerate(nb.cells) if c.cell_type == "code"]
    return Path(path).name, seconds, [cells.get(i, float(timeout)) for i in code], error


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30, help="notebook executions in all (default 30)")
    parser.add_argument("--timeout", type=int, default=60, help="nbclient's per-cell timeout in seconds")
    parser.add_argument("--burners", type=int, default=2, help="busy processes beside the two kernels")
    parser.add_argument("--slack", type=float, default=10.0, help="seconds over a cell's median that count as a stall")
    parser.add_argument("--student", action="store_true", help="the student notebooks instead of the solved ones")
    parser.add_argument("--pattern", choices=sorted(PATTERNS), help="a small notebook of one display pattern instead")
    args = parser.parse_args(argv)
    if args.runs < 2:
        parser.error("--runs must be at least 2: a stall is measured against the median run")

    os.environ.setdefault("PG_MODE", "fast")
    tmp = tempfile.TemporaryDirectory()
    if args.pattern:
        names = [pattern_notebook(args.pattern, Path(tmp.name)).name]
        folder = Path(tmp.name)
        what = f"a notebook showing a figure as {PATTERNS[args.pattern].splitlines()[0]!r}"
    else:
        names = NOTEBOOKS
        folder = REPO_ROOT / "notebooks" / ("" if args.student else "solutions")
        what = f"{', '.join(names)} ({'student' if args.student else 'solved'}, PG_MODE={os.environ['PG_MODE']})"
    paths = [str(folder / names[i % len(names)]) for i in range(args.runs)]
    print(
        f"{args.runs} runs of {what}, 2 at a time, {args.burners} busy processes, cell timeout {args.timeout} s; "
        f"{os.cpu_count()} cores",
        flush=True,
    )
    ctx = mp.get_context("spawn")
    stop = ctx.Event()
    burners = [ctx.Process(target=burn, args=(stop,), daemon=True) for _ in range(args.burners)]
    for b in burners:
        b.start()
    results = []
    start = time.perf_counter()
    try:
        with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
            futures = [pool.submit(execute, p, args.timeout) for p in paths]
            for i, f in enumerate(futures):
                results.append(f.result())
                name, seconds, cells, error = results[-1]
                print(
                    f"  run {i + 1:2d} {name:32s} {seconds:6.1f} s  slowest cell {max(cells):5.1f} s {error}",
                    flush=True,
                )
    finally:
        tmp.cleanup()
        stop.set()
        for b in burners:
            b.join(timeout=5)
    total = time.perf_counter() - start

    stalls = 0
    for name in names:
        runs = [r for r in results if r[0] == name]
        medians = [statistics.median(c[k] for _, _, c, _ in runs) for k in range(len(runs[0][2]))]
        stalled = []
        for i, (_, seconds, cells, error) in enumerate(runs):
            late = [(k, c - m) for k, (c, m) in enumerate(zip(cells, medians, strict=True)) if c - m > args.slack]
            if late or error:
                stalled.append(i)
                where = ", ".join(f"code cell {k} +{d:.0f} s" for k, d in late) or error
                print(f"  stalled: {name} run {i + 1} ({seconds:.0f} s): {where}")
        stalls += len(stalled)
        print(
            f"{name}: {len(stalled)} of {len(runs)} runs stalled; median run "
            f"{statistics.median(r[1] for r in runs):.1f} s, slowest {max(r[1] for r in runs):.1f} s"
        )
    print(f"stalls: {stalls} of {len(results)} runs ({total:.0f} s in all)")
    return 1 if stalls else 0


if __name__ == "__main__":
    sys.exit(main())
