"""Wall time of the course's test (100 deterministic episodes) on one env against several copies at once.

``helpers.sb3`` evaluates PPO and SAC with SB3's ``evaluate_policy`` on ``EVAL_ENVS``
(10) copies of ``ContinuousCartPole-v0``, so that the policy is asked for all the
copies' actions in one forward pass. This script trains one PPO and one SAC model
(tuned settings, short budgets, so that episodes are long as in the studies), then
times the same test on 1 copy and on 10, alternating, in one run, and prints the
seconds, the microseconds per evaluated env step, the ratio, and the mean returns
(the start states differ, the policy does not). Run:

    python benchmarks/eval_speed.py [--episodes 100] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import torch
from stable_baselines3.common.evaluation import evaluate_policy

from helpers import seeds
from helpers.sb3 import EVAL_ENVS, SETTINGS, make_eval_env, make_model

BUDGETS = {"ppo": 20_000, "sac": 5_000}
"""Training steps before timing: enough for long episodes (PPO about 500 steps, SAC about 430)."""


def timed_test(model, n_envs: int, episodes: int, seed: int) -> tuple[float, int, float]:
    """Seconds, env steps evaluated and mean return of ``episodes`` deterministic episodes on ``n_envs`` copies.

    The copies start from the test stream of run seed ``seed`` (``helpers.seeds.test(seed, i)``).
    """
    env = make_eval_env(seed, n_envs, "test")  # the envs helpers.sb3.train tests on
    start = time.perf_counter()
    returns, lengths = evaluate_policy(
        model, env, n_eval_episodes=episodes, deterministic=True, return_episode_rewards=True
    )
    seconds = time.perf_counter() - start
    env.close()
    return seconds, int(np.sum(lengths)), float(np.mean(returns))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100, help="test episodes (default 100, the course's)")
    parser.add_argument("--repeats", type=int, default=3, help="alternating repeats of each timing")
    args = parser.parse_args()
    if args.episodes < 1 or not 1 <= args.repeats <= seeds.SEEDS:
        parser.error(f"--episodes must be at least 1 and --repeats from 1 to {seeds.SEEDS} (one run seed each)")
    torch.set_num_threads(1)
    print(f"cores: {os.cpu_count()}, load average before: {os.getloadavg()[0]:.2f}", flush=True)
    header = f"{'algo':<5}{'copies':>7}{'seconds':>10}{'us/step':>10}{'mean return':>13}{'speed-up':>10}"
    rows = [header, "-" * len(header)]
    for algo, steps in BUDGETS.items():
        model = make_model(algo, SETTINGS[algo]["tuned"], seed=0)
        model.learn(steps)
        times: dict[int, list[tuple[float, int, float]]] = {1: [], EVAL_ENVS: []}
        for r in range(args.repeats):
            for n in times:  # alternate, so a change of machine load hits both alike
                times[n].append(timed_test(model, n, args.episodes, seed=r))
        per_step = {n: float(np.median([s / k for s, k, _ in t])) for n, t in times.items()}
        for n, t in times.items():
            rows.append(
                f"{algo.upper():<5}{n:>7}{np.median([s for s, _, _ in t]):>10.2f}{per_step[n] * 1e6:>10.1f}"
                f"{np.mean([m for _, _, m in t]):>13.1f}{per_step[1] / per_step[n]:>9.1f}x"
            )
    print(f"load average after: {os.getloadavg()[0]:.2f}; medians over {args.repeats} repeats\n")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
