"""Instructions per env step: the helpers' REINFORCE against the course template's loop, counted by valgrind.

``reinforce_speed.py`` times the two loops, and its ratio follows the state of
the machine (how fast torch's calls and numpy's run right now). This script
counts the instructions each loop executes instead, with valgrind's callgrind,
which does not depend on the load or on the machine's speed: the same code, seed
and episodes give the same count per step to within about 0.2 % (Python's hash
seed and memory layout vary from run to run). It is the work
ratio, not the time ratio: an instruction of torch's dispatcher and one of the
env's Python do not take the same time.

Each loop runs in its own process under callgrind twice, for 1 episode and for
1 + ``--episodes`` episodes, from the same seed; the difference is the cost of
episodes 2 to 1 + ``--episodes`` without the imports and the set-up. Four
processes, two at a time; each takes a few minutes (callgrind runs Python about
50 times slower).

    python benchmarks/reinforce_instructions.py [--episodes 200] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve()
LOOPS = ("template", "helpers")
COLLECTED = re.compile(r"^==\d+== Collected : (\d+)$", re.MULTILINE)


def child(loop: str, episodes: int, seed: int) -> None:
    """Run one loop for ``episodes`` episodes; print the env steps of episodes 2 on, as JSON."""
    sys.path.insert(0, str(HERE.parent))
    from reinforce_speed import helpers_train, template_train  # both imported by both loops: the same set-up

    lengths = (template_train if loop == "template" else helpers_train)(episodes, seed)
    print(json.dumps({"steps_after_first": int(sum(lengths[1:]))}))


def collected(stderr: str) -> int:
    """The instruction count callgrind printed (``==pid== Collected : N``)."""
    found = COLLECTED.findall(stderr)
    if not found:
        raise RuntimeError(f"callgrind printed no instruction count; its last output was:\n{stderr[-1500:]}")
    return int(found[-1])


def counted(loop: str, episodes: int, seed: int, out_dir: str) -> tuple[int, int]:
    """(instructions, env steps after the first episode) of one loop under callgrind."""
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out_dir}/{loop}.{episodes}.out",
           sys.executable, str(HERE), "--child", loop, str(episodes), str(seed)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"{loop} under callgrind failed:\n{proc.stderr[-1500:]}")
    return collected(proc.stderr), json.loads(proc.stdout.strip().splitlines()[-1])["steps_after_first"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200, help="episodes counted (after the first)")
    parser.add_argument("--seed", type=int, default=0, help="run seed, 0-8 (reinforce_speed.py's timed seeds)")
    parser.add_argument("--child", nargs=3, metavar=("LOOP", "EPISODES", "SEED"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        loop, episodes, seed = args.child
        if loop not in LOOPS:
            parser.error(f"LOOP must be one of {LOOPS}, got {loop!r}")
        child(loop, int(episodes), int(seed))
        return
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if not 0 <= args.seed <= 8:
        parser.error(f"--seed must be in 0-8, got {args.seed}")
    if shutil.which("valgrind") is None:
        sys.exit("valgrind is not installed (Debian: apt-get install valgrind); nothing was counted")

    jobs = [(loop, n) for loop in LOOPS for n in (1, 1 + args.episodes)]
    print(f"callgrind: {', '.join(f'{loop} x {n} episodes' for loop, n in jobs)}; seed {args.seed}; "
          "two at a time, a few minutes each")
    with tempfile.TemporaryDirectory() as out_dir, ThreadPoolExecutor(max_workers=2) as pool:
        futures = {job: pool.submit(counted, *job, args.seed, out_dir) for job in jobs}
        results = {job: f.result() for job, f in futures.items()}

    per_step = {}
    print(f"\n{'loop':9} {'instructions, 1 episode':>24} {f'1 + {args.episodes} episodes':>20} "
          f"{'env steps counted':>18} {'per env step':>13} {'per episode':>12}")
    for loop in LOOPS:
        (base, _), (total, steps) = results[(loop, 1)], results[(loop, 1 + args.episodes)]
        per_step[loop] = (total - base) / steps
        print(f"{loop:9} {base:>24,} {total:>20,} {steps:>18,} {per_step[loop]:>13,.0f} "
              f"{(total - base) / args.episodes:>12,.0f}")
    print(f"\nwork ratio (template / helpers, instructions per env step): "
          f"{per_step['template'] / per_step['helpers']:.1f}x")
    print("the two loops draw from different random streams, so their episodes (and lengths) differ; each "
          "update costs about the same whatever the episode's length, so the ratio per step depends on them too")


if __name__ == "__main__":
    main()
