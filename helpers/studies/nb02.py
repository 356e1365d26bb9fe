"""Notebook 02's studies: REINFORCE on the continuous CartPole, four baselines, many seeds.

Every run is ``helpers.reinforce.train`` with the course template's settings
(``ReinforceConfig()``: 4-64-1 ReLU, N(0, 1) weights, sigma^2 = 5, Adam 5e-3,
gamma = 0.98, the mean loss, the 100-episode deterministic test, and the same test
with the policy sampling its actions); only what each study names changes. The
budgets come from ``helpers.config.budget`` (``default_budget``).

* ``variants``: the course's Task 1, (a) no baseline, (b) b = 20, (c) normalised
  returns, plus (d) a learned V(s), and the ``untrained`` policy, on run seeds 0-29;
* ``lr_sweep``: each variant at four learning rates, on seeds 0-4, with the gradient
  norms each run recorded (is (b) > (c) a matter of step size?);
* ``centre_and_scale``: normalisation taken apart, w = (G - centre) / scale with
  centre in {0, b = 20, the episode's mean} and scale in {1, the episode's std}, on seeds 0-29;
* ``baseline_sweep``: the constant baseline b from 0 to 40 on seeds 0-4, and ``b_choice``: the b that the
  sweep's rule picks (``b_pick``) against the course's b = 20 on fresh seeds 30-39;
* ``own_baseline``: a baseline the student chooses, against (b) on seeds no other study uses (``OWN_SEEDS``).

Every arm is a row of one table, ``ARMS`` (key, label, short label, group, config changes); a group names its
seeds and episodes (``GROUPS``), and the studies' keys, orders and labels come from that table. Each summary table
``figures/<name>.csv`` has its per-seed companion ``figures/<name>_seeds.csv`` (one row per arm and seed:
``arm``, ``seed``, ``test reward``, ``stochastic test reward``, ...), so that every statistic can be recomputed, and
``02_seed_pairs`` holds the paired comparisons of sections 5, 6.3 and 6.4, with Holm's correction over them.

Every study goes through the cached runner under one cache name, so a run
shared by two studies (the main runs are the lr = 5e-3 column of the sweep, two b of
the b sweep and three cells of the centre/scale grid) is trained once.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any, TypeVar

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from helpers import plotting, stats
from helpers.claims import Claim
from helpers.config import budget
from helpers.experiments import mean_and_spread, run
from helpers.reinforce import ReinforceConfig, episode_weights, train
from helpers.results import TrainResult
from helpers.returns import discounted_returns
from helpers.stats import paired, superiority  # noqa: F401  (superiority: Mann-Whitney, for disjoint seeds; the notebook names it)

K = TypeVar("K", bound=Hashable)
Runs = list[TrainResult]
"""The results of one config over the seeds (``train``'s)."""

CACHE_NAME = "nb02"

LRS: tuple[float, ...] = (3e-4, 1e-3, 5e-3, 2e-2)
"""Adam learning rates of the sweep (the template's 5e-3 among them; 3e-4 so that a best rate of 1e-3 is inside)."""

BASELINE_VALUES: tuple[float, ...] = (0.0, 10.0, 20.0, 30.0, 40.0)
"""The constant baselines of the b sweep (b = 0 is the no-baseline run: the same weights)."""

COURSE_B = 20.0
"""The course's constant baseline, (b)."""

CENTRES: tuple[str, ...] = ("0 (none)", "b = 20", "episode mean")
CENTRE_SCALE: dict[tuple[str, bool], str] = {
    ("0 (none)", False): "none",
    ("0 (none)", True): "scaled",
    ("b = 20", False): "constant",
    ("b = 20", True): "constant_scaled",
    ("episode mean", False): "centred",
    ("episode mean", True): "normalised",
}
"""(centre, divided by the episode's std?) -> the baseline name in ``helpers.reinforce``."""

COURSE_REPORTS: dict[str, dict[str, str]] = {
    "course report (1000 ep)": {"none": "25.21", "constant": "205.95", "normalised": "49.46"},
    "2023 report (3 test runs)": {"none": "~51", "constant": "~69", "normalised": "~37"},
    "2024 report (1000 ep)": {"none": "27", "constant": "132.9", "normalised": "68"},
    "2024 report (10k ep)": {"none": "48.6", "constant": "276.9", "normalised": "68.3"},
    "2024 report (10k ep, best kept)": {"none": "192.17", "constant": "499.81", "normalised": "275.15"},
}
"""Test rewards students reported for the course, each from ONE training run (COURSE_FACTS.md)."""

PAIRS: tuple[tuple[str, str], ...] = (("constant", "normalised"), ("constant", "none"), ("value", "constant"),
                                      ("none", "normalised"))
"""The comparisons of section 5: (first variant, second variant)."""

GRID_PAIRS: tuple[tuple[tuple[str, bool], tuple[str, bool]], ...] = (
    (("b = 20", True), ("episode mean", True)),
    (("b = 20", False), ("b = 20", True)),
    (("b = 20", False), ("episode mean", False)),
)
"""The comparisons of single cells of the centre/scale grid in section 6.3: (first cell, second cell)."""

OWN_SEEDS: tuple[int, ...] = (40, 41, 42, 43, 44)
"""Seeds of the student's own experiment: run seeds no other study of the notebook uses (run seeds go 0-99,
``helpers.seeds``; the main runs use 0-29, the check of the b sweep's pick 30-39), so that a b chosen from the
sweeps is tested on seeds none of them saw."""

WORKED_EXAMPLE: dict[str, Any] = {"baseline": "constant", "baseline_value": 30.0}
"""The solved notebook's choice for the student's own experiment: b = 30, the other end of the range where the b
sweep peaked."""

OWN_CHOICE_KEYS: frozenset[str] = frozenset({"baseline", "baseline_value", "value_lr"})
"""What the student's own experiment may change in the template's config."""

CEILING = 500.0
"""The test reward of a policy that balances every test episode to the end (the 500-step cut)."""


# ------------------------------------------------------------------ budget
@dataclass(frozen=True)
class Budget:
    """How much every study of the notebook trains."""

    episodes: int
    """Training episodes per run."""
    seeds: tuple[int, ...]
    """Seeds of the main runs (the four variants and the untrained policy) and of the centre/scale grid."""
    test_episodes: int
    """Test episodes after training, deterministic and stochastic each (the course: 100)."""
    lr_seeds: tuple[int, ...] = (0, 1)
    """Seeds of the learning-rate sweep (the first main seeds: its lr = 5e-3 column is the main runs)."""
    b_seeds: tuple[int, ...] = (0, 1)
    """Seeds of the sweep over the constant b (the first main seeds: b = 0 and b = 20 are the main runs)."""
    pick_seeds: tuple[int, ...] = (30, 31)
    """Fresh seeds on which the b sweep's pick (``b_pick``) is judged against b = 20: no other study uses them."""
    own_episodes: int = 300
    """Training episodes per run of the student's own experiment (``own_baseline``, on ``OWN_SEEDS``)."""


def default_budget() -> Budget:
    """Full: 1000 training episodes per run and the course's 100 test episodes; the variants, the untrained policy
    and the centre/scale grid on seeds 0-29, the lr sweep and the b sweep on seeds 0-4, the b sweep's pick against
    b = 20 on seeds 30-39, the student's own experiment 1000 episodes on ``OWN_SEEDS`` (40-44). Fast: 80 training
    episodes and 20 test episodes, seeds 0-1 (the pick on 30-31); the student's own experiment 300 episodes on
    ``OWN_SEEDS`` (enough to learn a little, in a few minutes)."""
    return budget(
        fast=Budget(80, (0, 1), 20, lr_seeds=(0, 1), b_seeds=(0, 1), pick_seeds=(30, 31), own_episodes=300),
        full=Budget(1000, tuple(range(30)), 100, lr_seeds=tuple(range(5)), b_seeds=tuple(range(5)),
                    pick_seeds=tuple(range(30, 40)), own_episodes=1000),
    )


# ------------------------------------------------------------------ the arms
@dataclass(frozen=True)
class Group:
    """A study's arms: which seeds of the ``Budget`` they train on, and for how many episodes."""

    seeds: str
    """The ``Budget`` field of its seeds (``OWN_SEEDS`` for "own")."""
    episodes: str | int
    """The ``Budget`` field of its training episodes, or a number of episodes."""

    def seeds_of(self, b: Budget) -> tuple[int, ...]:
        return OWN_SEEDS if self.seeds == "own" else tuple(getattr(b, self.seeds))

    def episodes_of(self, b: Budget) -> int:
        return self.episodes if isinstance(self.episodes, int) else int(getattr(b, self.episodes))


GROUPS: dict[str, Group] = {
    "untrained": Group("seeds", 1),
    "variants": Group("seeds", "episodes"),
    "lr": Group("lr_seeds", "episodes"),
    "grid": Group("seeds", "episodes"),
    "b": Group("b_seeds", "episodes"),
    "b fresh": Group("pick_seeds", "episodes"),
    "own": Group("own", "own_episodes"),
}
"""The studies' groups of arms: "untrained" is the policy after one update, the level to beat; "b fresh" the b
sweep's arms on fresh seeds (only the pick and b = 20 are trained); "own" the student's experiment's fixed arms."""


@dataclass(frozen=True)
class Arm:
    """One arm, named once: its key in its study's results, its labels, its group and its config."""

    key: Hashable
    """The key of its study's results (a variant's name, a (centre, scaled) cell, a (variant, lr) cell, a b)."""
    label: str
    """Its name in figures and tables (the column ``arm`` of the per-seed tables)."""
    short: str
    """A short name, for a figure's axis."""
    group: str
    """A key of ``GROUPS``."""
    changes: Mapping[str, Any] = field(default_factory=dict)
    """The template's config with these changes (``baseline`` first; the budget sets the episodes)."""


VARIANT_ARMS: tuple[Arm, ...] = (
    Arm("none", "(a) no baseline", "(a) no\nbaseline", "variants", {"baseline": "none"}),
    Arm("constant", "(b) constant b = 20", "(b) constant\nb = 20", "variants", {"baseline": "constant"}),
    Arm("normalised", "(c) normalised returns", "(c) normalised\nreturns", "variants", {"baseline": "normalised"}),
    Arm("value", "(d) learned V(s)", "(d) learned\nV(s)", "variants", {"baseline": "value"}),
)
"""The baselines of the course's Task 1, plus the learned state value."""

UNTRAINED_LABEL = "untrained (1 update)"


def _cell_label(cell: tuple[str, bool]) -> str:
    return f"centre {cell[0]}{', / std G' if cell[1] else ''}"


def _lr_label(variant_label: str, lr: float) -> str:
    return f"{variant_label}, lr {lr:g}"


def _b_changes(bv: float) -> dict[str, Any]:
    """b = 0 is the no-baseline run (the same weights G_t), so that the cache trains it once."""
    return {"baseline": "none"} if bv == 0 else {"baseline": "constant", "baseline_value": float(bv)}


def _b_label(bv: float) -> str:
    return "b = 0 (no baseline)" if bv == 0 else f"b = {bv:g}"


ARMS: tuple[Arm, ...] = (
    Arm("untrained", UNTRAINED_LABEL, "untrained", "untrained", {"baseline": "none"}),
    *VARIANT_ARMS,
    *(Arm((v.key, lr), _lr_label(v.label, lr), f"{v.key}, {lr:g}", "lr", {**v.changes, "lr": lr})
      for v in VARIANT_ARMS for lr in LRS),
    *(Arm(cell, _cell_label(cell), name, "grid", {"baseline": name}) for cell, name in CENTRE_SCALE.items()),
    *(Arm(bv, _b_label(bv), f"{bv:g}", "b", _b_changes(bv)) for bv in BASELINE_VALUES),
    *(Arm(bv, _b_label(bv), f"{bv:g}", "b fresh", _b_changes(bv)) for bv in BASELINE_VALUES),
    Arm("reference", "(b) constant b = 20", "(b)", "own", {"baseline": "constant"}),
    Arm("worked example", f"worked example: b = {WORKED_EXAMPLE['baseline_value']:g}", "b = 30", "own",
        WORKED_EXAMPLE),
)
"""Every arm of the notebook's studies, in the order of its tables and figures (module docstring)."""


def check_arms(arms: Sequence[Arm]) -> None:
    """A clear error for a key or a label given twice in one group, a group ``GROUPS`` lacks, or no baseline."""
    for g in {a.group for a in arms}:
        for what in ("key", "label"):
            names = [getattr(a, what) for a in arms if a.group == g]
            twice = sorted({str(n) for n in names if names.count(n) > 1})
            if twice:
                raise ValueError(f"two arms of group {g!r} have the same {what}: {twice}")
    unknown = sorted({a.group for a in arms} - set(GROUPS))
    if unknown:
        raise ValueError(f"arms in groups GROUPS does not have: {unknown}; GROUPS: {list(GROUPS)}")
    bare = [str(a.key) for a in arms if "baseline" not in a.changes]
    if bare:
        raise ValueError(f"arms without a baseline in their changes: {bare}")


check_arms(ARMS)


def arms(group: str) -> list[Arm]:
    """The arms of ``group``, in the order of ``ARMS``."""
    if group not in GROUPS:
        raise KeyError(f"no group {group!r}; the groups: {list(GROUPS)}")
    return [a for a in ARMS if a.group == group]


def labels(group: str) -> dict[Any, str]:
    """{key: label} of the arms of ``group``."""
    return {a.key: a.label for a in arms(group)}


VARIANTS: dict[str, str] = {str(a.key): a.label for a in VARIANT_ARMS}
"""The variants' keys and labels, as in the figures and tables."""


# ------------------------------------------------------------------ runs
def config(baseline: str = "none", b: Budget | None = None, **changes: Any) -> ReinforceConfig:
    """The course template's config with ``baseline``, the budget's episodes and any ``changes``."""
    b = b or default_budget()
    settings = {"episodes": b.episodes, "test_episodes": b.test_episodes, **changes}
    return replace(ReinforceConfig(), baseline=baseline, **settings)


def arm_config(arm: Arm, b: Budget | None = None) -> ReinforceConfig:
    """The config of ``arm`` at the budget: its changes, its group's episodes."""
    b = b or default_budget()
    changes = {k: v for k, v in arm.changes.items() if k != "baseline"}
    return config(arm.changes["baseline"], b, **{**changes, "episodes": GROUPS[arm.group].episodes_of(b)})


def run_grid(configs: Mapping[K, ReinforceConfig], seeds: Sequence[int], progress: bool = True) -> dict[K, Runs]:
    """``train`` for every config and seed through the cached runner; {key: [result per seed]}."""
    keys = list(configs)
    results = run(train, [configs[k] for k in keys], seeds=list(seeds), name=CACHE_NAME, progress=progress,
                  parse=TrainResult.from_dict)
    return dict(zip(keys, results, strict=True))


def run_arms(group: str, b: Budget | None = None, keys: Sequence[Hashable] | None = None) -> dict[Any, Runs]:
    """Every arm of ``group`` (or those of ``keys``) on its group's seeds: {key: runs}, in the order of ``ARMS``."""
    b = b or default_budget()
    chosen = [a for a in arms(group) if keys is None or a.key in keys]
    missing = [k for k in (keys or []) if k not in {a.key for a in chosen}]
    if missing:
        raise KeyError(f"group {group!r} has no arm {missing}; its keys: {[a.key for a in arms(group)]}")
    return run_grid({a.key: arm_config(a, b) for a in chosen}, GROUPS[group].seeds_of(b))


def variants(b: Budget | None = None) -> dict[str, Runs]:
    """The course's Task 1 and the value baseline: {variant: runs over the seeds}."""
    return run_arms("variants", b)


def untrained(b: Budget | None = None) -> Runs:
    """The reference point: the course's test of the template's policy after a single update, on every seed."""
    return run_arms("untrained", b)["untrained"]


def lr_sweep(b: Budget | None = None, lrs: Sequence[float] = LRS) -> dict[str, dict[float, Runs]]:
    """Each variant at each learning rate: {variant: {lr: runs}} (the template's lr is the main run)."""
    grid = run_arms("lr", b, [(v, lr) for v in VARIANTS for lr in lrs])
    return {v: {lr: grid[(v, lr)] for lr in lrs} for v in VARIANTS}


def centre_and_scale(b: Budget | None = None) -> dict[tuple[str, bool], Runs]:
    """w = (G - centre) / scale for the three centres, unscaled and divided by the episode's std."""
    return run_arms("grid", b)


def baseline_sweep(b: Budget | None = None, values: Sequence[float] = BASELINE_VALUES) -> dict[float, Runs]:
    """The constant baseline at each b: {b: runs} (b = 0 reuses the no-baseline runs, the same weights)."""
    return run_arms("b", b, [float(v) for v in values])


def b_pick(sweep: Mapping[float, Runs]) -> float:
    """The rule that picks the b to judge on fresh seeds: of the sweep's b other than the course's b = 20, the one
    with the highest median test reward over the sweep's seeds (a tie: the one nearer 20, then the smaller). The
    pick is then judged against b = 20 on seeds the sweep did not see (``b_choice``), so that choosing and judging
    do not share seeds."""
    others = [bv for bv in sweep if bv != COURSE_B]
    if not others:
        raise ValueError(f"the sweep needs a b other than the course's {COURSE_B:g}, got {sorted(sweep)}")
    return float(max(others, key=lambda bv: (float(np.median(test_rewards(sweep[bv]))), -abs(bv - COURSE_B), -bv)))


def b_choice(b: Budget | None = None) -> dict[float, Runs]:
    """b = 20 and the b sweep's pick (``b_pick``) on the budget's fresh ``pick_seeds``: {b: runs}, b = 20 first."""
    b = b or default_budget()
    pick = b_pick(baseline_sweep(b))
    return run_arms("b fresh", b, [COURSE_B, pick])


def own_reference(b: Budget | None = None, seeds: Sequence[int] = OWN_SEEDS) -> Runs:
    """(b), b = 20, on the seeds of the student's own experiment, trained for the budget's ``own_episodes``."""
    b = b or default_budget()
    (ref,) = [a for a in arms("own") if a.key == "reference"]
    return run_grid({"(b)": arm_config(ref, b)}, seeds)["(b)"]


def own_baseline(choice: Mapping[str, Any], b: Budget | None = None, seeds: Sequence[int] = OWN_SEEDS) -> Runs:
    """The student's own experiment: the template with ``choice`` (a baseline of ``helpers.reinforce.BASELINES``,
    and for a constant its ``baseline_value``) on ``seeds``, trained for the budget's ``own_episodes``
    (``own_reference`` is (b) on the same seeds)."""
    b = b or default_budget()
    unknown = set(choice) - OWN_CHOICE_KEYS
    if unknown:
        raise ValueError(f"your choice may set only {sorted(OWN_CHOICE_KEYS)}, not {sorted(unknown)}")
    if "baseline" not in choice:
        raise ValueError('your choice needs a "baseline", e.g. {"baseline": "constant", "baseline_value": 30.0}')
    if not isinstance(choice.get("baseline_value", 0.0), (int, float)):
        raise ValueError(f"baseline_value must be a number, got {choice['baseline_value']!r}")
    mine = arm_config(Arm("yours", "your baseline", "yours", "own", dict(choice)), b)
    return run_grid({"yours": mine}, seeds)["yours"]


# ------------------------------------------------------------------ summaries
def test_rewards(runs: Runs) -> np.ndarray:
    """The course's test reward (mean of the deterministic test episodes) of each seed."""
    return np.array([r.test_return for r in runs], dtype=np.float64)


def stochastic_test_rewards(runs: Runs) -> np.ndarray:
    """The same test with the policy sampling its actions (the policy that acted in training), of each seed."""
    return np.array([r.stochastic_test_return for r in runs], dtype=np.float64)


IQM_SEEDS = 10
"""The fewest seeds for which a summary reports the IQM (below, it trims one seed or none: the median says more)."""


def summarise(runs: Runs) -> dict[str, float | int]:
    """The test reward over the seeds: n, mean, sample std, min and max (the course reads mean ± std); the median
    with its distribution-free order-statistic interval and that interval's exact coverage (``stats.median_ci``);
    the seeds at the 500 ceiling with the Clopper-Pearson interval of their share (``stats.share_ci``); from
    ``IQM_SEEDS`` seeds on, the IQM and how many seeds it averages; and the stochastic test's median."""
    t = test_rewards(runs)
    m, s = mean_and_spread(t)
    lo, hi, coverage = stats.median_ci(t)
    top = int(np.sum(t >= CEILING))
    share_lo, share_hi = stats.share_ci(top, len(t))
    row: dict[str, float | int] = {
        "n": len(t), "mean": m, "std": s, "min": float(t.min()), "max": float(t.max()), "median": float(np.median(t)),
        "median CI low": lo, "median CI high": hi, "median CI coverage": coverage, "seeds at 500": top,
        "share at 500 CI low": share_lo, "share at 500 CI high": share_hi}
    if len(t) >= IQM_SEEDS:
        row["iqm"] = float(stats.iqm(t))
        row["iqm seeds"] = len(t) - 2 * int(0.25 * len(t))  # trim_mean(0.25) drops int(n / 4) at each end
    row["stochastic median"] = float(np.median(stochastic_test_rewards(runs)))
    return row


def seed_rows(by_arm: Mapping[str, Runs], seeds: Sequence[int],
              extra: Callable[[TrainResult], dict[str, float]] | None = None) -> list[dict[str, Any]]:
    """A per-seed table in long form: one row per arm and seed, ``arm`` (its label), ``seed`` (the run seed),
    ``test reward``, ``stochastic test reward``, then ``extra(result)``'s columns."""
    rows = []
    for label, runs in by_arm.items():
        if len(runs) != len(seeds):
            raise ValueError(f"{label}: {len(runs)} runs for {len(seeds)} seeds: give the seeds the runs were "
                             "trained on, in order")
        for s, r in zip(seeds, runs, strict=True):
            rows.append({"arm": label, "seed": int(s), "test reward": float(r.test_return),
                         "stochastic test reward": float(r.stochastic_test_return), **(extra(r) if extra else {})})
    return rows


def grad_norm(r: TrainResult) -> dict[str, float]:
    """The run's median policy-gradient norm over its episodes (``train``'s ``grad_norms``)."""
    return {"median grad norm": float(np.median(r.extras["grad_norms"]))}


HALVES = ("mean, first half of the seeds", "mean, second half of the seeds")
"""The columns of section 5's two halves of the seeds (the first ``n // 2`` seeds, and the others)."""


def halves(runs: Runs) -> dict[str, float]:
    """The mean test reward of the first half of the seeds and of the second half (section 5: had we stopped at
    half the seeds?)."""
    t = test_rewards(runs)
    half = len(t) // 2
    if half < 1:
        raise ValueError(f"two halves need at least 2 seeds, got {len(t)}")
    return {HALVES[0]: float(t[:half].mean()), HALVES[1]: float(t[half:].mean())}


def paired_comparison(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray) -> dict[str, float | int]:
    """Two arms trained on the same seeds (seed i of ``x`` and of ``y`` share the initial weights, the action
    noise and the test starts): the number of seeds where ``x`` is ahead, the ties, the median of ``x_i - y_i``,
    and the exact two-sided sign-flip p-value of the mean per-seed difference (``helpers.stats.paired``)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if x.ndim != 1 or x.shape != y.shape or len(x) == 0:
        raise ValueError(f"a paired comparison needs two 1-d arrays of the same seeds, got shapes {x.shape}, {y.shape}")
    res = paired(y, x)  # x - y seed by seed
    return {"seeds": res.n, "first ahead": res.ahead, "ties": res.ties, "median difference": res.median_difference,
            "p": res.p}


PAIRED_DESIGN = "paired: the same seeds"
"""The design of every comparison of ``seed_pair_rows``: both arms trained on each seed."""

FAMILY = "notebook 02's paired comparisons (02_seed_pairs)"
"""The family over which ``seed_pair_rows`` corrects its p-values (Holm): every row of ``02_seed_pairs``."""


def comparison_row(section: str, first: str, second: str, x: np.ndarray, y: np.ndarray,
                   seeds: Sequence[int] | None = None) -> dict[str, Any]:
    """One comparison of two arms on the same seeds: the seeds where the first is ahead, the ties, the median
    difference and the exact paired sign-flip p-value (``paired_comparison``)."""
    pair = paired_comparison(x, y)
    row = {"comparison": f"{first} vs {second}", "section": section, "design": PAIRED_DESIGN,
           "n seeds": pair["seeds"], "seeds where the first is ahead": pair["first ahead"],
           "tied seeds": pair["ties"], "median difference": pair["median difference"],
           "sign-flip p (paired)": pair["p"]}
    if seeds is not None:
        row["seeds"] = f"{min(seeds)}-{max(seeds)}"
    return row


def with_holm(rows: list[dict[str, Any]], family: str = FAMILY) -> list[dict[str, Any]]:
    """The rows with Holm's adjusted p-value over all of them (``stats.holm``) and the family's name."""
    adjusted = stats.holm([r["sign-flip p (paired)"] for r in rows])
    return [{**r, "Holm p (over the family)": p, "family": f"{family}, {len(rows)} tests"}
            for r, p in zip(rows, adjusted, strict=True)]


PAIR_COLUMNS: dict[str, str] = {
    "comparison": "comparison", "n seeds": "n seeds", "seeds where the first is ahead": "first ahead (seeds)",
    "tied seeds": "tied", "median difference": "median difference",
    "sign-flip p (paired)": "paired p (sign-flip)", "Holm p (over the family)": "Holm p"}
"""The columns of ``02_seed_pairs`` the notebook shows, with shorter names."""

SUMMARY_COLUMNS: list[str] = ["variant", "n", "median", "median CI low", "median CI high", "median CI coverage",
                              "seeds at 500", "mean", "std", "iqm", "iqm seeds", "stochastic median"]
"""The columns of ``02_test_rewards`` that summarise the seeds (the notebook shows the course's reports beside them)."""

SHOWN: dict[str, list[str]] = {
    "02_test_rewards": SUMMARY_COLUMNS + list(COURSE_REPORTS),
    "02_lr_sweep": ["variant", "lr", "n", "median", "median CI low", "median CI high", "median CI coverage",
                    "mean", "min", "max", "median grad norm", "best lr of the variant (median)"],
    "02_centre_scale": ["centre", "divided by std G", "baseline", "n", "median", "median CI low", "median CI high",
                        "median CI coverage", "seeds at 500", "mean", "std", "iqm"],
}
"""The columns of each committed table the notebook shows, in order."""


def shown_columns(name: str) -> list[str]:
    """The columns of ``SHOWN[name]`` that the committed ``figures/<name>.csv`` has, in ``SHOWN``'s order (a table
    written before a column was added shows the columns it has)."""
    if name not in SHOWN:
        raise KeyError(f"no shown columns for {name!r}; SHOWN has {list(SHOWN)}")
    have = plotting.read_full_run(name)[0]
    return [c for c in SHOWN[name] if c in have]


def variant_pair_rows(results: Mapping[str, Runs]) -> list[dict[str, Any]]:
    """The four comparisons of section 5 (``PAIRS``), paired on the same seeds (``comparison_row``)."""
    return [comparison_row("5", VARIANTS[x], VARIANTS[y], test_rewards(results[x]), test_rewards(results[y]))
            for x, y in PAIRS]


def grid_pair_rows(grid: Mapping[tuple[str, bool], Runs]) -> list[dict[str, Any]]:
    """The five comparisons of section 6.3: three single cells (``GRID_PAIRS``), then the centres pooled over the
    scale and the scales pooled over the centres (each seed's mean over the pooled cells, so that every seed counts
    once); each paired on the same seeds (``comparison_row``)."""
    tr = {key: test_rewards(runs) for key, runs in grid.items()}
    rows = [comparison_row("6.3", _cell_label(x), _cell_label(y), tr[x], tr[y]) for x, y in GRID_PAIRS]
    pooled = {c: (tr[(c, False)] + tr[(c, True)]) / 2 for c in CENTRES}
    rows.append(comparison_row("6.3", "centre b = 20 (pooled over the scale)",
                               "centre episode mean (pooled over the scale)", pooled["b = 20"], pooled["episode mean"]))
    unscaled = np.mean([tr[(c, False)] for c in CENTRES], axis=0)
    scaled = np.mean([tr[(c, True)] for c in CENTRES], axis=0)
    rows.append(comparison_row("6.3", "unscaled (pooled over the centres)", "/ std G (pooled over the centres)",
                               unscaled, scaled))
    return rows


def b_choice_row(choice: Mapping[float, Runs], seeds: Sequence[int]) -> dict[str, Any]:
    """Section 6.4's check: the b sweep's pick against b = 20 on fresh seeds, paired (``comparison_row``)."""
    pick = next(bv for bv in choice if bv != COURSE_B)
    return comparison_row("6.4", f"{_b_label(pick)} (the b sweep's pick)", _b_label(COURSE_B),
                          test_rewards(choice[pick]), test_rewards(choice[COURSE_B]), seeds=seeds)


def seed_pair_rows(results: Mapping[str, Runs] | None = None,
                   grid: Mapping[tuple[str, bool], Runs] | None = None,
                   choice: Mapping[float, Runs] | None = None, b: Budget | None = None) -> list[dict[str, Any]]:
    """The notebook's family of comparisons, each paired: the four of section 5, the five of section 6.3 and the b
    sweep's pick against b = 20 on fresh seeds (section 6.4), with Holm's correction over the ten (``with_holm``)."""
    b = b or default_budget()
    results = results if results is not None else variants(b)
    grid = grid if grid is not None else centre_and_scale(b)
    choice = choice if choice is not None else b_choice(b)
    main = [{**r, "seeds": f"{min(b.seeds)}-{max(b.seeds)}"} for r in variant_pair_rows(results) + grid_pair_rows(grid)]
    return with_holm(main + [b_choice_row(choice, b.pick_seeds)])


def own_baseline_rows(yours: Runs, reference: Runs, label: str = "your baseline") -> list[dict[str, Any]]:
    """The student's own experiment as a table: each arm's test reward over the seeds (``summarise``), and for
    ``yours`` the paired comparison with (b) on the same seeds (``paired_comparison``); the seeds' own values are
    ``own_seed_rows``'s."""
    c = paired_comparison(test_rewards(yours), test_rewards(reference))
    rows: list[dict[str, Any]] = []
    for runs, arm in ((yours, label), (reference, "(b) constant b = 20")):
        mine = runs is yours
        rows.append({"arm": arm, **summarise(runs), "seeds ahead of (b)": c["first ahead"] if mine else "-",
                     "tied seeds": c["ties"] if mine else "-",
                     "median difference to (b)": c["median difference"] if mine else "-",
                     "paired p (sign-flip)": c["p"] if mine else "-"})
    return rows


def own_seed_rows(yours: Runs, reference: Runs, seeds: Sequence[int] = OWN_SEEDS,
                  label: str = "your baseline") -> list[dict[str, Any]]:
    """The student's own experiment seed by seed (``seed_rows``): each arm's test rewards on each seed."""
    return seed_rows({label: yours, "(b) constant b = 20": reference}, seeds)


def test_rewards_rows(results: Mapping[str, Runs] | None = None, before: Runs | None = None) -> list[dict[str, Any]]:
    """One row per variant: our test reward over seeds (``summarise``), beside the course's single-run reports.

    The first row is the policy before training (``untrained``), the level to beat.
    """
    results = dict(results if results is not None else variants())
    results = {"untrained": before if before is not None else untrained(), **results}
    rows = []
    for v, label in {**labels("untrained"), **labels("variants")}.items():
        row: dict[str, Any] = {"variant": label, **summarise(results[v])}
        for report, numbers in COURSE_REPORTS.items():
            row[report] = numbers.get(v, "-")
        rows.append(row)
    return rows


def lr_arm(variant: str, lr: float) -> str:
    """The label of one (variant, learning rate) cell of the sweep (``variant`` as in ``VARIANTS``)."""
    return _lr_label(VARIANTS[variant], lr)


def best_lrs(sweep: Mapping[str, Mapping[float, Runs]]) -> dict[str, tuple[float, bool]]:
    """Each variant's best learning rate by the median test reward over the seeds (a tie: the smaller rate), and
    whether the sweep brackets it (a rate on either side of it was tried): {variant: (rate, inside)}."""
    out = {}
    for v, by_lr in sweep.items():
        lrs = sorted(by_lr)
        best = max(lrs, key=lambda lr: (float(np.median(test_rewards(by_lr[lr]))), -lr))
        out[v] = (best, lrs[0] < best < lrs[-1])
    return out


def lr_sweep_rows(sweep: Mapping[str, Mapping[float, Runs]] | None = None) -> list[dict[str, Any]]:
    """One row per (variant, lr): test reward over seeds, the median over seeds of each run's median
    policy-gradient norm, the variant's best rate by the median and whether the sweep brackets it (``best_lrs``)."""
    sweep = sweep if sweep is not None else lr_sweep()
    best = best_lrs(sweep)
    rows = []
    for v, by_lr in sweep.items():
        for lr, runs in by_lr.items():
            gn = float(np.median([grad_norm(r)["median grad norm"] for r in runs]))
            rows.append({"variant": VARIANTS[v], "lr": f"{lr:g}", "arm": lr_arm(v, lr), **summarise(runs),
                         "median grad norm": gn, "best lr of the variant (median)": f"{best[v][0]:g}",
                         "best lr inside the grid": "yes" if best[v][1] else "no"})
    return rows


def lr_sweep_fast_vs_full(sweep: Mapping[str, Mapping[float, Runs]]) -> list[Markdown]:
    """One note per learning rate: does this run order the variants at that rate as the committed full run does?

    ``plotting.order_note`` on the sweep's median test rewards at each rate (``fast_vs_full`` keys rows by one
    column, and the committed ``02_lr_sweep`` keys a cell by two (``variant`` and ``lr``), so each rate's rows are
    matched through ``arm`` (``lr_arm``); on a table without it, through the two). A rate the committed table has
    no row of gets a note that says so; a rate it has some variants of, a KeyError."""
    rows = {r.get("arm") or _lr_label(r["variant"], float(r["lr"])): r for r in plotting.read_full_run("02_lr_sweep")}
    lrs = sorted({lr for by_lr in sweep.values() for lr in by_lr})
    notes = []
    for lr in lrs:
        missing = [lr_arm(v, lr) for v in sweep if lr_arm(v, lr) not in rows]
        if len(missing) == len(sweep):  # a rate the committed run did not try: say so, compare nothing
            notes.append(Markdown(f"The committed full run (`figures/02_lr_sweep.csv`) has no run at lr = {lr:g}: "
                                  "nothing to compare this run's order of the variants with."))
            continue
        if missing:
            raise KeyError(f"figures/02_lr_sweep.csv has no row for {', '.join(missing)}")
        fast = {VARIANTS[v]: float(np.median(test_rewards(by_lr[lr]))) for v, by_lr in sweep.items()}
        full = {VARIANTS[v]: float(rows[lr_arm(v, lr)]["median"]) for v in sweep}
        notes.append(plotting.order_note(fast, full, "02_lr_sweep", "median", f"variants at lr = {lr:g}"))
    return notes


def centre_scale_rows(grid: Mapping[tuple[str, bool], Runs] | None = None) -> list[dict[str, Any]]:
    """One row per cell of the centre/scale grid."""
    grid = grid if grid is not None else centre_and_scale()
    return [{"centre": c, "divided by std G": "yes" if s else "no", "baseline": CENTRE_SCALE[(c, s)],
             "arm": _cell_label((c, s)), **summarise(runs)} for (c, s), runs in grid.items()]


def baseline_sweep_rows(sweep: Mapping[float, Runs] | None = None) -> list[dict[str, Any]]:
    """One row per b of the sweep: test reward over the seeds, and which b the rule picks (``b_pick``)."""
    sweep = sweep if sweep is not None else baseline_sweep()
    pick = b_pick(sweep)
    return [{"b": bv, "arm": _b_label(bv), **summarise(runs), "picked for the fresh seeds": "yes" if bv == pick else
             "no"} for bv, runs in sweep.items()]


def b_choice_rows(choice: Mapping[float, Runs]) -> list[dict[str, Any]]:
    """b = 20 and the b sweep's pick on the fresh seeds: test reward over the seeds of each."""
    return [{"b": bv, "arm": _b_label(bv), **summarise(runs)} for bv, runs in choice.items()]


# ------------------------------------------------- the weights real episodes get
@lru_cache(maxsize=1024)
def _returns_of_length(T: int, gamma: float) -> np.ndarray:
    out = discounted_returns(np.ones(T), gamma)
    out.setflags(write=False)
    return out


def episode_weights_of_lengths(
    lengths: Sequence[int], baseline: str, gamma: float = 0.98, b: float = 20.0
) -> np.ndarray:
    """The weights w_t every step of episodes of these lengths got (all steps, concatenated).

    Exact for this env: the reward is 1 on every step (the failing step included),
    so G_t depends only on the episode's length T and on t.
    """
    if baseline == "value":
        raise ValueError("the value baseline's weights depend on V(S_t), not only on the episode's length")
    parts = [episode_weights(_returns_of_length(int(T), gamma), baseline, b) for T in lengths]
    return np.concatenate(parts) if parts else np.array([])


def negative_fraction(lengths: np.ndarray, baseline: str, gamma: float = 0.98, b: float = 20.0) -> np.ndarray:
    """For each episode length T, the fraction of the episode's steps with w_t < 0 (actions made less likely)."""
    return np.array([np.mean(episode_weights_of_lengths([T], baseline, gamma, b) < -1e-9) for T in lengths])


# --------------------------------------------------------------------- figures
def episode_weights_figure(G: np.ndarray, b: float = 20.0) -> Figure:
    """One episode's weights against t: G_t and G_t - b (left), the normalised returns (right)."""
    G = np.asarray(G, dtype=np.float64)
    if G.ndim != 1 or len(G) < 2:
        raise ValueError(f"G must be the returns of one episode of at least 2 steps, shape (T,), got {G.shape}")
    t = np.arange(len(G))
    every = max(len(G) // 8, 1)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 3.4))
    for i, (y, label) in enumerate([(G, "(a) G_t"), (G - b, f"(b) G_t - {b:g}")]):
        s = plotting.style(i)
        ax.plot(t, y, color=s["color"], ls=s["linestyle"], marker=s["marker"], markevery=every, ms=4, label=label)
    ax.axhline(0, color="0.3", lw=0.8)
    ax.set(xlabel="step t of the episode", ylabel="weight w_t", title=f"one episode of T = {len(G)} steps")
    ax.legend(fontsize=8)
    s = plotting.style(2)
    w = episode_weights(G, "normalised")
    ax2.plot(t, w, color=s["color"], ls=s["linestyle"], marker=s["marker"], markevery=every, ms=4,
             label="(c) (G_t - mean G) / std G")
    ax2.axhspan(-1, 1, color="0.5", alpha=0.15, lw=0, label="[-1, 1]")
    ax2.axhline(0, color="0.3", lw=0.8)
    ax2.set(xlabel="step t of the episode", ylabel="weight w_t", title="the same episode, normalised")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    return fig


def test_axis_label(runs: Runs) -> str:
    """The test reward's axis label, with the number of deterministic test episodes these runs were tested on."""
    n = {len(r.test_returns) for r in runs}
    if len(n) != 1:
        raise ValueError(f"the runs were tested on different numbers of episodes: {sorted(n)}")
    episodes = n.pop()
    return f"test reward ({episodes} deterministic episode{'' if episodes == 1 else 's'})"


def _median_title(runs: Runs) -> str:
    s = summarise(runs)
    return (f"test reward median {s['median']:.1f} [{s['median CI low']:.0f}, {s['median CI high']:.0f}] "
            f"({s['median CI coverage']:.1%} interval, {s['n']} seeds)\nmean ± std {s['mean']:.1f} ± {s['std']:.1f}")


def variant_figure(variant: str, results: Mapping[str, Runs] | None = None) -> Figure:
    """One variant's learning curve over seeds, the course's test reward in the title (the report's Fig. 1-3)."""
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {list(VARIANTS)}, got {variant!r}")
    results = results if results is not None else variants()
    runs = results[variant]
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    n = min(len(r.returns) for r in runs)
    ys = np.array([plotting.running_mean(r.returns[:n], 100) for r in runs])
    plotting.band(ax, np.arange(1, n + 1), ys, VARIANTS[variant], list(VARIANTS).index(variant),  # its style
                  centre="median")
    ax.set(xlabel="training episode", ylabel="training return (100-episode running mean)", ylim=(0, 510))
    ax.legend(fontsize=8)
    course = COURSE_REPORTS["course report (1000 ep)"].get(variant)
    ax.set_title(f"{VARIANTS[variant]}: {_median_title(runs)}"
                 + (f"; course report, one run: {course}" if course else ""), fontsize=9)
    fig.tight_layout()
    return fig


def fig_no_baseline() -> Figure:
    """The course report's Figure 1 (no baseline), over several seeds."""
    return variant_figure("none")


def fig_constant_baseline() -> Figure:
    """The course report's Figure 2 (b = 20), over several seeds."""
    return variant_figure("constant")


def fig_normalised() -> Figure:
    """The course report's Figure 3 (normalised returns), over several seeds."""
    return variant_figure("normalised")


def fig_value_baseline() -> Figure:
    """The learned state-value baseline, over several seeds."""
    return variant_figure("value")


MEDIAN_BARS = "bars: median and its order-statistic interval"
"""How the strips' error bars read (``_strip``): the median over the seeds and ``stats.median_ci``'s interval."""


def _median_bar(values: np.ndarray) -> tuple[float, list[list[float]]]:
    """The median of ``values`` and its ``stats.median_ci`` interval as matplotlib's asymmetric ``yerr``."""
    med = float(np.median(values))
    lo, hi, _ = stats.median_ci(values)
    return med, [[med - lo], [hi - med]]


def _strip(ax: Axes, x: float, values: np.ndarray, i: int, label: str | None, width: float = 0.12) -> None:
    """Each seed as a dot (spread sideways) and the median with its order-statistic interval as an error bar at
    ``x`` (``MEDIAN_BARS``)."""
    s = plotting.style(i)
    jitter = np.linspace(-width, width, len(values)) if len(values) > 1 else np.zeros(1)
    ax.scatter(x + jitter, values, s=14, color=s["color"], marker=s["marker"], alpha=0.55, lw=0)
    med, err = _median_bar(values)
    ax.errorbar([x], [med], yerr=err, color=s["color"], marker=s["marker"], ms=8, capsize=5, lw=2,
                mfc="white", label=label)


def fig_variants() -> Figure:
    """All four variants: learning curves, and test rewards per seed beside the course's single runs."""
    results = variants()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 4.2), gridspec_kw={"width_ratios": [1.35, 1]})
    plotting.learning_curves(ax, {VARIANTS[v]: [r.returns for r in runs] for v, runs in results.items()},
                             centre="median")
    ax.set(ylabel="training return (100-episode running mean)",
           title="learning curves (median and interquartile band over seeds)")
    for i, runs in enumerate(results.values()):
        _strip(ax2, i, test_rewards(runs), i, None)
    report_markers = ["x", "+", "1", "4", "*"]
    for j, (report, numbers) in enumerate(COURSE_REPORTS.items()):
        xs, ys = [], []
        for i, v in enumerate(VARIANTS):
            if v in numbers:
                xs.append(i + 0.3)
                ys.append(float(numbers[v].lstrip("~")))
        ax2.scatter(xs, ys, marker=report_markers[j], s=45, color="0.25", lw=1.2, label=report)
    u = summarise(untrained())
    ax2.axhspan(u["median CI low"], u["median CI high"], color="0.6", alpha=0.25, lw=0)
    ax2.axhline(u["median"], color="0.4", ls=":", lw=1.5, label=f"{UNTRAINED_LABEL}, median and its interval")
    ax2.set_xticks(range(len(VARIANT_ARMS)), [a.short for a in VARIANT_ARMS], fontsize=8)
    coverage = summarise(next(iter(results.values())))["median CI coverage"]
    ax2.set(xlabel="variant", ylabel=test_axis_label(results["none"]), ylim=plotting.RETURN_YLIM,
            title=f"test reward: our seeds (dots) and the course's single runs (grey)\n{MEDIAN_BARS} "
                  f"({coverage:.1%} coverage)")
    ax2.title.set_fontsize(9)
    ax2.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


def _lr_axis(ax: Axes, sweep: Mapping[str, Mapping[float, Runs]]) -> None:
    for i, (v, by_lr) in enumerate(sweep.items()):
        lrs = np.array(sorted(by_lr))
        bars = [_median_bar(test_rewards(by_lr[lr])) for lr in lrs]
        medians = np.array([m for m, _ in bars])
        err = np.array([[e[0][0] for _, e in bars], [e[1][0] for _, e in bars]])
        s = plotting.style(i)
        offset = 1.0 + 0.06 * (i - 1.5)  # side by side on the log axis
        for lr in lrs:
            t = test_rewards(by_lr[lr])
            ax.scatter(np.full(len(t), lr * offset), t, s=10, color=s["color"], marker=s["marker"], alpha=0.45, lw=0)
        ax.errorbar(lrs * offset, medians, yerr=err, color=s["color"], ls=s["linestyle"], marker=s["marker"],
                    capsize=4, lw=1.6, ms=6, mfc="white", label=f"{VARIANTS[v]} (n={len(by_lr[lrs[0]])})")
    ax.set_xscale("log")
    first = next(iter(next(iter(sweep.values())).values()))
    ax.set(xlabel="Adam learning rate", ylabel=test_axis_label(first), ylim=plotting.RETURN_YLIM,
           title=f"test reward against the learning rate (dots: seeds; {MEDIAN_BARS})")
    ax.set_xticks(list(LRS), [f"{lr:g}" for lr in LRS])
    ax.legend(fontsize=7)


def fig_lr_sweep() -> Figure:
    """Test reward against the learning rate per variant, and the gradient norms at the template's lr."""
    sweep = lr_sweep()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 4.2))
    _lr_axis(ax, sweep)
    for i, (v, by_lr) in enumerate(sweep.items()):
        runs = by_lr[5e-3] if 5e-3 in by_lr else next(iter(by_lr.values()))
        n = min(len(r.extras["grad_norms"]) for r in runs)
        ys = np.array([plotting.running_mean(r.extras["grad_norms"][:n], 100) for r in runs])
        plotting.band(ax2, np.arange(1, n + 1), ys, VARIANTS[v], i, seeds=False)
    ax2.set_yscale("log")
    ax2.set(xlabel="training episode", ylabel="‖∇θ loss‖ before Adam (100-episode running mean)",
            title="size of the policy gradient at lr = 5e-3")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    return fig


def fig_centre_scale() -> Figure:
    """Normalisation taken apart: where the zero of w_t is matters, the scale of w_t much less."""
    grid = centre_and_scale()
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for j, scaled in enumerate((False, True)):
        label = "w = G - centre" if not scaled else "w = (G - centre) / std G"
        for i, c in enumerate(CENTRES):
            _strip(ax, i + (0.18 if scaled else -0.18), test_rewards(grid[(c, scaled)]), j, label if i == 0 else None,
                   width=0.07)
    ax.set_xticks(range(len(CENTRES)), ["centre 0\n(no baseline / G/std)", "centre b = 20\n(course (b))",
                                        "centre = episode mean\n(course (c) when / std)"], fontsize=8)
    n = len(next(iter(grid.values())))
    ax.set(xlabel="centre of the weights (what is subtracted from G_t)",
           ylabel=test_axis_label(next(iter(grid.values()))), ylim=plotting.RETURN_YLIM,
           title=f"same update scale, different centre (dots: seeds, n={n}; {MEDIAN_BARS})")
    ax.title.set_fontsize(10)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig


def fig_baseline_sweep() -> Figure:
    """The constant baseline b from 0 to 40, against the return-to-go the b = 20 runs saw and the learned V(s)."""
    sweep = baseline_sweep()
    main = variants()
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    bs = np.array(sorted(sweep))
    for k, bv in enumerate(bs):
        _strip(ax, bv, test_rewards(sweep[bv]), 1, "constant b" if k == 0 else None, width=1.2)
    medians = [float(np.median(test_rewards(sweep[bv]))) for bv in bs]
    ax.plot(bs, medians, color=plotting.style(1)["color"], ls="--", lw=1)
    G = np.concatenate([episode_weights_of_lengths(r.lengths, "none") for r in main["constant"]])
    ax.axvline(G.mean(), color="0.3", ls=":", lw=1.5, label=f"mean G_t the b = 20 runs saw ({G.mean():.0f})")
    v = summarise(main["value"])
    s3 = plotting.style(3)
    ax.axhspan(v["median CI low"], v["median CI high"], color=s3["color"], alpha=0.12, lw=0)
    ax.axhline(v["median"], color=s3["color"], ls=s3["linestyle"],
               label=f"{VARIANTS['value']} (median and its interval, {v['n']} seeds)")
    ax.set(xlabel="constant baseline b (b = 0: no baseline)", ylabel=test_axis_label(sweep[bs[0]]),
           ylim=plotting.RETURN_YLIM, title=f"choosing b (n={len(sweep[bs[0]])} seeds per b; {MEDIAN_BARS})")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig


def fig_normalised_returns() -> Figure:
    """The weights real episodes got: normalised returns (not confined to [-1, 1]) against G_t - 20."""
    main = variants()
    w_norm = np.concatenate([episode_weights_of_lengths(r.lengths, "normalised") for r in main["normalised"]])
    w_b20 = np.concatenate([episode_weights_of_lengths(r.lengths, "constant") for r in main["constant"]])
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.9))
    ax = axes[0]
    ax.hist(w_norm, bins=80, color=plotting.style(2)["color"], alpha=0.8)
    ax.axvspan(-1, 1, color="0.5", alpha=0.15, lw=0, label="[-1, 1]")
    outside = np.mean(np.abs(w_norm) > 1)
    ax.set(xlabel="normalised return (G_t - mean G) / std G", ylabel="number of steps",
           title=f"(c): {outside:.0%} of the steps fall outside [-1, 1]\n(range {w_norm.min():.1f} to "
                 f"{w_norm.max():.1f})")
    ax.legend(fontsize=8)
    ax = axes[1]
    ax.hist(w_b20, bins=np.arange(-20.0, 32.5, 2.5), color=plotting.style(1)["color"], alpha=0.8)
    ax.axvline(0, color="0.2", lw=1)
    ax.set(xlabel="G_t - 20", ylabel="number of steps",
           title=f"(b): {np.mean(w_b20 < 0):.0%} of the steps get w < 0\n(range {w_b20.min():.1f} to "
                 f"{w_b20.max():.1f})")
    for a in axes[:2]:
        a.title.set_fontsize(9)
    ax = axes[2]
    T = np.arange(2, 501)
    for i, (name, label) in enumerate([("none", VARIANTS["none"]), ("constant", VARIANTS["constant"]),
                                       ("normalised", VARIANTS["normalised"])]):
        s = plotting.style(i)
        ax.plot(T, negative_fraction(T, name), color=s["color"], ls=s["linestyle"], marker=s["marker"],
                markevery=60, ms=4, label=label)
    ax.set(xlabel="episode length T (steps)", ylabel="fraction of the episode's steps with w_t < 0",
           title="which actions an episode discourages", ylim=(-0.03, 1.03))
    ax.title.set_fontsize(9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------- tables
def table_test_rewards() -> list[dict[str, Any]]:
    """Our test reward per variant and of the untrained policy over the seeds (``summarise``), the course's
    single-run reports, and the means of the two halves of the seeds."""
    b = default_budget()
    results = {"untrained": untrained(b), **variants(b)}
    rows = test_rewards_rows({v: results[v] for v in VARIANTS}, results["untrained"])
    return [{**row, **halves(runs)} for row, runs in zip(rows, results.values(), strict=True)]


def table_test_rewards_seeds() -> list[dict[str, Any]]:
    """``02_test_rewards`` seed by seed: the untrained policy's and every variant's test rewards."""
    b = default_budget()
    by_arm = {UNTRAINED_LABEL: untrained(b), **{VARIANTS[v]: runs for v, runs in variants(b).items()}}
    return seed_rows(by_arm, b.seeds)


def table_lr_sweep() -> list[dict[str, Any]]:
    """Test reward per variant and learning rate over the sweep's seeds, with the median gradient norm and each
    variant's best rate (``lr_sweep_rows``)."""
    return lr_sweep_rows(lr_sweep())


def table_lr_sweep_seeds() -> list[dict[str, Any]]:
    """``02_lr_sweep`` seed by seed, with each run's median gradient norm."""
    b = default_budget()
    sweep = lr_sweep(b)
    return seed_rows({lr_arm(v, lr): runs for v, by_lr in sweep.items() for lr, runs in by_lr.items()}, b.lr_seeds,
                     extra=grad_norm)


def table_centre_scale() -> list[dict[str, Any]]:
    """Test reward of each (centre, scale) cell over the seeds."""
    return centre_scale_rows(centre_and_scale())


def table_centre_scale_seeds() -> list[dict[str, Any]]:
    """``02_centre_scale`` seed by seed."""
    b = default_budget()
    return seed_rows({_cell_label(cell): runs for cell, runs in centre_and_scale(b).items()}, b.seeds)


def table_baseline_sweep() -> list[dict[str, Any]]:
    """Test reward of each constant b of the sweep over its seeds, and the b the rule picks (``b_pick``)."""
    return baseline_sweep_rows(baseline_sweep())


def table_baseline_sweep_seeds() -> list[dict[str, Any]]:
    """``02_baseline_sweep`` seed by seed."""
    b = default_budget()
    return seed_rows({_b_label(bv): runs for bv, runs in baseline_sweep(b).items()}, b.b_seeds)


def table_b_choice() -> list[dict[str, Any]]:
    """b = 20 and the b sweep's pick on the fresh seeds (``b_choice``; the paired test is in ``02_seed_pairs``)."""
    return b_choice_rows(b_choice())


def table_b_choice_seeds() -> list[dict[str, Any]]:
    """``02_b_choice`` seed by seed."""
    b = default_budget()
    return seed_rows({_b_label(bv): runs for bv, runs in b_choice(b).items()}, b.pick_seeds)


def _worked_example() -> tuple[Runs, Runs, str]:
    b = default_budget()
    (example,) = [a for a in arms("own") if a.key == "worked example"]
    return own_baseline(WORKED_EXAMPLE, b), own_reference(b), example.label


def table_own_baseline() -> list[dict[str, Any]]:
    """The worked example of the student's own experiment (``WORKED_EXAMPLE``, b = 30) against (b) on its seeds."""
    yours, reference, label = _worked_example()
    return own_baseline_rows(yours, reference, label=label)


def table_own_baseline_seeds() -> list[dict[str, Any]]:
    """``02_own_baseline`` seed by seed."""
    yours, reference, label = _worked_example()
    return own_seed_rows(yours, reference, label=label)


def table_seed_pairs() -> list[dict[str, Any]]:
    """The notebook's ten paired comparisons with Holm's correction over them (``seed_pair_rows``)."""
    return seed_pair_rows()


FIGURES: dict[str, Callable[[], Figure]] = {
    "02_no_baseline": fig_no_baseline,
    "02_constant_baseline": fig_constant_baseline,
    "02_normalised": fig_normalised,
    "02_value_baseline": fig_value_baseline,
    "02_variants": fig_variants,
    "02_lr_sweep": fig_lr_sweep,
    "02_centre_scale": fig_centre_scale,
    "02_baseline_sweep": fig_baseline_sweep,
    "02_normalised_returns": fig_normalised_returns,
}
"""The report's figures of this notebook: name -> function drawing it."""
TABLES: dict[str, Callable[[], list[dict[str, Any]]]] = {
    "02_test_rewards": table_test_rewards,
    "02_test_rewards_seeds": table_test_rewards_seeds,
    "02_lr_sweep": table_lr_sweep,
    "02_lr_sweep_seeds": table_lr_sweep_seeds,
    "02_centre_scale": table_centre_scale,
    "02_centre_scale_seeds": table_centre_scale_seeds,
    "02_baseline_sweep": table_baseline_sweep,
    "02_baseline_sweep_seeds": table_baseline_sweep_seeds,
    "02_b_choice": table_b_choice,
    "02_b_choice_seeds": table_b_choice_seeds,
    "02_seed_pairs": table_seed_pairs,
    "02_own_baseline": table_own_baseline,
    "02_own_baseline_seeds": table_own_baseline_seeds,
}
"""The report's tables of this notebook: name -> function returning its rows."""


CLAIMS: tuple[Claim, ...] = (
    Claim(id="constant_beats_normalised", notebook="02",
          statement="(b) b = 20 tests higher than (c) normalised returns (section 5)",
          table="02_test_rewards_seeds", metric="test reward",
          first="(b) constant b = 20", second="(c) normalised returns"),
    Claim(id="constant_beats_none", notebook="02",
          statement="(b) b = 20 tests higher than (a) no baseline (section 5)",
          table="02_test_rewards_seeds", metric="test reward",
          first="(b) constant b = 20", second="(a) no baseline"),
    Claim(id="value_beats_constant", notebook="02",
          statement="(d) the learned V(s) baseline tests higher than (b) b = 20 (section 5)",
          table="02_test_rewards_seeds", metric="test reward",
          first="(d) learned V(s)", second="(b) constant b = 20"),
    Claim(id="none_vs_normalised_unsettled", notebook="02",
          statement="the seeds do not settle (a) no baseline against (c) normalised returns (section 5)",
          table="02_test_rewards_seeds", metric="test reward",
          first="(a) no baseline", second="(c) normalised returns", unsettled=True),
    Claim(id="scaled_b20_beats_normalised", notebook="02",
          statement="(G - 20) / std G tests higher than normalised returns, (G - mean G) / std G: with the same "
                    "per-episode scale, the centre b = 20 beats the episode's mean (section 6.3)",
          table="02_centre_scale_seeds", metric="test reward",
          first="centre b = 20, / std G", second="centre episode mean, / std G"),
    Claim(id="b20_scale_unsettled", notebook="02",
          statement="the seeds do not settle G - 20 against (G - 20) / std G: dividing by the episode's std makes "
                    "no difference they can tell (section 6.3)",
          table="02_centre_scale_seeds", metric="test reward",
          first="centre b = 20", second="centre b = 20, / std G", unsettled=True),
    Claim(id="b20_beats_centred", notebook="02",
          statement="G - 20 tests higher than G - mean G, unscaled: the centre b = 20 beats the episode's mean "
                    "(section 6.3)",
          table="02_centre_scale_seeds", metric="test reward",
          first="centre b = 20", second="centre episode mean"),
    Claim(id="b_pick_unsettled", notebook="02",
          statement="on the fresh seeds 30-39 the seeds do not settle the b sweep's pick, b = 30, against b = 20 "
                    "(section 6.4)",
          table="02_b_choice_seeds", metric="test reward",
          first="b = 30", second="b = 20", unsettled=True),
)
"""The comparisons the notebook's prose ranks or says are not settled, each paired on the seeds its arms share: the
rows of ``02_seed_pairs`` whose arms are rows of a per-seed table (its two pooled comparisons average cells seed by
seed, which no per-seed table holds; the prose reads them from ``02_seed_pairs``, Holm over its ten tests)."""
