"""Steps per second of ContinuousCartPole-v0 against Gymnasium's CartPole-v1.

Both are made with ``gymnasium.make`` (same wrappers), stepped with
pre-drawn random actions, interleaved in rounds so machine noise hits both
alike; the best round of each is reported. Run:

    python benchmarks/env_speed.py [--steps 50000] [--rounds 5]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import helpers  # noqa: F401  (registers ContinuousCartPole-v0)


def steps_per_second(env: gym.Env, actions: list, seed: int = 0) -> float:
    """Time ``len(actions)`` steps, resetting on termination or truncation."""
    env.reset(seed=seed)
    step, reset = env.step, env.reset
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            reset()
    return len(actions) / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    ours_actions = [np.array([a], dtype=np.float32) for a in rng.uniform(-1, 1, args.steps)]
    v1_actions = [int(a) for a in rng.integers(0, 2, args.steps)]
    ours, v1 = gym.make("ContinuousCartPole-v0"), gym.make("CartPole-v1")
    best_ours = best_v1 = 0.0
    for _ in range(args.rounds):
        best_ours = max(best_ours, steps_per_second(ours, ours_actions))
        best_v1 = max(best_v1, steps_per_second(v1, v1_actions))
    print(f"{'env':<24}{'steps/s':>12}{'us/step':>10}")
    print(f"{'ContinuousCartPole-v0':<24}{best_ours:>12,.0f}{1e6 / best_ours:>10.2f}")
    print(f"{'CartPole-v1':<24}{best_v1:>12,.0f}{1e6 / best_v1:>10.2f}")
    print(f"ratio of step times (ours / CartPole-v1): {best_v1 / best_ours:.3f}")


if __name__ == "__main__":
    main()
