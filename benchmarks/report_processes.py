"""The report's runs computed two ways, side by side: through joblib's workers, and in one process per core.

A subset of the report (``--only``; by default notebook 02's baseline sweep, its choice of b judged on fresh
seeds and the worked example of the student's own baseline: four sweeps of 10 to 45 runs, with figures drawn
between them) is made in full mode (``--fast``: fast mode), each time from an empty cache of its own:

* ``joblib``: ``python -m helpers.report --joblib``: one process walks the items, and each sweep computes its
  runs through joblib's workers, one per core, as a notebook in full mode does (in fast mode, in this process
  alone, as a notebook's fast default); the process waits at the end of every sweep for its last run, and the
  workers wait while it draws;
* ``processes``: ``python -m helpers.report --jobs N`` (N = ``--jobs``, default every core): this process walks
  the items from the first, the others from the last, each computing one run at a time.

Each round runs both, alternating which goes first; each run is a fresh Python process. Printed per run: the
wall time, the machine's CPU time over it (``/proc/stat``: every process, so the machine should be otherwise
idle; the load average before each run is printed), their ratio as a share of the cores, the runs computed;
then the ratio of the wall times, joblib / processes, per round and its median. The two ways must give the
same tables: the CSVs of each round are compared, the columns of seconds left out (they are clocks).

Speed is printed, never asserted: the machine may be shared.

    python benchmarks/report_processes.py [--rounds 2] [--jobs 2] [--only NAME ...] [--fast]
"""

from __future__ import annotations

import argparse
import csv
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_ONLY = ("02_baseline_sweep", "02_baseline_sweep_seeds", "02_b_choice", "02_own_baseline")
COUNTS = re.compile(r"(\d+) runs computed")
CLOCKS = re.compile(r"second|\bs per\b|seconds|steps_per_second")
"""Columns that are clocks (training seconds and what is measured in them), left out of the comparison."""


def cpu_seconds() -> float | None:
    """Busy CPU time of the whole machine so far (user + nice + system + irq + softirq), or None off Linux."""
    try:
        fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
    except OSError:
        return None
    user, nice, system, _idle, _iowait, irq, softirq = (int(x) for x in fields[:7])
    return (user + nice + system + irq + softirq) / os.sysconf("SC_CLK_TCK")


@dataclass(frozen=True)
class Run:
    """One run of an arm: its wall time and the machine's CPU time over it (s), the load average before it, the
    runs it computed and the folder of its figures and tables."""

    arm: str
    wall: float
    cpu: float
    load: float
    runs: int
    out: Path


def run_arm(arm: str, only: list[str], jobs: int, fast: bool, folder: Path) -> Run:
    """One run of ``arm`` from an empty cache in ``folder``: its wall time, the machine's CPU time, its runs."""
    out, cache = folder / "out", folder / "cache"
    out.mkdir(parents=True)
    env = {**os.environ, "PG_CACHE_DIR": str(cache), "PG_MODE": "fast" if fast else "full",
           "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    how = ["--joblib"] if arm == "joblib" else ["--jobs", str(jobs)]
    cmd = [sys.executable, "-m", "helpers.report", *how, "--out", str(out), "--only", *only]
    cmd += ["--fast"] if fast else []
    load = os.getloadavg()[0]
    cpu0, t0 = cpu_seconds(), time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    wall, cpu1 = time.perf_counter() - t0, cpu_seconds()
    if proc.returncode != 0:
        raise SystemExit(f"{arm} failed (exit {proc.returncode}):\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    counted = COUNTS.search(proc.stdout)
    cpu = float("nan") if cpu0 is None or cpu1 is None else cpu1 - cpu0
    return Run(arm, wall, cpu, load, int(counted[1]) if counted else -1, out)


def tables_of(out: Path) -> dict[str, list[dict[str, str]]]:
    """Every CSV of ``out``, its clock columns left out."""
    got = {}
    for path in sorted(out.glob("*.csv")):
        with path.open() as f:
            got[path.name] = [{k: v for k, v in row.items() if not CLOCKS.search(k)} for row in csv.DictReader(f)]
    return got


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2, help="rounds, each running both ways (default 2)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="processes of the report's way")
    parser.add_argument("--only", nargs="+", default=list(DEFAULT_ONLY), help="the report's items to make")
    parser.add_argument("--fast", action="store_true", help="fast mode (a smoke test of this script)")
    args = parser.parse_args(argv)
    if args.rounds < 1 or args.jobs < 1:
        parser.error(f"--rounds and --jobs must be >= 1, got {args.rounds} and {args.jobs}")

    cores = os.cpu_count() or 1
    print(f"{'fast' if args.fast else 'full'} mode, {cores} cores, items: {' '.join(args.only)}")
    print(f"{'round':>5}  {'arm':<10} {'load':>5} {'wall s':>8} {'CPU s':>8} {'cores busy':>10} {'runs':>5}")
    ratios = []
    with tempfile.TemporaryDirectory(prefix="report-processes-") as tmp:
        for k in range(args.rounds):
            arms = ("joblib", "processes") if k % 2 == 0 else ("processes", "joblib")
            done: dict[str, Run] = {}
            for arm in arms:
                r = done[arm] = run_arm(arm, args.only, args.jobs, args.fast, Path(tmp) / f"{k}-{arm}")
                print(f"{k + 1:>5}  {arm:<10} {r.load:>5.2f} {r.wall:>8.1f} {r.cpu:>8.1f} {r.cpu / r.wall:>10.2f} "
                      f"{r.runs:>5}")
            ratios.append(done["joblib"].wall / done["processes"].wall)
            same = tables_of(done["joblib"].out) == tables_of(done["processes"].out)
            print(f"       wall joblib / processes: {ratios[-1]:.2f}; the tables (clocks left out) are "
                  f"{'the same' if same else 'DIFFERENT'}")
            if not same:
                return 1
    print(f"median of the {len(ratios)} rounds' ratios (joblib / processes, wall): {statistics.median(ratios):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
