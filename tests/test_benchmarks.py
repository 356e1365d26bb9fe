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
               "--repeats", "2")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "template" in proc.stdout and "helpers" in proc.stdout
    assert "where train's time goes" in proc.stdout and "Adam.step" in proc.stdout and "backward" in proc.stdout
    assert "the fastest of 2 clocked runs each" in proc.stdout and "(unclocked, the table above:" in proc.stdout


def test_reinforce_speed_rejects_seeds_the_streams_do_not_allow():
    for seeds in (["9"], ["10"]):  # 9 warms up; run seeds stop at 9
        proc = run(str(BENCHMARKS / "reinforce_speed.py"), "--episodes", "3", "--seeds", *seeds)
        assert proc.returncode == 2 and "--seeds must be in 0-8" in proc.stderr


def test_reinforce_instructions_child_runs_each_loop_and_the_counts_are_parsed():
    """The child runs a loop and reports its steps after the first episode; the parent reads callgrind's count.
    (callgrind itself is too slow for the suite: the script is run by hand.)"""
    import importlib.util
    import json

    for loop in ("template", "helpers"):
        proc = run(str(BENCHMARKS / "reinforce_instructions.py"), "--child", loop, "3", "0")
        assert proc.returncode == 0, proc.stderr[-2000:]
        assert json.loads(proc.stdout.strip().splitlines()[-1])["steps_after_first"] > 0
    proc = run(str(BENCHMARKS / "reinforce_instructions.py"), "--child", "ppo", "3", "0")
    assert proc.returncode == 2 and "LOOP must be one of" in proc.stderr
    for bad, words in ((["--seed", "9"], "--seed must be in 0-8"), (["--episodes", "0"], "--episodes must be >= 1")):
        proc = run(str(BENCHMARKS / "reinforce_instructions.py"), *bad)
        assert proc.returncode == 2 and words in proc.stderr

    spec = importlib.util.spec_from_file_location("reinforce_instructions", BENCHMARKS / "reinforce_instructions.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.collected("==12== Events : Ir\n==12== Collected : 5453719639\n==12==\n") == 5453719639
    with pytest.raises(RuntimeError, match="no instruction count"):
        module.collected("==12== error\n")


def test_report_processes_compares_both_ways_on_a_tiny_subset():
    proc = run(str(BENCHMARKS / "report_processes.py"), "--fast", "--rounds", "1", "--only", "02_baseline_sweep_seeds")
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "joblib" in proc.stdout and "processes" in proc.stdout
    assert "the tables (clocks left out) are the same" in proc.stdout
    assert "median of the 1 rounds' ratios" in proc.stdout
    proc = run(str(BENCHMARKS / "report_processes.py"), "--rounds", "0")
    assert proc.returncode == 2 and "--rounds and --jobs must be >= 1, got 0" in proc.stderr


def test_side_by_side_times_both_ways_and_checks_they_agree_on_a_tiny_budget():
    proc = run(str(BENCHMARKS / "side_by_side.py"), "--seeds", "2", "--rounds", "2", "--episodes", "5",
               "--test-episodes", "2", "--baselines", "none", "value")
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert proc.stdout.count("every result the same, bit for bit") == 2
    assert "(side by side first" in proc.stdout and "median of the 2 rounds' ratios" in proc.stdout
    proc = run(str(BENCHMARKS / "side_by_side.py"), "--seeds", "0")
    assert proc.returncode == 2 and "--seeds must be >= 1, got 0" in proc.stderr
