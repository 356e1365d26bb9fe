"""Env steps per second: the helpers' REINFORCE against the course template's loop.

The template collects an episode through torch: one forward pass with autograd,
one ``Normal`` and one ``log_prob`` per step, ``torch.stack`` at the end, then
one update. ``helpers.reinforce.train`` acts with a numpy copy of the policy and
computes the episode's log-probabilities in one batch. Same settings (the
template's), same seeds, same run, interleaved; the ratio is printed.

    python benchmarks/reinforce_speed.py [--episodes 200] [--seeds 0 1 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from torch.distributions import Normal

from helpers.envs import make
from helpers.policies import GaussianPolicy
from helpers.reinforce import ReinforceConfig, train
from helpers.returns import discounted_returns


def template_train(episodes: int, seed: int, gamma: float = 0.98, lr: float = 5e-3, sigma2: float = 5.0) -> int:
    """The course template's loop (per-step autograd); returns the env steps taken."""
    torch.set_num_threads(1)
    torch.manual_seed(seed)
    env = make()
    policy = GaussianPolicy(sigma2=sigma2)
    opt = torch.optim.Adam(policy.parameters(), lr=lr)
    sigma = torch.tensor(sigma2).sqrt()
    steps = 0
    obs, _ = env.reset(seed=seed)
    for ep in range(episodes):
        if ep:
            obs, _ = env.reset()
        log_probs, rewards, done = [], [], False
        while not done:
            x = torch.from_numpy(obs).float()
            dist = Normal(policy.mean_net(x), sigma)
            action = dist.sample()
            log_probs.append(dist.log_prob(action).sum())
            obs, r, terminated, truncated, _ = env.step(action.detach().numpy())
            rewards.append(r)
            done = terminated or truncated
        G = torch.from_numpy(discounted_returns(rewards, gamma)).float()
        loss = -(torch.stack(log_probs) * G).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        steps += len(rewards)
    return steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    args = parser.parse_args()
    cfg = ReinforceConfig(episodes=args.episodes, test_episodes=0)
    print(f"{'seed':>4} {'template steps/s':>17} {'helpers steps/s':>16} {'ratio':>6}")
    ratios = []
    for seed in args.seeds:
        t0 = time.perf_counter()
        n_template = template_train(args.episodes, seed)
        t_template = time.perf_counter() - t0
        t0 = time.perf_counter()
        n_helpers = train(cfg, seed)["steps"]
        t_helpers = time.perf_counter() - t0
        a, b = n_template / t_template, n_helpers / t_helpers
        ratios.append(b / a)
        print(f"{seed:>4} {a:>17,.0f} {b:>16,.0f} {b / a:>6.1f}")
    print(f"speed-up (helpers / template, env steps per second): median {np.median(ratios):.1f}x")


if __name__ == "__main__":
    main()
