"""Regenerate every report figure and table with one command.

    python -m helpers.report            # full mode, into figures/
    python -m helpers.report --fast     # fast mode (a smoke test of the whole report)
    python -m helpers.report --out DIR  # somewhere else
    python -m helpers.report --only 02_variants 03_bounding   # a subset
    python -m helpers.report --claims   # which claims of the prose hold on the tables of figures/ (runs nothing)
    python -m helpers.report --jobs 1   # in one process (default: one per core in full mode, 1 in fast mode)
    python -m helpers.report --joblib   # every sweep through joblib's workers (or another joblib backend)

Every figure and table comes from the studies the notebooks run
(``helpers.studies``), through the cached multi-seed runner: a second run
re-plots from the cache in seconds and an interrupted run resumes. The runs are
computed by ``--jobs`` processes, one run at a time each: this one walks the
figures and tables from the first, the others from the last (``Assistants``),
so both cores stay busy while this one draws and at the end of every sweep, and
every run is computed once, by whichever process reaches it first. Figures are
written as PNG (README) and SVG (report); tables as ``results.md`` and one CSV
each, with the command, the wall time and the platform of the run (CPU, the SIMD
level torch's and numpy's kernels use, the versions): the same code and seeds
give other last bits on another CPU, and the cart-pole amplifies them. At the
end, the claims of the notebooks' prose (``helpers.studies.claims()``) are
checked on the per-seed tables just written, printed and written to
``claims.md`` (``helpers.claims``).
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from helpers.claims import Verdict


def load_studies() -> tuple[dict, dict]:
    """Every study's figures and tables: ``helpers.studies.registry()``."""
    from helpers.studies import registry

    return registry()


def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Regenerate the report's figures and tables.")
    parser.add_argument("--fast", action="store_true", help="fast mode (small budgets)")
    parser.add_argument("--out", type=Path, default=None, help="output folder (default: figures/)")
    parser.add_argument("--only", nargs="+", default=None, metavar="NAME", help="names of figures/tables to make")
    parser.add_argument("--claims", action="store_true",
                        help="only check the prose's claims on the tables already in the output folder")
    parser.add_argument("--jobs", type=int, default=None,
                        help="processes that compute the runs (default: every core in full mode, 1 in fast mode)")
    parser.add_argument("--joblib", action="store_true",
                        help="compute every sweep through joblib's workers, as the notebooks do (one process; the "
                             "way to another joblib backend, e.g. a Dask cluster)")
    parser.add_argument("--assist", type=Path, default=None, help=argparse.SUPPRESS)  # a second process (_assist)
    args = parser.parse_args(argv)
    if args.claims:
        return print_claims(args.out)
    if args.jobs is not None and args.jobs < 1:
        parser.error(f"--jobs must be a positive number of processes, got {args.jobs}")
    if args.joblib and args.jobs not in (None, 1):
        parser.error("--joblib computes in one process (through joblib's workers): leave out --jobs")

    import matplotlib
    import matplotlib.pyplot as plt

    from helpers.plotting import STYLE

    # The mode must be set before the studies read their budgets; the caller's mode, backend and
    # matplotlib settings come back afterwards.
    mode, backend = os.environ.get("PG_MODE"), matplotlib.get_backend()
    os.environ["PG_MODE"] = "fast" if args.fast else "full"
    import helpers.experiments as experiments

    jobs = experiments.DEFAULT_JOBS
    # every process of the report computes its own share, one run at a time; --joblib: joblib's default (cores)
    experiments.DEFAULT_JOBS = None if args.joblib else 1
    try:
        plt.switch_backend("Agg")
        with plt.rc_context(STYLE):
            return _make(parser, args)
    finally:
        experiments.DEFAULT_JOBS = jobs
        if mode is None:
            os.environ.pop("PG_MODE", None)
        else:
            os.environ["PG_MODE"] = mode
        plt.switch_backend(backend)


def _make(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    """Draw and write every figure and table ``args`` asks for (``main`` sets the mode and the style)."""
    import matplotlib.pyplot as plt

    from helpers.config import REPO_ROOT
    from helpers.experiments import counts
    from helpers.plotting import save

    figures, tables = load_studies()
    wanted = set(args.only) if args.only else None
    unknown = (wanted or set()) - set(figures) - set(tables)
    if unknown:
        parser.error(f"unknown figure or table: {sorted(unknown)}; known: {sorted(set(figures) | set(tables))}")
    items = _items(figures, tables, wanted)
    if args.assist is not None:
        return _assist(items, args.assist)
    out = args.out or (REPO_ROOT / "figures")
    out.mkdir(parents=True, exist_ok=True)
    processes = args.jobs or (1 if args.fast or args.joblib else (os.cpu_count() or 1))

    t_start = time.perf_counter()
    timings: list[tuple[str, float]] = []
    sections = []
    with Assistants(processes - 1, args) as assistants:
        for name, make, is_figure in items:
            t0 = time.perf_counter()
            if is_figure:
                fig = make()
                save(fig, name, out)
                plt.close(fig)
            else:
                rows = make()
                write_csv(out / f"{name}.csv", rows)
                sections.append(f"## {name}\n\n{_section(name, rows)}\n")
            timings.append((name, time.perf_counter() - t0))
            print(f"{'figure' if is_figure else 'table'} {name}: {timings[-1][1]:.1f} s", flush=True)
    total = time.perf_counter() - t_start
    n = counts(assistants.computed)

    command = "python -m helpers.report" + (" --fast" if args.fast else "") + (
        f" --only {' '.join(args.only)}" if args.only else "")
    header = [
        "# Results",
        "",
        f"Generated by `{command}` in {total:.0f} s of wall time, in {_processes(processes)}, "
        f"on {os.cpu_count()} cores ({platform.machine()}, Python {platform.python_version()}): "
        f"{n['computed']} runs computed, {n['cached']} read from the cache.",
        "",
        f"{PLATFORM_LABEL} {platform_line()}",
        "",
        f"Run: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, at commit {commit()}.",
        "",
        *_provenance(out / "results.md"),
        "Every statistic is over run seeds (n = number of seeds). Medians come with the distribution-free "
        "order-statistic interval and its exact coverage; counts (seeds at 500) with Clopper-Pearson intervals; an "
        "IQM only from 10 seeds up, with the number of seeds it averages; no bootstrap. Test reward is the course's "
        "protocol, the mean return of 100 deterministic episodes; the stochastic test reward is the same starts "
        "with the policy sampling its actions, as in training. Every seed's values are in the tables whose names "
        "end in `_seeds` (CSV only).",
        "",
    ]
    if sections and not wanted:  # a subset (--only) leaves the whole report's results.md alone
        (out / "results.md").write_text("\n".join(header + sections))
    print(f"done: {len(timings)} items in {total:.1f} s, in {_processes(processes)} -> {out} "
          f"({n['computed']} runs computed, {n['cached']} read from the cache)")
    if not wanted:  # a subset's folder may lack the tables the claims read
        claims_lines(out, f"on the tables this run wrote ({PLATFORM_LABEL.lower()} {platform_line()})",
                     markdown_to=out / "claims.md")
    return 0


def _items(figures: dict[str, Any], tables: dict[str, Any], wanted: set[str] | None) -> list[tuple[str, Any, bool]]:
    """(name, make, is_figure) of every figure, then every table, that ``wanted`` names (every one if None)."""
    every = [(name, make, True) for name, make in figures.items()] + [(n, m, False) for n, m in tables.items()]
    return [item for item in every if not wanted or item[0] in wanted]


def _processes(n: int) -> str:
    return "1 process" if n == 1 else f"{n} processes"


class Assistants:
    """The report's other processes (``--jobs``): each walks the same figures and tables from the end, computing
    their runs, while this process walks them from the start and writes them.

    Every process computes one run at a time and claims it just before it starts (``helpers.experiments.run``),
    so no run is computed twice and no core waits at the end of a sweep while another sweep is left: the
    processes meet somewhere in the middle, and this one then draws the rest from the cache. The others draw
    their figures too (a study draws as it goes) but write nothing. Their output goes to a log, shown if one
    fails; a failed one costs time, not results (this process computes what it left). ``computed`` is the keys
    of the runs they computed, once they have stopped.
    """

    def __init__(self, n: int, args: argparse.Namespace) -> None:
        self.n, self.args = n, args
        self.computed: set[str] = set()
        self.procs: list[tuple[subprocess.Popen[bytes], Path]] = []
        self.folder: Path | None = None

    def __enter__(self) -> Assistants:
        import tempfile

        from helpers.config import REPO_ROOT

        if self.n < 1:
            return self
        self.folder = Path(tempfile.mkdtemp(prefix="report-assist-"))
        path = os.pathsep.join(filter(None, [str(REPO_ROOT), os.environ.get("PYTHONPATH")]))
        env = {**os.environ, "PYTHONPATH": path,
               # one BLAS and OpenMP thread per process, as joblib gives its workers
               "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
        for k in range(self.n):
            folder = self.folder / str(k)
            folder.mkdir()
            cmd = [sys.executable, "-m", "helpers.report", "--assist", str(folder)]
            cmd += ["--fast"] if self.args.fast else []
            cmd += ["--only", *self.args.only] if self.args.only else []
            log = (folder / "log.txt").open("wb")
            self.procs.append((subprocess.Popen(cmd, cwd=REPO_ROOT, env=env, stdout=log, stderr=subprocess.STDOUT),
                               folder))
            log.close()
        return self

    def __exit__(self, *exc: object) -> None:
        import shutil
        import signal

        for proc, _ in self.procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)  # it writes what it computed, then stops
        for proc, folder in self.procs:
            try:
                code = proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                proc.kill()
                code = proc.wait()
            keys = folder / KEYS_FILE
            if keys.exists():
                self.computed |= set(keys.read_text().split())
            if code not in (0, -signal.SIGTERM):
                tail = (folder / "log.txt").read_text(errors="replace").splitlines()[-15:]
                print(f"warning: the report's process {folder.name} stopped with exit code {code}; this process "
                      "computed what it left. The end of its log:\n  " + "\n  ".join(tail), file=sys.stderr)
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)


KEYS_FILE = "computed.txt"
"""Where an assisting process (``--assist FOLDER``) writes the keys of the runs it computed."""


def _assist(items: list[tuple[str, Any, bool]], folder: Path) -> int:
    """An assisting process of ``Assistants``: make every one of ``items`` (``_items``) from the last, writing
    nothing but the keys of the runs it computed (``KEYS_FILE`` in ``folder``), after each item and when it is
    stopped."""
    import signal

    import matplotlib.pyplot as plt

    from helpers.experiments import SEEN

    def stop(*_: object) -> None:
        raise SystemExit(0)

    def write_keys() -> None:
        tmp = folder / (KEYS_FILE + ".tmp")
        tmp.write_text("\n".join(sorted(SEEN["computed"])))
        os.replace(tmp, folder / KEYS_FILE)

    signal.signal(signal.SIGTERM, stop)
    try:
        for name, make, is_figure in reversed(items):
            made = make()
            if is_figure:
                plt.close(made)
            write_keys()
            print(f"{name}: done", flush=True)
    finally:
        write_keys()
    return 0


PLATFORM_LABEL = "Platform:"
"""The line of ``results.md`` that records the platform of the run (``platform_line``)."""


def cpu_name() -> str:
    """The CPU's model name (``/proc/cpuinfo``; elsewhere ``platform.processor()``, or the machine type)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return " ".join(line.split(":", 1)[1].split())
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown CPU"


def numpy_simd() -> str:
    """numpy's SIMD extensions: the baseline it was built for and those found on this CPU for its dispatched loops
    (``numpy.show_config(mode="dicts")["SIMD Extensions"]``)."""
    import numpy as np

    simd = np.show_config(mode="dicts").get("SIMD Extensions", {})
    baseline, found = " ".join(simd.get("baseline", [])), " ".join(simd.get("found", []))
    return f"baseline {baseline or 'none'}, found {found or 'none'}"


def platform_line() -> str:
    """What decides a run's last bits besides the code and the seeds: the CPU, the SIMD level of torch's kernels
    (``torch.backends.cpu.get_cpu_capability()``) and of numpy's loops, and the versions of Python, torch, numpy."""
    import numpy as np
    import torch

    return (f"{cpu_name()} ({platform.machine()}); torch {torch.__version__}, SIMD "
            f"{torch.backends.cpu.get_cpu_capability()}; numpy {np.__version__}, SIMD {numpy_simd()}; "
            f"Python {platform.python_version()}")


def recorded_platform(results_md: str) -> str | None:
    """The platform line a run recorded in its ``results.md`` (None for a run that recorded none)."""
    match = re.search(rf"^{re.escape(PLATFORM_LABEL)} (.+)$", results_md, re.M)
    return match[1].strip() if match else None


def commit() -> str:
    """The repository's commit (short), marked when the work tree has changes outside figures/ (which the run itself
    writes); "unknown" outside git."""
    from helpers.config import REPO_ROOT

    def git(*cmd: str) -> str:
        return subprocess.run(["git", *cmd], cwd=REPO_ROOT, capture_output=True, text=True, timeout=30,
                              check=True).stdout.strip()

    try:
        head = git("rev-parse", "--short", "HEAD")
        changed = git("status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)figures")
        return head + (" with uncommitted changes" if changed else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def claims_lines(folder: Path, header: str, markdown_to: Path | None = None) -> list[Verdict]:
    """Print every registered claim's verdict on the per-seed tables of ``folder``, one line each (notebook, id,
    verdict, Holm-adjusted p, n), after ``header``; write them as markdown to ``markdown_to`` if given."""
    from helpers.claims import check, markdown
    from helpers.studies import claims

    verdicts = check(claims(), folder)
    print(f"\nClaims of the prose: {header}")
    for v in verdicts:
        print(f"  {v.line()}")
    if not verdicts:
        print("  (no claims registered)")
    if markdown_to is not None:
        markdown_to.write_text(markdown(verdicts, header))
    return verdicts


def print_claims(out: Path | None) -> int:
    """``--claims``: print which claims hold on the tables already in ``out`` (figures/), running nothing.
    Returns 1 if a claim cannot be evaluated on them."""
    from helpers.config import REPO_ROOT

    folder = out or (REPO_ROOT / "figures")
    if not folder.is_dir():
        print(f"error: no folder {folder}: --claims reads the tables a run of the report wrote there", file=sys.stderr)
        return 2
    results = folder / "results.md"
    recorded = recorded_platform(results.read_text()) if results.exists() else None
    verdicts = claims_lines(folder, f"on the tables of {folder} (run on {recorded or 'a platform it did not record'})")
    return 1 if any(v.test is None for v in verdicts) else 0


SEEDS_SUFFIX = "_seeds"
"""Tables of every seed's values (long format: arm, seed, metrics) end in this; results.md points at their CSV."""


def _section(name: str, rows: list[dict[str, Any]]) -> str:
    """A table's section of results.md: the table itself, or, for a per-seed table, where its rows are."""
    from helpers.plotting import markdown_table

    if not rows:
        return "(no rows)"
    if name.endswith(SEEDS_SUFFIX):
        arms = len({r.get("arm") for r in rows})
        return f"Every seed's values, {len(rows)} rows ({arms} arms): `{name}.csv`."
    return markdown_table(rows, floatfmt=".2f")


def _provenance(path: Path) -> list[str]:
    """The paragraph of ``path`` that starts with "Provenance" (how the cached results were computed: written by
    hand after a run from an empty cache), and a blank line; nothing if there is none. A re-plot keeps it."""
    if not path.exists():
        return []
    for paragraph in path.read_text().split("\n\n"):
        if paragraph.startswith("Provenance"):
            return [paragraph.strip(), ""]
    return []


if __name__ == "__main__":
    sys.exit(main())
