"""The benchmark scripts run: each one's --help, and the REINFORCE speed table on a tiny budget.

Speed is printed by the scripts, never asserted here; these tests only keep the scripts working.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=300, cwd=BENCHMARKS.parent)


@pytest.mark.parametrize("script", sorted(p.name for p in BENCHMARKS.glob("*.py")))
def test_every_benchmark_starts(script: str):
    proc = run(str(BENCHMARKS / script), "--help")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "usage:" in proc.stdout


def test_reinforce_speed_prints_its_table_on_a_tiny_budget():
    proc = run(str(BENCHMARKS / "reinforce_speed.py"), "--episodes", "3", "--seeds", "0", "1", "--warmup", "2",
               "--repeats", "1")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "template" in proc.stdout and "helpers" in proc.stdout


def test_reinforce_speed_rejects_seeds_the_streams_do_not_allow():
    for seeds in (["9"], ["10"]):  # 9 warms up; run seeds stop at 9
        proc = run(str(BENCHMARKS / "reinforce_speed.py"), "--episodes", "3", "--seeds", *seeds)
        assert proc.returncode == 2 and "--seeds must be in 0-8" in proc.stderr
