"""Env steps and training seconds until PPO and SAC solve ContinuousCartPole-v0.

For each algorithm (PPO, SAC) and settings (SB3's defaults, our tuned ones, see
``helpers.sb3.SETTINGS``), over ``--seeds`` seeds: train with
``helpers.sb3.train(..., stop_on_target=True)``, evaluating the deterministic policy
every ``--eval-every-*`` env steps on ``--eval-episodes`` episodes, and stop at the
first evaluation with mean return >= ``--target`` (475), or at the budget. Seconds
are wall-clock training seconds on one torch thread, evaluation excluded; on a
shared machine they are pessimistic (the load average is printed before and after).
The resolution of "steps to solve" is the evaluation interval. Run:

    python benchmarks/time_to_solve.py [--seeds 3] [--ppo-steps 100000] [--sac-steps 30000]
        [--sac-max-seconds 300] [--json results.json]

Runs are sequential (``--jobs 1``) so that they do not compete for the cores they
are timed on; ``--jobs 2`` halves the waiting but times runs that share the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any

import numpy as np
from joblib import Parallel, delayed

from helpers.results import TrainResult
from helpers.sb3 import summary, train


def one_run(algo: str, settings: str, seed: int, args: argparse.Namespace) -> dict[str, Any]:
    """One seeded training, stopped at the target; returned as plain data."""
    run = train(
        algo,  # type: ignore[arg-type]
        settings,  # type: ignore[arg-type]
        seed=seed,
        total_timesteps=args.ppo_steps if algo == "ppo" else args.sac_steps,
        eval_every=args.eval_every_ppo if algo == "ppo" else args.eval_every_sac,
        n_eval_episodes=args.eval_episodes,
        target=args.target,
        stop_on_target=True,
        max_seconds=args.ppo_max_seconds if algo == "ppo" else args.sac_max_seconds,
        n_test_episodes=args.test_episodes,
    )
    print(f"  {summary(run)}", flush=True)
    return run.to_dict()


def spread(values: list[float], fmt: str) -> str:
    """``mean +- std [min, max]`` of the values, or ``-`` when there are none."""
    if not values:
        return "-"
    a = np.asarray(values, dtype=float)
    return f"{a.mean():{fmt}} +- {a.std():{fmt}} [{a.min():{fmt}}, {a.max():{fmt}}]"


def table(runs: list[TrainResult]) -> str:
    """One row per (algo, settings): seeds solved, steps and seconds to solve, speed, test reward."""
    n_test = max(len(r.test_returns) for r in runs)
    header = (
        f"{'algo':<5}{'settings':<9}{'solved':>7}  {'env steps to solve (mean +- std [min, max])':<44}"
        f"{'train seconds to solve':<32}{'steps/s':>8}  {f'test reward ({n_test} ep.)':<22}"
    )
    lines = [header, "-" * len(header)]
    groups: dict[tuple[str, str], list[TrainResult]] = {}
    for r in runs:
        groups.setdefault((r.extras["algo"], r.extras["settings"]), []).append(r)
    for (algo, settings), rs in groups.items():
        solved = [r for r in rs if r.solved_step is not None]
        steps = spread([float(r.solved_step) for r in solved], ",.0f")  # type: ignore[arg-type]
        secs = spread([float(r.solved_seconds) for r in solved], ".1f")  # type: ignore[arg-type]
        speed = np.mean([r.steps / r.seconds for r in rs])
        tests = [r.test_return for r in rs if r.test_returns]
        test = f"{np.mean(tests):.1f} +- {np.std(tests):.1f}" if tests else "-"
        name = f"{algo.upper():<5}{settings:<9}{len(solved):>3}/{len(rs):<3}"
        lines.append(f"{name}  {steps:<44}{secs:<32}{speed:>8.0f}  {test}")
        unsolved = [r for r in rs if r.solved_step is None]
        if unsolved:
            best = ", ".join(
                f"seed {r.extras['seed']}: best {max(r.evaluations.mean):.0f} in {r.steps:,} steps / "
                f"{r.seconds:.0f} s (stopped by {r.extras['stop_reason']})"
                for r in unsolved
            )
            lines.append(f"{'':<14}not solved: {best}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0 .. N-1 (default 3)")
    parser.add_argument("--algos", nargs="+", default=["ppo", "sac"], choices=["ppo", "sac"])
    parser.add_argument("--settings", nargs="+", default=["default", "tuned"], choices=["default", "tuned"])
    parser.add_argument("--ppo-steps", type=int, default=100_000, help="PPO budget in env steps")
    parser.add_argument("--sac-steps", type=int, default=30_000, help="SAC budget in env steps")
    parser.add_argument("--ppo-max-seconds", type=float, default=None, help="PPO training-time cap per run")
    parser.add_argument("--sac-max-seconds", type=float, default=300.0, help="SAC training-time cap per run")
    parser.add_argument("--eval-every-ppo", type=int, default=2048, help="env steps between PPO evaluations")
    parser.add_argument("--eval-every-sac", type=int, default=1000, help="env steps between SAC evaluations")
    parser.add_argument("--eval-episodes", type=int, default=10, help="deterministic episodes per evaluation")
    parser.add_argument("--test-episodes", type=int, default=100, help="final test episodes (0 to skip)")
    parser.add_argument("--target", type=float, default=475.0, help="mean return that counts as solved")
    parser.add_argument("--jobs", type=int, default=1, help="runs in parallel (joblib); 1 for clean timings")
    parser.add_argument("--json", default=None, help="write every run (TrainResult.to_dict) to this file")
    args = parser.parse_args()
    if args.seeds < 1 or args.jobs < 1:
        parser.error("--seeds and --jobs must be at least 1")
    if args.seeds > 10:
        parser.error(f"--seeds is at most 10 (run seeds are 0-9, helpers.seeds), got {args.seeds}")

    print(f"cores: {os.cpu_count()}, load average before: {os.getloadavg()[0]:.2f}", flush=True)
    # seed-major order, so that a change of machine load hits every configuration alike
    jobs = [(a, s, seed) for seed in range(args.seeds) for a in args.algos for s in args.settings]
    start = time.perf_counter()
    dicts = Parallel(n_jobs=args.jobs)(delayed(one_run)(a, s, seed, args) for a, s, seed in jobs)
    runs = [TrainResult.from_dict(d) for d in dicts]
    wall = time.perf_counter() - start
    print(f"\nload average after: {os.getloadavg()[0]:.2f}; {len(runs)} runs in {wall:.0f} s of wall time\n")
    order = {(a, s): i for i, (a, s) in enumerate((a, s) for a in args.algos for s in args.settings)}
    print(table(sorted(runs, key=lambda r: order[(r.extras["algo"], r.extras["settings"])])))
    if args.json:
        with open(args.json, "w") as f:
            json.dump([r.to_dict() for r in runs], f)


if __name__ == "__main__":
    main()
