"""Notebook 02's runs two ways in one process: train one run at a time, and train_many side by side.

The jobs are a slice of notebook 02's sweeps at its full budget (1000 episodes, the 100-episode test and the
stochastic test): ``--seeds`` seeds of each of ``--baselines`` (default: the four variants (a)-(d)), side by side
in groups of ``--width`` (default: the report's, ``helpers.experiments.SIDE_BY_SIDE``). Both ways first run a
short warm-up (torch imports part of itself at a first optimiser step), then each round times both ways on all
the jobs, alternating which goes first; per round the wall time of each, their ratio (one at a time / side by
side) and whether every result came out the same, bit for bit, training seconds left out. Last, the median of
the rounds' ratios. One core: the process runs alone; the load average before each round is printed, since the
machine may be shared, and the ratio in the process's CPU time beside the one in wall time (blind to the time
spent waiting for a CPU, not to a slower one).

Speed is printed, never asserted.

    python benchmarks/side_by_side.py [--seeds 8] [--rounds 2] [--episodes 1000] [--baselines none constant ...]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from dataclasses import replace

from helpers.experiments import SIDE_BY_SIDE
from helpers.reinforce import BASELINES, ReinforceConfig, train
from helpers.side_by_side import train_many

DEFAULT_BASELINES = ("none", "constant", "normalised", "value")


def same(a: dict, b: dict) -> bool:
    """Whether two results are the same but for their training seconds."""
    return {k: v for k, v in a.items() if k != "seconds"} == {k: v for k, v in b.items() if k != "seconds"}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=8, help="seeds per baseline (run seeds 0, 1, ...)")
    parser.add_argument("--rounds", type=int, default=2, help="rounds of both ways, alternating which goes first")
    parser.add_argument("--episodes", type=int, default=1000, help="training episodes per run")
    parser.add_argument("--test-episodes", type=int, default=100, help="test episodes per run (0: no test)")
    parser.add_argument("--width", type=int, default=SIDE_BY_SIDE,
                        help="runs side by side in a group (default: the report's, %(default)s)")
    parser.add_argument("--baselines", nargs="+", default=list(DEFAULT_BASELINES), choices=BASELINES)
    args = parser.parse_args(argv)
    for name in ("seeds", "rounds", "episodes", "width"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be >= 1, got {getattr(args, name)}")
    if args.test_episodes < 0:
        parser.error(f"--test-episodes must be >= 0, got {args.test_episodes}")
    if args.seeds > 100:
        parser.error(f"--seeds must be at most 100 (run seeds 0-99), got {args.seeds}")
    base = ReinforceConfig(episodes=args.episodes, test_episodes=args.test_episodes)
    jobs = [(replace(base, baseline=b), s) for b in args.baselines for s in range(args.seeds)]
    theirs = " (the report's)" if args.width == SIDE_BY_SIDE else ""
    print(f"{len(jobs)} runs ({', '.join(args.baselines)}; run seeds 0 to {args.seeds} exclusive), {args.episodes} "
          f"episodes and a {args.test_episodes}-episode test each; side by side: in groups of {args.width}{theirs}")
    warm = [(replace(config, episodes=5, test_episodes=min(config.test_episodes, 2)), seed)
            for config, seed in jobs[:2]]
    for config, seed in warm:
        train(config, seed)
    train_many(warm, width=args.width)
    ratios: list[float] = []
    cpu_ratios: list[float] = []
    for k in range(args.rounds):
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
        times: dict[str, float] = {}
        cpu: dict[str, float] = {}
        results: dict[str, list[dict]] = {}
        order = ("one at a time", "side by side") if k % 2 == 0 else ("side by side", "one at a time")
        for way in order:
            t0, c0 = time.perf_counter(), time.process_time()
            if way == "one at a time":
                out = [train(config, seed) for config, seed in jobs]
            else:
                out = [r for start in range(0, len(jobs), args.width)
                       for r in train_many(jobs[start:start + args.width], width=args.width)]
            times[way], cpu[way] = time.perf_counter() - t0, time.process_time() - c0
            results[way] = [r.to_dict() for r in out]
        identical = all(same(a, b) for a, b in zip(results["one at a time"], results["side by side"], strict=True))
        ratio = times["one at a time"] / times["side by side"]
        cpu_ratio = cpu["one at a time"] / cpu["side by side"]
        ratios.append(ratio)
        cpu_ratios.append(cpu_ratio)
        print(f"round {k + 1} ({order[0]} first, load {load:.2f}): one at a time {times['one at a time']:.1f} s, "
              f"side by side {times['side by side']:.1f} s, ratio {ratio:.2f} (in CPU time {cpu_ratio:.2f}); "
              + ("every result the same, bit for bit" if identical else "RESULTS DIFFER"), flush=True)
        if not identical:
            return 1
    print(f"median of the {len(ratios)} rounds' ratios (one at a time / side by side): {statistics.median(ratios):.2f} "
          f"in wall time, {statistics.median(cpu_ratios):.2f} in CPU time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
