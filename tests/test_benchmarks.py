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


def _reinforce_speed():
    import importlib.util

    spec = importlib.util.spec_from_file_location("reinforce_speed", BENCHMARKS / "reinforce_speed.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_reinforce_speed_breakdown_clocks_train_and_puts_everything_back():
    """The clocked run changes nothing of train's numbers, times each piece once per episode, and restores
    helpers.reinforce and Tensor.backward on leaving, even after an error inside."""
    import torch

    import helpers.reinforce as R
    from helpers.reinforce import ReinforceConfig, train

    bench = _reinforce_speed()
    before = {name: getattr(R, name) for name in (*bench.PIECES, "Adam", "make_policy")}
    backward = torch.Tensor.backward
    cfg = ReinforceConfig(episodes=4, test_episodes=0)
    plain = train(cfg, 1)
    totals = bench.defaultdict(float)
    with bench.clocked(totals):
        clocked = train(cfg, 1)
    assert clocked.returns == plain.returns and clocked.extras["grad_norms"] == plain.extras["grad_norms"]
    expected = {"collect_episode", "discounted_returns", "reinforce_loss", "grad_norm", "record_episode",
                "Adam.zero_grad", "Adam.step", "backward", "policy.log_prob", "policy.sync",
                "policy.diagnostics", "policy.importance_weights"}
    assert set(totals) == expected and all(v > 0 for v in totals.values())
    with pytest.raises(RuntimeError, match="inside"), bench.clocked(bench.defaultdict(float)):
        raise RuntimeError("inside")
    assert {name: getattr(R, name) for name in before} == before and torch.Tensor.backward is backward
    profile = bench.where_the_time_goes(4, 1)
    assert profile["total"] == pytest.approx(sum(v for k, v in profile.items() if k not in ("total", "mean_length")))
    assert profile["rest"] > 0


def test_reinforce_speed_clock_charges_a_piece_only_its_own_time():
    """With a timer that advances 1 per read: an outer call that makes one inner call (and an error inside
    another) is charged its own ticks, the inner its own; nothing is counted twice."""
    bench = _reinforce_speed()
    ticks = iter(range(100))
    totals = bench.defaultdict(float)
    clock = bench.Clock(totals, timer=lambda: float(next(ticks)))
    inner = clock("inner", lambda: None)  # reads 2 ticks apart: 1
    outer = clock("outer", lambda: inner())  # 3 ticks from its first read to its last: 3 - 1 of its own
    outer()
    assert dict(totals) == {"inner": 1.0, "outer": 2.0}

    def fails():
        raise ValueError("inside")

    with pytest.raises(ValueError, match="inside"):
        clock("fails", fails)()
    assert totals["fails"] == 1.0 and clock.children == [4.0]  # the stack is back to the top level
    with bench.clocked(totals):  # value_step calls backward and Adam: all three are charged
        from helpers.reinforce import ReinforceConfig, train
        train(ReinforceConfig(baseline="value", episodes=3, test_episodes=0), 0)
    assert totals["value_step"] > 0 and totals["backward"] > 0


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
