"""Env steps per second: the helpers' REINFORCE against the course template's loop, and the floor.

The template collects an episode through torch: one forward pass with autograd,
one ``Normal`` and one ``log_prob`` per step, ``torch.stack`` at the end, then
one update. ``helpers.reinforce.train`` acts with a numpy copy of the policy and
computes the episode's log-probabilities in one batch.

Both loops run with the template's settings, are warmed up first (one short run
each, on a seed not timed), then timed on every seed, alternating which of the
two goes first, in one process; each seed is run ``--repeats`` times (interleaved
too) and its fastest run kept, which filters out the pauses of a shared machine.
Beside them, two floors that learn nothing: ``env.step`` alone (actions drawn
beforehand) and ``env.step`` plus the policy's numpy forward pass and Gaussian
draw (``policy.sample``, an untrained policy), each for as many steps as
``train`` took on that seed. The table gives medians over the seeds and their
spread (min-max); the floors' cost per episode is at ``train``'s mean episode
length. Speed is printed, never asserted: the machine may be shared, so the load
average is printed too, and the ratio in CPU time of the process (blind to the
time spent waiting for a CPU) beside the one in wall time.

Last, where ``train``'s time goes: ``--repeats`` more runs per seed, the fastest
kept, with each piece of its loop clocked (``clocked``: the episode's collection,
the returns, the loss, the policy's batched log-probabilities, backward, the
gradient norm, Adam, the sync of the numpy copy, the record), in microseconds per
episode, beside the floor and the unclocked total.

The two loops draw from different random streams, so their episodes (and
lengths) differ; each update costs about the same whatever the episode's
length, so steps per second also depend on how long the episodes are.

    python benchmarks/reinforce_speed.py [--episodes 200] [--seeds 0 1 2 3 4] [--warmup 20] [--repeats 3]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import time
from collections import defaultdict
from collections.abc import Callable, Iterator

import numpy as np
import torch
from torch.distributions import Normal

import helpers.reinforce as R
from helpers.envs import make
from helpers.policies import GaussianPolicy
from helpers.reinforce import ReinforceConfig, train
from helpers.returns import discounted_returns

WARMUP_SEED = 9
"""The warm-up's seed: a valid run seed (``helpers.seeds``: 0-9) that the timed seeds may not use."""


def template_train(episodes: int, seed: int, gamma: float = 0.98, lr: float = 5e-3, sigma2: float = 5.0) -> list[int]:
    """The course template's loop (per-step autograd); returns the episodes' lengths."""
    torch.set_num_threads(1)
    torch.manual_seed(seed)
    env = make()
    policy = GaussianPolicy(sigma2=sigma2)
    opt = torch.optim.Adam(policy.parameters(), lr=lr)
    sigma = torch.tensor(sigma2).sqrt()
    lengths = []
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
        lengths.append(len(rewards))
    return lengths


def helpers_train(episodes: int, seed: int) -> list[int]:
    """``helpers.reinforce.train`` with the template's settings and no test episodes; the episodes' lengths."""
    return [int(n) for n in train(ReinforceConfig(episodes=episodes, test_episodes=0), seed).lengths]


def floor_env(steps: int, seed: int) -> list[int]:
    """``env.step`` alone for ``steps`` steps (Gaussian actions drawn beforehand, sigma^2 = 5); episode lengths."""
    env = make()
    actions = np.sqrt(5.0) * np.random.default_rng(seed).standard_normal((steps, 1))
    env.reset(seed=seed)
    lengths, n = [], 0
    for i in range(steps):
        _, _, terminated, truncated, _ = env.step(actions[i])
        n += 1
        if terminated or truncated:
            lengths.append(n)
            n = 0
            env.reset()
    return lengths + ([n] if n else [])


def floor_env_forward(steps: int, seed: int) -> list[int]:
    """``env.step`` plus ``policy.sample`` (numpy forward pass and draw, no learning) for ``steps`` steps."""
    torch.manual_seed(seed)
    env = make()
    policy = GaussianPolicy(sigma2=5.0)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    lengths, n = [], 0
    for _ in range(steps):
        _, action = policy.sample(obs, rng)
        obs, _, terminated, truncated, _ = env.step(action)
        n += 1
        if terminated or truncated:
            lengths.append(n)
            n = 0
            obs, _ = env.reset()
    return lengths + ([n] if n else [])


PIECES = ("collect_episode", "discounted_returns", "value_step", "reinforce_loss", "grad_norm", "record_episode")
"""The functions of ``helpers.reinforce`` that ``train``'s loop calls by name, clocked by ``clocked``."""
POLICY_METHODS = ("log_prob", "diagnostics", "sync")
"""The policy's methods ``train`` calls once per episode (``sample``, once per step, runs inside collect_episode)."""


class Clock:
    """Wraps functions so that each call adds its wall time to ``totals[name]``, exclusive of the time of the
    wrapped calls it makes itself (a piece that calls another is charged only its own lines)."""

    def __init__(self, totals: dict[str, float], timer: Callable[[], float] = time.perf_counter) -> None:
        self.totals, self.timer = totals, timer
        self.children = [0.0]  # per running wrapped call, the time of the wrapped calls inside it

    def __call__(self, name: str, fn: Callable) -> Callable:
        def clocked_fn(*args, **kwargs):
            self.children.append(0.0)
            t0 = self.timer()
            try:
                return fn(*args, **kwargs)
            finally:
                dt = self.timer() - t0
                self.totals[name] += dt - self.children.pop()
                self.children[-1] += dt
        return clocked_fn


@contextlib.contextmanager
def clocked(totals: dict[str, float]) -> Iterator[None]:
    """Within the block, ``train``'s pieces add their wall time to ``totals[name]`` (``Clock``): the functions of
    ``PIECES``, the policy's ``POLICY_METHODS``, ``Adam.zero_grad`` and ``Adam.step``, and ``Tensor.backward``.
    Everything is put back on leaving, whatever happens inside.

    One clocked call costs two ``perf_counter`` reads (a fraction of a microsecond) and none is inside the
    per-step loop, so a clocked run should cost about what an unclocked one does: the breakdown prints both."""
    clock = Clock(totals)

    adam = torch.optim.Adam
    adam_methods = {"zero_grad": adam.zero_grad, "step": adam.step}
    make_policy = R.make_policy

    def make_clocked_policy(*args, **kwargs):
        policy = make_policy(*args, **kwargs)
        for name in POLICY_METHODS:
            setattr(policy, name, clock(f"policy.{name}", getattr(policy, name)))
        return policy

    saved = {name: getattr(R, name) for name in (*PIECES, "make_policy")}
    backward = torch.Tensor.backward
    try:
        for name in PIECES:
            setattr(R, name, clock(name, saved[name]))
        R.make_policy = make_clocked_policy
        for name, fn in adam_methods.items():
            setattr(adam, name, clock(f"Adam.{name}", fn))
        torch.Tensor.backward = clock("backward", backward)
        yield
    finally:
        for name, fn in saved.items():
            setattr(R, name, fn)
        for name, fn in adam_methods.items():
            setattr(adam, name, fn)
        torch.Tensor.backward = backward


def where_the_time_goes(episodes: int, seed: int) -> dict[str, float]:
    """One clocked ``train`` (the template's settings): microseconds per episode of each piece, of the loop's own
    lines (the rest: reset, the tensors of the batch, the bookkeeping) and in all, and the mean episode length."""
    totals: dict[str, float] = defaultdict(float)
    with clocked(totals):
        result = train(ReinforceConfig(episodes=episodes, test_episodes=0), seed)
    n = len(result.lengths)
    out = {name: 1e6 * totals[name] / n for name in totals}
    out["rest"] = 1e6 * result.seconds / n - sum(out.values())
    out["total"], out["mean_length"] = 1e6 * result.seconds / n, result.steps / n
    return out


def print_breakdown(profiles: list[dict[str, float]], floor_us_per_step: float, repeats: int,
                    unclocked_us: float) -> None:
    """The median over seeds of each piece's microseconds per episode, largest first."""
    names = sorted({k for p in profiles for k in p} - {"total", "mean_length", "rest"},
                   key=lambda k: -np.median([p.get(k, 0.0) for p in profiles]))
    T = float(np.median([p["mean_length"] for p in profiles]))
    total = float(np.median([p["total"] for p in profiles]))
    print(f"\nwhere train's time goes: microseconds per episode (median over {len(profiles)} seeds, the fastest of "
          f"{repeats} clocked runs each, each piece without the clocked pieces it calls; mean T {T:.1f})")
    for name in [*names, "rest"]:
        us = float(np.median([p.get(name, 0.0) for p in profiles]))
        label = {"rest": "train's own lines (reset, tensors, ...)"}.get(name, name)
        extra = ""
        if name == "collect_episode":
            extra = (f"  {us / T:.1f} us/step; floor env.step + policy.sample {floor_us_per_step:.1f} us/step, "
                     f"{floor_us_per_step * T:.0f} us/episode")
        print(f"  {label:40} {us:8.1f}  {100 * us / total:4.1f} %{extra}")
    print(f"  {'total':40} {total:8.1f}  (unclocked, the table above: {unclocked_us:.1f})")


def timed(fn, *args) -> dict[str, float]:
    """Wall time (what the tables show) and CPU time of the process (blind to waiting for a CPU) of one run."""
    c0, t0 = time.process_time(), time.perf_counter()
    lengths = fn(*args)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    steps = sum(lengths)
    return {"seconds": seconds, "cpu_seconds": cpu, "steps": steps, "episodes": len(lengths),
            "steps_per_s": steps / seconds, "us_per_step": 1e6 * seconds / steps, "cpu_us_per_step": 1e6 * cpu / steps,
            "ms_per_episode": 1e3 * seconds / len(lengths), "mean_length": steps / len(lengths)}


def spread(values: list[float], fmt: str) -> str:
    return f"{np.median(values):{fmt}} [{min(values):{fmt}}-{max(values):{fmt}}]"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--warmup", type=int, default=20, help="episodes of each loop before timing")
    parser.add_argument("--repeats", type=int, default=3, help="runs per seed and loop; the fastest is kept")
    args = parser.parse_args()
    if WARMUP_SEED in args.seeds or not all(0 <= s < WARMUP_SEED for s in args.seeds):
        parser.error(f"--seeds must be in 0-8 (run seeds are 0-9, and {WARMUP_SEED} warms up), got {args.seeds}")
    if len(args.seeds) < 5:
        print(f"note: {len(args.seeds)} seeds; the medians are meant over at least 5")

    load = os.getloadavg()
    print(f"{args.episodes} episodes per run, seeds {args.seeds}, warm-up {args.warmup} episodes each, "
          f"best of {args.repeats} runs per seed; "
          f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} CPUs")
    template_train(args.warmup, WARMUP_SEED)
    helpers_train(args.warmup, WARMUP_SEED)
    floor_env(1000, WARMUP_SEED)
    floor_env_forward(1000, WARMUP_SEED)

    runs: dict[str, list[dict[str, float]]] = {"template": [], "helpers": [], "env": [], "env_forward": []}
    cpu_best: dict[str, list[float]] = {name: [] for name in runs}  # per seed, the least CPU time per step
    print(f"\n{'seed':>4} {'template steps/s':>17} {'helpers steps/s':>16} {'ratio':>6} "
          f"{'floor: env':>11} {'env + forward':>14}")
    for i, seed in enumerate(args.seeds):
        tries: dict[str, list[dict[str, float]]] = {name: [] for name in runs}
        for k in range(args.repeats):
            order = [("template", template_train), ("helpers", helpers_train)]
            for name, fn in order if (i + k) % 2 == 0 else order[::-1]:
                tries[name].append(timed(fn, args.episodes, seed))
            floors = [("env", floor_env), ("env_forward", floor_env_forward)]
            for name, fn in floors if (i + k) % 2 == 0 else floors[::-1]:
                tries[name].append(timed(fn, tries["helpers"][0]["steps"], seed))
        for name, rs in tries.items():
            runs[name].append(min(rs, key=lambda r: r["seconds"]))
            cpu_best[name].append(min(r["cpu_us_per_step"] for r in rs))
        a, b = runs["template"][-1]["steps_per_s"], runs["helpers"][-1]["steps_per_s"]
        print(f"{seed:>4} {a:>17,.0f} {b:>16,.0f} {b / a:>6.1f} "
              f"{runs['env'][-1]['steps_per_s']:>11,.0f} {runs['env_forward'][-1]['steps_per_s']:>14,.0f}")

    mean_length = float(np.median([r["mean_length"] for r in runs["helpers"]]))
    labels = {"template": "template loop (torch per step)", "helpers": "helpers.reinforce.train",
              "env": "floor: env.step alone", "env_forward": "floor: env.step + policy.sample"}
    print(f"\nmedian [min-max] over {len(args.seeds)} seeds")
    print(f"{'':32} {'steps/s':>24} {'us/step':>20} {'ms/episode':>20} {'mean T':>7}")
    for name, rs in runs.items():
        us = [r["us_per_step"] for r in rs]
        if name in ("env", "env_forward"):  # per episode at train's episode lengths
            ms = [r["us_per_step"] * h["mean_length"] / 1e3 for r, h in zip(rs, runs["helpers"], strict=True)]
            t = f"{mean_length:>7.1f}*"
        else:
            ms = [r["ms_per_episode"] for r in rs]
            t = f"{np.median([r['mean_length'] for r in rs]):>7.1f}"
        print(f"{labels[name]:32} {spread([r['steps_per_s'] for r in rs], ',.0f'):>24} {spread(us, '.1f'):>20} "
              f"{spread(ms, '.2f'):>20} {t}")
    print("* the floors' cost per episode is taken at train's mean episode length on the same seed")

    ratios = [h["steps_per_s"] / t["steps_per_s"] for h, t in zip(runs["helpers"], runs["template"], strict=True)]
    med = {name: float(np.median([r["us_per_step"] for r in rs])) for name, rs in runs.items()}
    print(f"\nspeed-up (helpers / template, env steps per second): median {np.median(ratios):.1f}x "
          f"[{min(ratios):.1f}-{max(ratios):.1f}] over seeds; ratio of the medians "
          f"{med['template'] / med['helpers']:.1f}x")
    print(f"train's distance from the floor: {med['helpers']:.1f} us/step against {med['env_forward']:.1f} "
          f"(env.step + policy.sample) and {med['env']:.1f} (env.step alone): "
          f"{med['helpers'] / med['env_forward']:.1f}x and {med['helpers'] / med['env']:.1f}x the floor; the "
          f"{med['helpers'] - med['env_forward']:.1f} us/step beyond it is bookkeeping and the update, "
          f"{(med['helpers'] - med['env_forward']) * mean_length / 1e3:.2f} ms per episode of {mean_length:.0f} steps")
    cpu = {name: float(np.median(v)) for name, v in cpu_best.items()}
    print(f"in CPU time (us/step, median of the seeds' best): template {cpu['template']:.1f}, helpers "
          f"{cpu['helpers']:.1f}, ratio {cpu['template'] / cpu['helpers']:.1f}x; floor {cpu['env_forward']:.1f} "
          f"(env.step + policy.sample), {cpu['env']:.1f} (env.step alone)")
    profiles = [min((where_the_time_goes(args.episodes, seed) for _ in range(args.repeats)), key=lambda p: p["total"])
                for seed in args.seeds]
    unclocked = float(np.median([r["ms_per_episode"] for r in runs["helpers"]])) * 1e3
    print_breakdown(profiles, med["env_forward"], args.repeats, unclocked)
    load = os.getloadavg()
    print(f"load average at the end {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


if __name__ == "__main__":
    main()
