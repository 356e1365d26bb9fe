"""The numbers of the solved notebooks' prose and README.md that are not values of the committed tables.

Read by ``tests/test_prose_numbers.py``. Every entry names the words around its numbers (a passage of the prose
as it reads with maths and code left out, whitespace free), so a new number elsewhere cannot hide behind an old
value; an entry that matches nothing fails the test.

* ``REFERENCES``: patterns of structure (numbered lists, headings, references to notebooks, sections, equations,
  citations), for every source.
* ``GIVEN[source]``: (reason, [passages]): numbers that are no result of the committed run.
* ``DERIVED[source]``: (passage, expression): a result computed from the tables (``table(name, row, column)``)
  or from ``helpers.theory``'s closed forms; the number in the passage must equal the expression, as rounded.
* ``UNTIED[source]``: (what the tables lack, [passages]): results of the full run that no committed table holds;
  each needs a new table column or row, so a full run of ``python -m helpers.report``.
* ``QUOTED_PLATFORM``: the platform of the run the prose quotes (tables of another platform are not tied).
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

REFERENCES = [
    (r"^\s*\d{1,2}\.(?=\s)", "a numbered list's marker"),
    (r"^#+\s+\d+(?:\.\d+)*\.?(?=\s)", "a heading's section number"),
    (r"\b[Nn]otebooks?\s+\d\d(?:(?:,|\s+and|\s+or|-)\s*\d\d)*", "a reference to a notebook"),
    (r"\b[Ss]ections?\s+\d+(?:\.\d+)?(?:(?:,|\s+and|\s+or)\s+\d+(?:\.\d+)?)*", "a reference to a section"),
    (r"\beqs?\.\s*\(?\d+[a-z]?(?:\.\d+)?\)?(?:(?:,|\s+and|\s+or)\s+\d+(?:\.\d+)?)*", "a reference to an equation"),
    (r"\([1-9](?:\.\d)?[a-z]?\)", "an equation's or an item's label"),
    (r"§\d+(?:\.\d+)?", "a section of Sutton & Barto"),
    (r"[A-Z][\w.]*(?:\s+et\s+al\.)?,?\s+\(?(?:19|20)\d\d\b", "a citation's year"),
    (r"\b(?:[Ee]xercises?|Task|Figures?)\s+\d+(?:-\d+)?", "an exercise, task or figure of the course"),
]

README = "README"
COURSE = "the course's settings (COURSE_FACTS: the homework, its env and its template)"
BUDGET = "a budget or a protocol of the runs (helpers/config.py, helpers/studies), not a result"
ILLUSTRATION = "a number of an example or a definition in the text, not a measurement"
ENV = "a constant of the environment (helpers/envs.py; the course's cart-pole)"
RUBRIC = "the points of a written answer and of each part of its rubric (the answer cell's nbgrader points)"
PRINTED = "printed by a cell of this notebook in every mode (a deterministic computation, not a training run)"

GIVEN: dict[str, list[tuple[str, list[str]]]] = {
    "00": [
        (ENV, ["(4.8 m and 24°)", "reward** of 1", "at most 500.", "reaching 500 steps", "| 9.8 m/s² |",
               "| 1.0 kg |", "| 0.1 kg |", "| 0.5 m, **half**", "| 0.02 s |", "(50 steps = 1 s)", "cut at 500 steps",
               "The reward is 1 per step", "A reward of +1 per step", "maximum return of 500",
               "50 steps are one second", "and a reward of +1 per step"]),
        ("the index of an observation's component, and the origin of x", ["| 0 |", "| 1 |", "| 2 |", "| 3 |",
                                                                           "0 at the track's centre"]),
        ("the course's bound of 1 N, and 10 N for contrast (the env's force_bound)",
         ["±1 N", "±10 N", "(seed 0, ±1 N)"]),
        (RUBRIC, ["**Rubric** (2 points)", "1 point:"]),
        (ILLUSTRATION, ["asks for 3 N gets 1 N", "much more than 1 N", "(5.7°)", "From a tilt of 0.1 rad"]),
        (PRINTED + " (section 3's returns, the replay of section 2, section 4's episodes from a tilt: "
                   "tests/test_prose_numbers.py checks these)",
         ["for the full 500 steps on every seed", "within 50 steps or so", "reproduced a 500-step episode",
          "never asks for more than 3 N", "requests up to 10 N", "falls after 45 steps", "survives all 500"]),
    ],
    "01": [
        ("a confidence level (95 % intervals), a setting of the estimators", ["95 % confidence interval",
                                                                             "about 95 % of the time",
                                                                             "a 95 % interval", "about 95 % of them",
                                                                             "short of 95 %", "the 95 % intervals",
                                                                             "close to 95 % of the time",
                                                                             "about 95 % of the batches"]),
        (BUDGET, ["batches of 1,000 samples", "batches of 1,000.", "(1,000,000 samples,"]),
        (ILLUSTRATION, ["every reward about 20", "a 0-d tensor", "CartPole's 500 steps"]),
        ("closed form: with gamma = 0.98 the second step's weight is 1/0.98 = 1.02", ["only 2 % too much"]),
        ("closed form of the two-step problem, printed by section 6's table (its target column) in every mode",
         ["(2.5 instead of 4 in the table)"]),
        (RUBRIC, ["**Rubric** (2 points)", "**Rubric** (3 points)", "1 point:"]),
    ],
    "02": [
        ("the definition of Holm's adjusted p-values and of the level they are read at",
         ["(capped at 1, and never", "adjusted p is below 0.05"]),
        (COURSE, ["(1000 training episodes, then 100 deterministic test episodes)", "a 4-64-1 ReLU network",
                  "1000 episodes, and a test on 100 episodes", "course's 1000 episodes", "the 100-episode running",
                  "the course's test of 100 deterministic episodes", "After 1000 episodes", "at most ±1 N",
                  "× 1000 training episodes", "Each variant, every seed: 1000 training episodes", "±1 std band"]),
        (COURSE + "; the protocols of the students' reports (COURSE_FACTS: what students reported)",
         ["(1000 training episodes, the last policy tested on 100 episodes: the course report and the 2024 report's "
          "1000-episode runs)", "10k training episodes", "best checkpoint over 10k episodes"]),
        (BUDGET, ["× 1000 episodes per variant (the learning-rate sweep and the sweep over ⟨m⟩ of section 6 use the "
                  "first 5 of them, and section 6.4 judges the sweep's pick on 10 fresh seeds), the fast mode 2 seeds",
                  "seeds 0-2 in the full mode (3 of", "40 episodes on 2 seeds", "(in the full mode: seeds 0-14 and",
                  "from seed 0 to seed 29", "half of the seeds (0-14 and 15-29)",
                  "on the first 5 seeds of the main runs",
                  "to ⟨m⟩ on the first 5 seeds", "on its 5 seeds)", "(5 seeds, section 6.4)",
                  "with 5 seeds too few to rank them", "5 seeds each)", "By the pilot (seeds 0-9)",
                  "1000 episodes on seeds 40-44)", "80 episodes"]),
        (ILLUSTRATION, ["mean is exactly 0", "The reward is 1 on every step", "falls to 1 on the last step",
                        "a 0-d tensor", "three centres (0,", "a 20-step failure and a 400-step success"]),
        ("closed form: 1/(1 - gamma) = 50 for gamma = 0.98", ["nears 50 on most steps"]),
        ("closed form: G_t < 20 once fewer than 25 steps remain, (1 - 0.98^k)/0.02 < 20 for k < 25.3",
         ["last 25 steps", "about 25 steps", "shorter than 25 steps", "the last 25 actions"]),
        (BUDGET + "; section 7's own experiment (OWN_SEEDS, own_episodes; run seeds are 0-99, helpers/seeds.py; "
         "the main runs' seeds 0-29 and the b pick's 30-39, helpers/studies/nb02.py default_budget)",
         ["on the first 5 seeds, section 6.3", "seeds 40-44, each trained for 300 episodes in the fast mode (1000 in",
          "Run seeds go from 0 to 99", "(the main runs use seeds 0-29, the check of section 6.4's pick seeds 30-39)",
          "seeds 40-44 are fresh"]),
        ("the 5 % level of a test, and the usual 80 % power a claim's seeds should reach (helpers/studies/"
         "nb02_design.py: ALPHA, POWER)",
         ["falls below 0.05 is far above 5 %", "far above the 5 % level", "significant at the 5 % level",
          "reach the 5 % level", "at the 5 % level of the paired test", "above 0.05", "below 0.05)",
          "for 80 % power at 0.05"]),
        ("computed in every mode by the design cells of section 5 from the committed per-seed table "
         "figures/02_test_rewards_seeds.csv (helpers/studies/nb02_design.py: design_rows, and power_rows with its "
         "fixed simulation seed)",
         ["the per-seed differences spread by 128.7", "(128.7 against", "Mann-Whitney p = 0.00010",
          "needs 30 seeds for 80 % power at 0.05 and 40 at", "(median difference 63.0 on seeds 0-9",
          "about 40 seeds for 80 % power at 0.05, 50 at"]),
        ("the smallest p-value of the sign-flip test when it draws 10^5 of the 2^n sign patterns (above 16 seeds: "
         "helpers.stats.SIGN_FLIP_DRAWS), about 2/10^5", ["drawn patterns give is about 0.00002"]),
        ("the points of a written answer and of each part of its rubric (the answer cell's nbgrader points)",
         ["**Rubric** (2 points)", "**Rubric** (3 points)", "**Rubric** (4 points)", "1 point:"]),
    ],
    "03": [
        (COURSE + "; the bounds of this notebook's methods (helpers/studies/nb03.py)",
         ["1 N", "10 N", "1 → 10 N", "from 1 to 10 N", "+1 per step", "+1-for-survival", "N(0, 1) weights",
          "within 1000 episodes", "(1000 episodes, several seeds)", "(100 deterministic episodes",
          "(1000 episodes per seed"]),
        (ILLUSTRATION, ["Requests of 1.2 N and 6 N", "rounds to exactly 1", "a request of 25 N"]),
        ("the exercise check's inputs (helpers/checks)", ["up to 50 in float32 and 400 in float64"]),
        ("a rubric's points (the grading convention)", ["**Rubric** (1 point)", "**Rubric** (2 points)",
                                                        "**Rubric** (4 points)", "1 point:"]),
        (BUDGET + ": the study's seeds and penalty coefficients",
         ["sweep (0.02, 0.05, 0.2)"]),
        ("closed form: the exact sign-flip test's smallest two-sided p on n pairs is 2/2^n, against the 5 % level",
         ["is 0.25 (all three", "five, 0.0625: neither can reach the 5 % level", "cannot go below 0.25",
          "cannot give a p below 0.0625", "can show, p = 0.0625"]),
        (PRINTED + " (the quadrature and the comparison of section 2)",
         ["integrates to 1.0000 by quadrature (the uncorrected one to 1.124 or 0.324)",
          "the difference printed above is 0"]),
    ],
    "04": [
        ("the action space of CartPole-v1 (Gymnasium)", ["action 0 pushes the cart left with 10 N, action 1",
                                                          "Reward +1 per step, at most 500 steps",
                                                          "reaches exactly 500",
                                                          "Its 10 N pushes", "+-1 N force", "(10 N)"]),
        ("the network of the course, with two outputs", ["a 4-64-2 network"]),
        (BUDGET + " (helpers/studies/nb04.py)", ["100 episodes in full mode", "over the last 50 episodes",
                                                  "T = 1**", "T = 0.1**", "T = 10**",
                                                  "same 500 episodes",
                                                  "eps = 0.2, rho-weighted", "eps = 0.05, rho-weighted",
                                                  "eps = 0.2, uncorrected", "at eps = 0.05", "at eps = 0.2",
                                                  "eps = 0.05 arm", "of eps = 0.2 on", "eps = 0.2 tests higher",
                                                  "trained eps = 0.05"]),
        (ILLUSTRATION, ["0 for deterministic", "rounds to 0", "exercises 1 and 2"]),
        ("the seeds of the committed run (0-9) and of the own experiment (10-14; 10-12 and 150 episodes in fast "
         "mode)", ["seeds 0, 4, 5 and 9 start", "seeds 1, 2, 3, 6, 7 and 8 near", "Seeds 1 and 4 test",
                   "seed 8 at 375", "(seeds 1 and 4, both", "behind on seeds 0 and 9, tied on seed 3",
                   "collapsed (0, 5, 9)", "collapsed (2, 3, 6, 7)", "learnt (1 at", ", 8 at 375)",
                   "out seed 8,", "behind on seed 0, tied on seed 3",
                   "behind on seed 9, tied on seeds 5 and 7", "seeds 10-12, 150 episodes", "seeds 10-14",
                   "stop after 150"]),
        ("the points of a rubric (the cell's nbgrader points)", ["1 point:", "(2 points)", "(3 points)", "(4 points)"]),
    ],
    "05": [
        (ENV, ["12 degrees", "at step 500 is worth 1", "is 1 after the time limit", "0 after a fall",
               "500-step", "step 500", "step 100", "every reward is 1", "up to 500 steps later", "capped at 500"]),
        ("SB3's default SAC networks (05_settings: net_arch)", ["three 256-256 networks"]),
        (COURSE + " (the template's REINFORCE, and the course's SAC budget)",
         ["(4-64-1 network", "SAC for 25k steps", "about 50k steps",
          "at 25k: SAC 431 ± 48, PPO 168 ± 65", "reported 434 ± 53 and 499 ± 5"]),
        ("the threshold of \"solved\" (helpers/sb3, the studies of nb05)",
         ["reach 475", "below 475", "at 475 or more"]),
        (BUDGET + " (helpers/studies/nb05.py, helpers.sb3.SETTINGS)",
         ["(4 envs)",
          "on all 5 seeds", "all 5 PPO seeds", "after 10 s of", "after 50k steps", "at 50k", "to 50k steps",
          "before 50k steps", "starting at 1", "this 2-core machine", "32 steps", "batch of 32", "10 episodes",
          "10 copies", "10 deterministic episodes", "(100 deterministic episodes", "1000 episodes"]),
        ("the seeds the tuned settings were chosen on (helpers.sb3.settings.TUNING) and the seeds scored "
         "(helpers/studies/nb05.py: sb3_seeds); tuned SAC's n_steps (helpers.sb3.SETTINGS)",
         ["chosen on seeds 0-2", "on seeds 5-9", "seed 5 alone", "uses 3-step returns",
          "(3-step returns", "SAC tuned (3-step)", "on seeds 5 and 6 only", "only seeds 5-9;", "its seeds, 5-14",
          "on runs of seeds 0-4"]),
        ("the size of notebook 05's family of tests (helpers/studies/nb05.py: COMPARISONS and CLAIMS, Holm over all "
         "of them) and the seeds per arm of its full run (helpers/studies/nb05.py: default_budget's seeds, ARMS)",
         ["the family's 8 tests", "Seeds: 10 for the actor-critic and for REINFORCE with its settings, 2 for SAC's "
          "defaults, 5 for every other arm"]),
        (BUDGET + " (helpers/studies/nb05.py: ARMS, the budget of SAC's defaults; EVAL_EVERY, the grid of 05_claims)",
         ["its 6k-step budget", "at 2k steps", "at 5k (the", "stop at 6k steps", "beyond 6k steps",
          "the 6k steps we could afford"]),
        ("the critic's network (helpers.actor_critic.ActorCriticConfig.critic_hidden)", ["critic's network (4-64-1)"]),
        ("the design of notebook 05's study (helpers/studies/nb05.py: default_budget's eval_every, SOLVED_EVALUATIONS, "
         "EXPERIMENT_SEEDS), helpers.stats.median_ci's coverage at 5 seeds (1 - 2/2^5) and the usual level",
         ["at 5 seeds it is [min, max]", "93.75 %", "every 2,000 env steps", "a mean of 475", "seeds, 50-54",
          "the usual 0.05", "seeds 5-14)", "Every 2,000 env steps", "(full mode: seeds 5-9",
          "PPO 50k env steps", "SAC 6k with the defaults, on seeds 5 and 6 only", "every 2,000 steps"]),
        (RUBRIC, ["(1 point)", "(2 points)", "(3 points)", "(4 points)",
                                                              "1 point:"]),
    ],
    README: [
        ("the supported Pythons (pyproject.toml; tests/test_repo.py checks them)",
         ["Python 3.11, 3.12 or 3.13", "Python 3.11, and the unit tests and notebook 00 on 3.12 and 3.13"]),
        (COURSE, ["+-1 N", "[-1, 1] N", "steps of 0.02 s", "|x| > 2.4 m", "a reward of 1 on every step",
                  "not confined to [-1, 1]", "mean return of 475", "under the 1 N bound"]),
        ("a confidence level of notebook 01",
         ["(95% confidence intervals", "is a 95% confidence interval", "its 95% band"]),
        ("nbgrader's settings (nbgrader_config.py) and its points", ["limit of 120 s", "the limit to 3600"]),
        (BUDGET, ["(0, b = 20, the episode mean)", "b (0 to 40,"]),
        ("the definition of solved in notebook 05 (helpers/studies/nb05.py: SOLVED_EVALUATIONS)",
         ["3 consecutive evaluations"]),
        ("an illustration of the order-statistic interval (the number of seeds it is stated for)",
         ["on 5 seeds it is the range"]),
        ("the machine of the run (figures/results.md)", ["2-core machine (an AMD EPYC with AVX-512)"]),
        ("the report's processes (helpers/report.py: --jobs, one per core)", ["(in 2 processes)"]),
        ("the runner's group of runs side by side (helpers/experiments.py: SIDE_BY_SIDE)", ["up to 16 at a time"]),
        ("what a re-plot's record says (helpers/report.py)", ["they say 0 runs"]),
        ("nbmake's per-cell timeout in fast mode (conftest.py, tests/test_repo.py checks it)",
         ["60 s in fast mode", "instead of 60 s"]),
        ("the licence's version", ["Attribution 4.0", "CC BY 4.0"]),
        ("the download size of torch's default Linux wheel with its CUDA libraries (pip)", ["about 2.5 GB"]),
        (COURSE + "; the notebooks' budgets and protocols",
         ["+-10 N", "b = 20", "100-episode running mean", "G - 20",
          "500-step time limit", "> 12 degrees", "at 500 steps"]),
    ],
}

def _t05(first: str, second: str, column: str) -> str:
    """The expression reading ``column`` of the test-reward row of ``first`` against ``second`` in ``05_tests``."""
    return f"t('05_tests', {{'first': {first!r}, 'second': {second!r}, 'metric': 'test reward'}}, {column!r})"


_ARMS03 = {"course": "Gaussian, clipped at 1 N, b = 20 (course)", "clip": "Gaussian, clipped at 1 N, with V(s)",
           "clip sigma": "Gaussian, clipped at 1 N, with V(s), learned sigma", "tanh": "tanh-squashed Gaussian, 1 N",
           "tanh sigma": "tanh-squashed Gaussian, 1 N, learned sigma", "beta": "scaled Beta, 1 N",
           "10N": "Gaussian, clipped at 10 N", "c0.02": "Gaussian, 10 N, r - 0.02 F^2",
           "power": "Gaussian, 10 N, r - 0.1 abs(F x_dot)", "curriculum": "Gaussian, bound 1 -> 10 N (curriculum)",
           "no limit": "Gaussian, no limit", "c0.2": "Gaussian, 10 N, r - 0.2 F^2",
           "untrained 10N": "Gaussian, clipped at 10 N, untrained (1 update)"}
"""Notebook 03's arms (labels of figures/03_bounding_seeds.csv), for the expressions of its per-seed comparisons."""


def _diffs03(first: str, second: str, metric: str) -> str:
    """An expression: the per-seed differences first - second of ``metric`` in 03_bounding_seeds (the shared seeds)."""
    n = 20 if "1 N" in _ARMS03[first] and "1 N" in _ARMS03[second] else 5
    cell = "t('03_bounding_seeds', {{'arm': {!r}, 'seed': str(s)}}, {!r})"
    return (f"[{cell.format(_ARMS03[first], metric)} - {cell.format(_ARMS03[second], metric)} "
            f"for s in range({n})]")


def _ahead03(first: str, second: str, metric: str = "test reward", less: bool = False) -> str:
    """An expression: on how many seeds ``first`` is ahead of ``second`` (above it, or below it with ``less``)."""
    return f"sum(({'-' if less else ''}d) > 0 for d in {_diffs03(first, second, metric)})"


def _p03(first: str, second: str, metric: str = "test reward") -> str:
    """An expression: the two-sided sign-flip p of first against second on their shared seeds."""
    return f"__import__('helpers.stats', fromlist=['sign_flip_p']).sign_flip_p({_diffs03(first, second, metric)})"


DERIVED: dict[str, list[tuple[str, str]]] = {
    README: [
        ("empty cache, 23 min", "record(r'\\*\\*(\\d+) min \\d+ s\\*\\*')"),
        ("min 8 s for", "record(r'\\*\\*\\d+ min (\\d+) s\\*\\*')"),
        ("s for 652 runs", "record(r'CPU-seconds, ([\\d,]+) runs computed')"),
        ("at 197 % CPU: the run", "record(r'(\\d+) % CPU, 2,745 CPU-seconds')"),
        ("took 27 min", "record(r\"through joblib's workers, (\\d+) min\")"),
        ("min 23 s (through", "record(r\"through joblib's workers, \\d+ min (\\d+) s\")"),
        ("and 28 min", "record(r'computing one run at a time, (\\d+) min')"),
        ("min 35 s", "record(r'computing one run at a time, \\d+ min (\\d+) s')"),
        ("took 0.54 to", "record(r'took ([\\d.]+) to [\\d.]+ times their training seconds')"),
        ("to 1.09 times as long", "record(r'took [\\d.]+ to ([\\d.]+) times their training seconds')"),
        ("5 seeds each: every seed", "t('02_baseline_sweep', {'arm': 'b = 20'}, 'n')"),
        ("(5 seeds per rate", "t('02_lr_sweep', {'arm': '(b) constant b = 20, lr 0.005'}, 'n')"),
        ("row, 5 seeds each", "t('03_bounding', 'Gaussian, clipped at 10 N', 'n seeds')"),
        ("over 5 seeds never used for tuning", "t('05_comparison', 'PPO, tuned', 'n_seeds')"),
        ("(2 for SB3's default SAC", "t('05_comparison', 'SAC, SB3 defaults', 'n_seeds')"),
        ("course's settings (5 seeds)", "t('05_comparison', 'REINFORCE, b = 20', 'n_seeds')"),
    ],
    "01": [
        ("is 270 at", "theory.quadratic_gaussian_variance([0.0], **P, param='mu')[0]"),
        (", 18 at", "theory.quadratic_gaussian_variance([18.0], **P, param='mu')[0]"),
        ("and 14 at", "theory.quadratic_gaussian_variance([16.0], **P, param='mu')[0]"),
        ("⟨m⟩, 456,", "theory.quadratic_gaussian_variance([0.0], **P, param='log_sigma')[0]"),
        ("96 and", "theory.quadratic_gaussian_variance([18.0], **P, param='log_sigma')[0]"),
        ("and 64.", "theory.quadratic_gaussian_variance([14.0], **P, param='log_sigma')[0]"),
        ("about 19 (resp.", "theory.quadratic_gaussian_variance([0.0], **P, param='mu')[0]"
                            " / theory.quadratic_gaussian_variance([16.0], **P, param='mu')[0]"),
        ("resp. 7)", "theory.quadratic_gaussian_variance([0.0], **P, param='log_sigma')[0]"
                     " / theory.quadratic_gaussian_variance([14.0], **P, param='log_sigma')[0]"),
    ],
    "02": [
        ("would differ by 127.9", "math.hypot(t('02_test_rewards', '(b) constant b = 20', 'std'), "
                                  "t('02_test_rewards', '(c) normalised returns', 'std'))"),
        ("against 127.9:", "math.hypot(t('02_test_rewards', '(b) constant b = 20', 'std'), "
                           "t('02_test_rewards', '(c) normalised returns', 'std'))"),
        ("paired p = 0.000040", "t('02_seed_pairs', '(b) constant b = 20 vs (c) normalised returns', "
                                "'sign-flip p (paired)')"),
        ("Its paired p-value, 0.000040", "t('02_seed_pairs', '(b) constant b = 20 vs (c) normalised returns', "
                                         "'sign-flip p (paired)')"),
        ("sign-flip p = 0.000020", "t('02_seed_pairs', '(d) learned V(s) vs (b) constant b = 20', "
                                   "'sign-flip p (paired)')"),
        ("ahead on 6 of", "t('02_seed_pairs', \"b = 30 (the b sweep's pick) vs b = 20\", "
                             "'seeds where the first is ahead')"),
        ("is ahead on 17 of", "t('02_seed_pairs', '(a) no baseline vs (c) normalised returns', 'n seeds') - "
                                     "t('02_seed_pairs', '(a) no baseline vs (c) normalised returns', "
                                     "'seeds where the first is ahead') - "
                                     "t('02_seed_pairs', '(a) no baseline vs (c) normalised returns', 'tied seeds')"),
        ("about 8 times", "t('02_lr_sweep', {'variant': '(b) constant b = 20', 'lr': '0.005'}, 'median grad norm') / "
                          "t('02_lr_sweep', {'variant': '(c) normalised returns', 'lr': '0.005'}, 'median grad norm')"),
    ],
    "03": [
        ("(75 % of all the training", "100 * t('03_bounding', 'Gaussian, clipped at 1 N, with V(s)', "
                                                          "'clipped share of training steps')"),
        ("the env clipped 75 %", "100 * t('03_bounding', 'Gaussian, clipped at 1 N, with V(s)', "
                                 "'clipped share of training steps')"),
        ("course's baseline, 76 %)", "100 * t('03_bounding', 'Gaussian, clipped at 1 N, b = 20 (course)', "
                                     "'clipped share of training steps')"),
        ("had 71 % of its", "100 * t('03_bounding', 'Gaussian, clipped at 1 N, with V(s), learned sigma', "
                            "'clipped share of training steps')"),
        ("fixed one (75 %)", "100 * t('03_bounding', 'Gaussian, clipped at 1 N, with V(s)', "
                             "'clipped share of training steps')"),
        ("(1.9 % of all", "100 * t('03_bounding', 'Gaussian, bound 1 -> 10 N (curriculum)', "
                          "'clipped share of training steps')"),
        ("against 0.22 % at", "100 * t('03_bounding', 'Gaussian, clipped at 10 N', 'clipped share of training steps')"),
        ("probability 95.9 % at", "100 * t('03_bounding', 'scaled Beta, 1 N', 'median CI coverage')"),
        ("probability 93.75 %.", "100 * t('03_bounding', 'Gaussian, clipped at 10 N', 'median CI coverage')"),
        ("reaches up to 17 %)", "100 * t('03_bounding', 'scaled Beta, 1 N', 'share at 500 CI high')"),
        ("family of 13 comparisons", "len(__import__('helpers.studies.nb03', fromlist=['CLAIMS']).CLAIMS)"),
        ("higher on 17 of", _ahead03("clip", "course")),
        ("p = 0.0012;", _p03("clip", "course")),
        ("ahead on 12 of the", _ahead03("clip", "tanh")),
        ("others, p = 0.94.", _p03("clip", "tanh")),
        ("clipping on 15 of", _ahead03("clip", "beta")),
        ("(p = 0.0006)", _p03("clip", "beta")),
        ("tanh on 17 (", _ahead03("tanh", "beta")),
        ("(p = 0.0003)", _p03("tanh", "beta")),
        ("N; on 2 of", "sum(t('03_bounding_seeds', {'arm': 'tanh-squashed Gaussian, 1 N, learned sigma', "
                                  "'seed': str(s)}, 'sigma at the end of training (N)') > math.sqrt(5) "
                                  "for s in range(20))"),
        ("on 16 of the", _ahead03("clip sigma", "clip", "clipped share of training steps", less=True)),
        ("(p = 0.0008,", _p03("clip sigma", "clip", "clipped share of training steps")),
        ("ahead on 7 of", _ahead03("clip sigma", "clip")),
        ("p = 0.076 before", _p03("clip sigma", "clip")),
        ("(ahead on 11,", _ahead03("tanh sigma", "tanh")),
        ("p = 0.93).", _p03("tanh sigma", "tanh")),
        ("but p = 0.375:", _p03("no limit", "10N", "mean abs(F) in test (N)")),
        ("seeds, sign-flip p = 0.94;", _p03("c0.02", "10N", "mean abs(F) in test (N)")),
        ("three of the five seeds, p = 0.94)", _p03("c0.02", "10N", "mean abs(F) in test (N)")),
        ("two of the five seeds, p = 0.5)", _p03("power", "10N", "mean power in test (W)")),
        ("all five seeds (p = 0.0625,", _p03("c0.2", "10N")),
        ("of the five seeds, p = 1)", _p03("c0.2", "untrained 10N")),
        ("p = 0.875)", _p03("curriculum", "10N")),
    ],
    "04": [
        ("collapsed. 7 of the", "t('04_discrete', 'softmax, T = 1', 'seeds at 500')"),
        ("]), 7 of the", "t('04_discrete', 'softmax, T = 1', 'seeds at 500')"),
        ("⟨c⟩, on 7 of", "t('04_discrete', 'softmax, T = 1', 'seeds at 500')"),
        ("]), 2 seeds of", "t('04_discrete', 'softmax, T = 0.1', 'seeds at 500')"),
        ("only 1 seed reaches", "t('04_discrete', 'softmax, T = 10', 'seeds at 500')"),
        (", 2 seeds at", "t('04_discrete', 'eps-greedy, eps = 0.2, rho-weighted', 'seeds at 500')"),
        (", 1 seed at", "t('04_discrete', 'eps-greedy, eps = 0.05, rho-weighted', 'seeds at 500')"),
        ("tests higher than ⟨m⟩ on 8", "claim('04', 't1_beats_t01', 'ahead')"),
        ("p = 0.0078", "claim('04', 't1_beats_t01', 'p')"),
        ("0.039 after Holm", "claim('04', 't1_beats_t01', 'p adjusted')"),
        ("ahead on 7 of", "claim('04', 't1_vs_t10', 'ahead')"),
        ("p = 0.27", "claim('04', 't1_vs_t10', 'p')"),
        ("arm on 8 of", "claim('04', 't1_vs_egreedy_005', 'ahead')"),
        ("on 7 (behind", "claim('04', 't1_vs_egreedy_02', 'ahead')"),
        ("p = 0.016 for each", "claim('04', 't1_vs_egreedy_005', 'p')"),
        ("0.0625 after Holm", "claim('04', 't1_vs_egreedy_005', 'p adjusted')"),
        ("p = 0.002", "claim('04', 'rho_beats_uncorrected', 'p')"),
        ("0.012 after Holm", "claim('04', 'rho_beats_uncorrected', 'p adjusted')"),
        ("lower on 8 of", "claim('04', 'rho_spread_small_eps', 'ahead')"),
        ("p = 0.037", "claim('04', 'rho_spread_small_eps', 'p')"),
        ("but 0.074 after Holm", "claim('04', 'rho_spread_small_eps', 'p adjusted')"),
        ("0.12 nats", "H(0.05)"),
        ("0.33 at", "H(0.2)"),
    ],
    "05": [
        ("4.2x longer", "t('05_comparison', 'SAC, SB3 defaults', 'train_seconds')"
                        " / t('05_comparison', 'PPO, SB3 defaults', 'train_seconds')"),
        ("36.0x slower", "t('05_comparison', 'PPO, SB3 defaults', 'steps_per_second')"
                         " / t('05_comparison', 'SAC, SB3 defaults', 'steps_per_second')"),
        ("about 16 minutes", "50_000 / t('05_comparison', 'SAC, SB3 defaults', 'steps_per_second') / 60"),
        ("about 31 minutes", "100_000 / t('05_comparison', 'SAC, SB3 defaults', 'steps_per_second') / 60"),
        ("(std 0.1 and", "t('05_comparison', 'PPO, SB3 defaults', 'test_std')"),
        ("and 0.0, a spread", "t('05_comparison', 'PPO, tuned', 'test_std')"),
        ("sign-flip p = 0.5; a power", _t05("SAC, tuned (3-step returns)", "PPO, tuned", "p")),
        ("ahead on 5 seeds", _t05("actor-critic (one-step TD)", "truncation as a fall", "first ahead")),
        ("behind on 1 (equal", _t05("actor-critic (one-step TD)", "truncation as a fall", "first behind")),
        ("0.5 after Holm", _t05("actor-critic (one-step TD)", "truncation as a fall", "Holm p")),
        ("p = 0.002, the smallest", _t05("actor-critic (one-step TD)", "REINFORCE, actor-critic's settings", "p")),
        ("(sign-flip p = 0.002,", _t05("actor-critic (one-step TD)", "REINFORCE, actor-critic's settings", "p")),
        ("paired on 5 seeds: SAC", _t05("SAC, tuned (3-step returns)", "PPO, tuned", "n")),
        ("SAC ahead on 0,", _t05("SAC, tuned (3-step returns)", "PPO, tuned", "first ahead")),
        ("behind on 2, sign-flip", _t05("SAC, tuned (3-step returns)", "PPO, tuned", "first behind")),
    ],
}
"""Results computed from the tables (``t``) or from closed forms: ``theory`` is ``helpers.theory``, ``P`` notebook
01's one-step problem, ``H(eps)`` the entropy (nats) of epsilon-greedy over two actions, ``record(pattern)`` a number
of the run's record in ``figures/results.md``, ``claim(notebook, id, what)`` a number of a claim's test (its p-value,
Holm-adjusted or raw, its seeds ahead) on the tables."""

UNTIED: dict[str, list[tuple[str, list[str]]]] = {}

MAX_UNTIED = 3
"""The untied numbers may not grow: a new result goes into a table."""

QUOTED_PLATFORM: str | None = ("AMD EPYC (x86_64); torch 2.13.0+cpu, SIMD AVX512; numpy 2.4.6, SIMD baseline X86_V2, "
                                 "found X86_V3 X86_V4 AVX512_ICL; Python 3.11.7")
"""The platform of the run whose tables the prose quotes: the ``Platform:`` line of ``figures/results.md`` as
``python -m helpers.report`` wrote it (CPU, torch's and numpy's SIMD level, the versions), or None for the run that
recorded no platform. The same code and seeds give other per-seed values on another platform; when figures/ holds
a run of another platform, tests/test_prose_numbers.py skips the prose (saying so) and
``python -m helpers.report --claims`` says which claims hold on those tables. After a regeneration whose tables the
prose is rewritten from, this is set to the new ``Platform:`` line."""

P = dict(a_star=1.0, c=20.0, mu=0.0, sigma=1.0)
"""Notebook 01's one-step problem: r(a) = c - (a - a_star)^2, a ~ N(mu, sigma^2)."""


def H(eps: float) -> float:
    """The entropy, in nats, of epsilon-greedy over two actions: eps/2 on the other action."""
    p = eps / 2
    return -(p * math.log(p) + (1 - p) * math.log(1 - p))


def table(name: str, row: str | dict[str, str], column: str, figures: Path) -> float:
    """The number in ``figures/<name>.csv``, in ``column``, at the row whose first cell is ``row`` (or whose cells are
    those of the dict ``row``); ``3/5`` reads as 3, ``98%`` as 98."""
    with (figures / f"{name}.csv").open(newline="") as f:
        for r in csv.DictReader(f):
            keys = row if isinstance(row, dict) else {next(iter(r)): row}
            if all(r[k] == v for k, v in keys.items()):
                return float(r[column].replace(",", "").rstrip("%").split("/")[0])
    raise KeyError(f"{name}: no row {row!r}")


def evaluate(expression: str, figures: Path) -> float:
    from helpers import theory

    def t(name: str, row: str | dict[str, str], column: str) -> float:
        return table(name, row, column, figures)

    def record(pattern: str) -> float:
        """A number of the run's record in ``figures/results.md``: the first group of ``pattern``."""
        match = re.search(pattern, (figures / "results.md").read_text())
        if match is None:
            raise KeyError(f"results.md: no {pattern!r}")
        return float(match[1].replace(",", ""))

    def claim(notebook: str, claim_id: str, what: str = "p") -> float:
        """A number of the test of a claim of ``helpers.studies`` on these tables (``helpers.claims.check`` over the
        notebook's family): ``p`` (raw), ``p adjusted`` (Holm), ``ahead`` (seeds where the first arm is ahead in
        the claim's direction), ``n`` (the seeds of the first arm)."""
        from helpers.claims import check
        from helpers.studies import claims

        verdicts = {v.claim.id: v for v in check([c for c in claims() if c.notebook == notebook], figures)}
        v = verdicts[claim_id]
        if v.test is None:
            raise KeyError(f"claim {notebook}/{claim_id}: {v.error}")
        values = {"p": v.test.p, "p adjusted": v.p_adjusted, "n": v.test.n_first,
                  "ahead": len(v.test.ahead) if v.test.ahead is not None else math.nan}
        return float(values[what])

    return float(eval(expression, {"t": t, "theory": theory, "math": math, "P": P, "H": H, "record": record,
                                   "claim": claim}))
