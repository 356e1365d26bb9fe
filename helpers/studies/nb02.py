"""Notebook 02's studies: REINFORCE on the continuous CartPole, four baselines, several seeds.

Every run is ``helpers.reinforce.train`` with the course template's settings
(``ReinforceConfig()``: 4-64-1 ReLU, N(0, 1) weights, sigma^2 = 5, Adam 5e-3,
gamma = 0.98, the mean loss, the 100-episode deterministic test); only what
each study names changes. Budgets come from ``helpers.config.budget`` (full:
10 seeds x 1000 episodes, fast: 2 seeds x 80 episodes, 20 test episodes).

* ``variants``: the course's Task 1, (a) no baseline, (b) b = 20, (c) normalised
  returns, plus (d) a learned V(s);
* ``lr_sweep``: each variant at three learning rates (is (b) > (c) a matter of
  step size?), with the gradient norms each run recorded;
* ``centre_and_scale``: normalisation taken apart, w = (G - centre) / scale with
  centre in {0, b = 20, the episode's mean} and scale in {1, the episode's std};
* ``baseline_sweep``: the constant baseline b from 0 to 40;
* ``own_baseline``: a baseline the student chooses, against (b) on seeds of its own (``OWN_SEEDS``).

The tables carry every seed's test reward (columns ``seed 0``, ``seed 1``, ...), so that each statistic of the
notebook can be recomputed from them, and ``02_seed_pairs`` holds the paired comparisons of sections 5 and 6.3.

Every study goes through the cached runner under one cache name, so a run
shared by two studies (the main runs are the lr = 5e-3 column of the sweep and
two cells of the centre/scale grid) is trained once.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any, TypeVar

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from helpers import plotting, stats
from helpers.config import budget
from helpers.experiments import mean_and_spread, run
from helpers.reinforce import ReinforceConfig, episode_weights, train
from helpers.results import TrainResult
from helpers.returns import discounted_returns
from helpers.stats import paired, superiority

K = TypeVar("K", bound=Hashable)
Runs = list[TrainResult]
"""The results of one config over the seeds (``train``'s)."""

CACHE_NAME = "nb02"

VARIANTS: dict[str, str] = {
    "none": "(a) no baseline",
    "constant": "(b) constant b = 20",
    "normalised": "(c) normalised returns",
    "value": "(d) learned V(s)",
}
"""The baselines of the course's Task 1, plus the learned state value; labels as in the figures."""

LRS: tuple[float, ...] = (1e-3, 5e-3, 2e-2)
"""Adam learning rates of the sweep (the template's 5e-3 in the middle)."""

BASELINE_VALUES: tuple[float, ...] = (0.0, 10.0, 20.0, 30.0, 40.0)
"""The constant baselines of the b sweep (b = 0 is the no-baseline run: the same weights)."""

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

OWN_SEEDS: tuple[int, ...] = (5, 6, 7, 8, 9)
"""Seeds of the student's own experiment: the ones neither sweep of section 6 used (run seeds are 0-9,
``helpers.seeds``), so that a b chosen from the b sweep is tested on seeds the sweep did not see. Section 5's main
runs did use them: (b) here is b = 20 on the same seeds (in the full mode, the very same runs)."""

WORKED_EXAMPLE: dict[str, Any] = {"baseline": "constant", "baseline_value": 30.0}
"""The solved notebook's choice for the student's own experiment: b = 30, the other end of the range where the b
sweep peaked."""

OWN_CHOICE_KEYS: frozenset[str] = frozenset({"baseline", "baseline_value", "value_lr"})
"""What the student's own experiment may change in the template's config."""


@dataclass(frozen=True)
class Budget:
    """How much every study of the notebook trains."""

    episodes: int
    """Training episodes per run."""
    seeds: tuple[int, ...]
    """Seeds of the main runs (the four variants) and of the centre/scale grid."""
    test_episodes: int
    """Deterministic test episodes after training (the course: 100)."""
    lr_seeds: tuple[int, ...] = (0, 1)
    """Seeds of the learning-rate sweep (the first main seeds: its lr = 5e-3 column is the main runs)."""
    b_seeds: tuple[int, ...] = (0, 1)
    """Seeds of the sweep over the constant b (the first main seeds: b = 0 and b = 20 are the main runs)."""
    own_episodes: int = 300
    """Training episodes per run of the student's own experiment (``own_baseline``)."""


def default_budget() -> Budget:
    """Full: 10 seeds x 1000 episodes, the course's 100 test episodes; the lr sweep on the first 3 seeds, the b
    sweep on the first 5; the student's own experiment 1000 episodes. Fast: 2 seeds x 80 episodes, 20 test
    episodes; the student's own experiment 300 episodes (enough to learn a little, in a few minutes)."""
    return budget(
        fast=Budget(80, (0, 1), 20, lr_seeds=(0, 1), b_seeds=(0, 1), own_episodes=300),
        full=Budget(1000, tuple(range(10)), 100, lr_seeds=(0, 1, 2), b_seeds=tuple(range(5)), own_episodes=1000),
    )


def config(baseline: str = "none", b: Budget | None = None, **changes: Any) -> ReinforceConfig:
    """The course template's config with ``baseline``, the budget's episodes and any ``changes``."""
    b = b or default_budget()
    settings = {"episodes": b.episodes, "test_episodes": b.test_episodes, **changes}
    return replace(ReinforceConfig(), baseline=baseline, **settings)


def run_grid(configs: Mapping[K, ReinforceConfig], seeds: Sequence[int], progress: bool = True) -> dict[K, Runs]:
    """``train`` for every config and seed through the cached runner; {key: [result per seed]}."""
    keys = list(configs)
    results = run(train, [configs[k] for k in keys], seeds=list(seeds), name=CACHE_NAME, progress=progress,
                  parse=TrainResult.from_dict)
    return dict(zip(keys, results, strict=True))


# ------------------------------------------------------------------ the studies
def variants(b: Budget | None = None) -> dict[str, Runs]:
    """The course's Task 1 and the value baseline: {variant: runs over the seeds}."""
    b = b or default_budget()
    return run_grid({v: config(v, b) for v in VARIANTS}, b.seeds)


def untrained(b: Budget | None = None) -> Runs:
    """The reference point: the course's test of the template's policy after a single update, on every seed."""
    b = b or default_budget()
    return run_grid({"untrained": config("none", b, episodes=1)}, b.seeds)["untrained"]


def lr_sweep(b: Budget | None = None, lrs: Sequence[float] = LRS) -> dict[str, dict[float, Runs]]:
    """Each variant at each learning rate: {variant: {lr: runs}} (the template's lr is the main run)."""
    b = b or default_budget()
    grid = run_grid({(v, lr): config(v, b, lr=lr) for v in VARIANTS for lr in lrs}, b.lr_seeds)
    return {v: {lr: grid[(v, lr)] for lr in lrs} for v in VARIANTS}


def centre_and_scale(b: Budget | None = None) -> dict[tuple[str, bool], Runs]:
    """w = (G - centre) / scale for the three centres, unscaled and divided by the episode's std."""
    b = b or default_budget()
    return run_grid({key: config(name, b) for key, name in CENTRE_SCALE.items()}, b.seeds)


def baseline_sweep(b: Budget | None = None, values: Sequence[float] = BASELINE_VALUES) -> dict[float, Runs]:
    """The constant baseline at each b: {b: runs} (b = 0 reuses the no-baseline runs, the same weights)."""
    b = b or default_budget()
    cfgs = {v: config("none", b) if v == 0 else config("constant", b, baseline_value=float(v)) for v in values}
    return run_grid(cfgs, b.b_seeds)


def own_reference(b: Budget | None = None, seeds: Sequence[int] = OWN_SEEDS) -> Runs:
    """(b), b = 20, on the seeds of the student's own experiment, trained for the budget's ``own_episodes``."""
    b = b or default_budget()
    return run_grid({"(b)": config("constant", b, episodes=b.own_episodes)}, seeds)["(b)"]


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
    changes = {k: v for k, v in choice.items() if k != "baseline"}
    mine = config(choice["baseline"], b, **{**changes, "episodes": b.own_episodes})
    return run_grid({"yours": mine}, seeds)["yours"]


# ------------------------------------------------------------------ summaries
def test_rewards(runs: Runs) -> np.ndarray:
    """The course's test reward (mean of the deterministic test episodes) of each seed."""
    return np.array([r.test_return for r in runs], dtype=np.float64)


def summarise(runs: Runs) -> dict[str, float | int]:
    """The test reward over the seeds: mean, sample std, n, min and max (the course reads mean ± std), then
    the median and the IQM with its 95% bootstrap interval (``helpers.stats.summarise``), robust to the seeds
    that do not learn."""
    t = test_rewards(runs)
    m, s = mean_and_spread(t)
    robust = stats.summarise(t)
    return {"mean": m, "std": s, "n": len(t), "min": float(t.min()), "max": float(t.max()),
            "median": robust["median"], "iqm": robust["iqm"], "iqm_ci95_low": robust["iqm_lo"],
            "iqm_ci95_high": robust["iqm_hi"]}


def per_seed(runs: Runs, seeds: Sequence[int]) -> dict[str, float]:
    """Every seed's test reward, one column per seed (``seed 0``, ``seed 1``, ...): the tables carry them, so that
    every statistic of the notebook can be recomputed from the committed results."""
    t = test_rewards(runs)
    if len(t) != len(seeds):
        raise ValueError(f"{len(t)} runs for {len(seeds)} seeds: give the seeds the runs were trained on, in order")
    return {f"seed {s}": float(v) for s, v in zip(seeds, t, strict=True)}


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
    noise and the test starts): the number of seeds where ``x`` is ahead, the ties, and the exact two-sided
    sign-flip p-value of the mean per-seed difference ``x_i - y_i`` (``helpers.stats.paired``)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if x.ndim != 1 or x.shape != y.shape or len(x) == 0:
        raise ValueError(f"a paired comparison needs two 1-d arrays of the same seeds, got shapes {x.shape}, {y.shape}")
    res = paired(y, x)  # x - y seed by seed
    return {"seeds": res.n, "first ahead": res.ahead, "ties": res.ties, "p": res.p}


PAIRED_DESIGN = "paired: the same seeds"
"""The design of every comparison of ``seed_pair_rows``: both arms trained on each seed."""


def comparison_row(section: str, first: str, second: str, x: np.ndarray, y: np.ndarray) -> dict[str, Any]:
    """One comparison of two arms on the same seeds: the paired test, and the share of seed pairs (all n x n
    pairs of seeds, as if the seeds were disjoint) with its exact Mann-Whitney p-value (``superiority``)."""
    pair = paired_comparison(x, y)
    share, p_mw = superiority(x, y)
    return {"comparison": f"{first} vs {second}", "section": section, "design": PAIRED_DESIGN,
            "n seeds": pair["seeds"], "seeds where the first is ahead": pair["first ahead"],
            "tied seeds": pair["ties"], "sign-flip p (exact, paired)": pair["p"],
            "share of seed pairs the first wins": share, "Mann-Whitney p (exact, as if unpaired)": p_mw}


def _cell_label(cell: tuple[str, bool]) -> str:
    return f"centre {cell[0]}{', / std G' if cell[1] else ''}"


PAIR_COLUMNS: dict[str, str] = {
    "comparison": "comparison", "n seeds": "n seeds", "seeds where the first is ahead": "first ahead (seeds)",
    "tied seeds": "tied", "sign-flip p (exact, paired)": "paired p (sign-flip, exact)",
    "share of seed pairs the first wins": "share of seed pairs", "Mann-Whitney p (exact, as if unpaired)":
    "p as if unpaired (Mann-Whitney)"}
"""The columns of ``02_seed_pairs`` the notebook shows, with shorter names."""

SUMMARY_COLUMNS: list[str] = ["variant", "mean", "std", "n", "median", "iqm", "iqm_ci95_low", "iqm_ci95_high"]
"""The columns of ``02_test_rewards`` that summarise the seeds (the notebook shows the course's reports beside them)."""


def seed_columns(name: str) -> list[str]:
    """The per-seed columns (``seed 0``, ``seed 1``, ...) of the committed table ``figures/<name>.csv``."""
    columns = [c for c in plotting.read_full_run(name)[0] if c.startswith("seed ")]
    if not columns:
        raise KeyError(f"figures/{name}.csv has no per-seed column: `python -m helpers.report` writes them")
    return columns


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


def seed_pair_rows(results: Mapping[str, Runs] | None = None,
                   grid: Mapping[tuple[str, bool], Runs] | None = None) -> list[dict[str, Any]]:
    """The notebook's nine comparisons: the four of section 5 and the five of section 6.3, each paired."""
    results = results if results is not None else variants()
    grid = grid if grid is not None else centre_and_scale()
    return variant_pair_rows(results) + grid_pair_rows(grid)


def own_baseline_rows(yours: Runs, reference: Runs, seeds: Sequence[int] = OWN_SEEDS,
                      label: str = "your baseline") -> list[dict[str, Any]]:
    """The student's own experiment as a table: each arm's test reward per seed, its mean, median and std, and
    for ``yours`` the paired comparison with (b) on the same seeds (``paired_comparison``)."""
    c = paired_comparison(test_rewards(yours), test_rewards(reference))
    rows: list[dict[str, Any]] = []
    for runs, arm in ((yours, label), (reference, "(b) constant b = 20")):
        t = test_rewards(runs)
        rows.append({"arm": arm, **per_seed(runs, seeds), "mean": float(t.mean()), "median": float(np.median(t)),
                     "std": float(t.std(ddof=1)) if len(t) > 1 else float("nan"),
                     "seeds ahead of (b)": c["first ahead"] if runs is yours else "-",
                     "tied seeds": c["ties"] if runs is yours else "-",
                     "paired p (sign-flip, exact)": c["p"] if runs is yours else "-"})
    return rows


UNTRAINED_LABEL = "untrained (1 update)"


def test_rewards_rows(results: Mapping[str, Runs] | None = None, before: Runs | None = None) -> list[dict[str, Any]]:
    """One row per variant: our test reward over seeds, beside the course's single-run reports.

    The first row is the policy before training (``untrained``), the level to beat.
    """
    results = dict(results if results is not None else variants())
    results = {"untrained": before if before is not None else untrained(), **results}
    rows = []
    for v, label in {"untrained": UNTRAINED_LABEL, **VARIANTS}.items():
        row: dict[str, Any] = {"variant": label, **summarise(results[v])}
        for report, numbers in COURSE_REPORTS.items():
            row[report] = numbers.get(v, "-")
        rows.append(row)
    return rows


def lr_arm(variant: str, lr: float) -> str:
    """The name of one (variant, learning rate) cell of the sweep (``variant`` as in ``VARIANTS``)."""
    return f"{VARIANTS[variant]}, lr {lr:g}"


def lr_sweep_rows(sweep: Mapping[str, Mapping[float, Runs]] | None = None) -> list[dict[str, Any]]:
    """One row per (variant, lr): test reward over seeds and the median policy-gradient norm."""
    sweep = sweep if sweep is not None else lr_sweep()
    rows = []
    for v, by_lr in sweep.items():
        for lr, runs in by_lr.items():
            gn = float(np.median([np.median(r.extras["grad_norms"]) for r in runs]))
            rows.append({"variant": VARIANTS[v], "lr": f"{lr:g}", **summarise(runs), "median grad norm": gn})
    return rows


def lr_sweep_fast_vs_full(sweep: Mapping[str, Mapping[float, Runs]]) -> list[Markdown]:
    """One note per learning rate: does this run order the variants at that rate as the committed full run does?

    ``plotting.order_note`` on the sweep's mean test rewards at each rate (``fast_vs_full`` keys rows by one column,
    and the committed ``02_lr_sweep`` keys a cell by two (``variant`` and ``lr``), so each rate's rows are matched
    through ``arm`` (``lr_arm``), the column the table writer adds; on a table without it, through the two)."""
    rows = {r.get("arm") or f"{r['variant']}, lr {float(r['lr']):g}": r for r in plotting.read_full_run("02_lr_sweep")}
    lrs = sorted({lr for by_lr in sweep.values() for lr in by_lr})
    notes = []
    for lr in lrs:
        missing = [lr_arm(v, lr) for v in sweep if lr_arm(v, lr) not in rows]
        if missing:
            raise KeyError(f"figures/02_lr_sweep.csv has no row for {', '.join(missing)}")
        fast = {VARIANTS[v]: float(test_rewards(by_lr[lr]).mean()) for v, by_lr in sweep.items()}
        full_means = {VARIANTS[v]: float(rows[lr_arm(v, lr)]["mean"]) for v in sweep}
        notes.append(plotting.order_note(fast, full_means, "02_lr_sweep", "mean", f"variants at lr = {lr:g}"))
    return notes


def centre_scale_rows(grid: Mapping[tuple[str, bool], Runs] | None = None) -> list[dict[str, Any]]:
    """One row per cell of the centre/scale grid."""
    grid = grid if grid is not None else centre_and_scale()
    return [
        {"centre": c, "divided by std G": "yes" if s else "no", "baseline": CENTRE_SCALE[(c, s)], **summarise(runs)}
        for (c, s), runs in grid.items()
    ]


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


def _mean_std_title(runs: Runs) -> str:
    s = summarise(runs)
    return f"test reward {s['mean']:.1f} ± {s['std']:.1f} (mean ± std over {s['n']} seeds)"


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
    ax.set_title(f"{VARIANTS[variant]}: {_mean_std_title(runs)}"
                 + (f"\ncourse report, one run: {course}" if course else ""), fontsize=10)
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


def _strip(ax: Axes, x: float, values: np.ndarray, i: int, label: str | None, width: float = 0.12) -> None:
    """Each seed as a dot (spread sideways) and the mean +- std as an error bar at ``x``."""
    s = plotting.style(i)
    jitter = np.linspace(-width, width, len(values)) if len(values) > 1 else np.zeros(1)
    ax.scatter(x + jitter, values, s=14, color=s["color"], marker=s["marker"], alpha=0.55, lw=0)
    m, sd = mean_and_spread(values)
    ax.errorbar([x], [m], yerr=[sd], color=s["color"], marker=s["marker"], ms=8, capsize=5, lw=2,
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
    ax2.axhspan(u["mean"] - u["std"], u["mean"] + u["std"], color="0.6", alpha=0.25, lw=0)
    ax2.axhline(u["mean"], color="0.4", ls=":", lw=1.5, label=f"{UNTRAINED_LABEL}, mean ± std")
    ax2.set_xticks(range(len(VARIANTS)), [lbl.replace(" ", "\n", 1) for lbl in VARIANTS.values()], fontsize=8)
    ax2.set(xlabel="variant", ylabel=test_axis_label(results["none"]), ylim=plotting.RETURN_YLIM,
            title="test reward: our seeds (dots, mean ± std) and the course's single runs (grey)")
    ax2.title.set_fontsize(9)
    ax2.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


def _lr_axis(ax: Axes, sweep: Mapping[str, Mapping[float, Runs]]) -> None:
    for i, (v, by_lr) in enumerate(sweep.items()):
        lrs = np.array(sorted(by_lr))
        means = np.array([mean_and_spread(test_rewards(by_lr[lr]))[0] for lr in lrs])
        stds = np.array([mean_and_spread(test_rewards(by_lr[lr]))[1] for lr in lrs])
        s = plotting.style(i)
        offset = 1.0 + 0.06 * (i - 1.5)  # side by side on the log axis
        for lr in lrs:
            t = test_rewards(by_lr[lr])
            ax.scatter(np.full(len(t), lr * offset), t, s=10, color=s["color"], marker=s["marker"], alpha=0.45, lw=0)
        ax.errorbar(lrs * offset, means, yerr=stds, color=s["color"], ls=s["linestyle"], marker=s["marker"],
                    capsize=4, lw=1.6, ms=6, mfc="white", label=f"{VARIANTS[v]} (n={len(by_lr[lrs[0]])})")
    ax.set_xscale("log")
    first = next(iter(next(iter(sweep.values())).values()))
    ax.set(xlabel="Adam learning rate", ylabel=test_axis_label(first), ylim=plotting.RETURN_YLIM,
           title="test reward against the learning rate")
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
           title=f"same update scale, different centre (dots: seeds, n={n}; bars: mean ± std)")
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
    means = [mean_and_spread(test_rewards(sweep[bv]))[0] for bv in bs]
    ax.plot(bs, means, color=plotting.style(1)["color"], ls="--", lw=1)
    G = np.concatenate([episode_weights_of_lengths(r.lengths, "none") for r in main["constant"]])
    ax.axvline(G.mean(), color="0.3", ls=":", lw=1.5, label=f"mean G_t the b = 20 runs saw ({G.mean():.0f})")
    v = summarise(main["value"])
    s3 = plotting.style(3)
    ax.axhspan(v["mean"] - v["std"], v["mean"] + v["std"], color=s3["color"], alpha=0.12, lw=0)
    ax.axhline(v["mean"], color=s3["color"], ls=s3["linestyle"], label=f"{VARIANTS['value']} (mean ± std)")
    ax.set(xlabel="constant baseline b (b = 0: no baseline)", ylabel=test_axis_label(sweep[bs[0]]),
           ylim=plotting.RETURN_YLIM, title=f"choosing b (n={len(sweep[bs[0]])} seeds per b)")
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
    """Our test reward per variant (mean, std, n, min, max over seeds) and the course's single-run reports, then
    every seed's value and the means of the two halves of the seeds."""
    b = default_budget()
    results = {"untrained": untrained(b), **variants(b)}
    rows = test_rewards_rows({v: results[v] for v in VARIANTS}, results["untrained"])
    return [{**row, **per_seed(runs, b.seeds), **halves(runs)}
            for row, runs in zip(rows, results.values(), strict=True)]


def table_lr_sweep() -> list[dict[str, Any]]:
    """Test reward per variant and learning rate, with the median gradient norm, then the cell's name and every
    seed's value."""
    b = default_budget()
    sweep = lr_sweep(b)
    cells = [(v, lr) for v, by_lr in sweep.items() for lr in by_lr]
    return [{**row, "arm": lr_arm(v, lr), **per_seed(sweep[v][lr], b.lr_seeds)}
            for row, (v, lr) in zip(lr_sweep_rows(sweep), cells, strict=True)]


def table_centre_scale() -> list[dict[str, Any]]:
    """Test reward of each (centre, scale) cell, then every seed's value."""
    b = default_budget()
    grid = centre_and_scale(b)
    return [{**row, **per_seed(runs, b.seeds)} for row, runs in zip(centre_scale_rows(grid), grid.values(),
                                                                    strict=True)]


def table_own_baseline() -> list[dict[str, Any]]:
    """The worked example of the student's own experiment (``WORKED_EXAMPLE``, b = 30) against (b) on its seeds."""
    b = default_budget()
    label = f"worked example: b = {WORKED_EXAMPLE['baseline_value']:g}"
    return own_baseline_rows(own_baseline(WORKED_EXAMPLE, b), own_reference(b), label=label)


def table_seed_pairs() -> list[dict[str, Any]]:
    """The nine comparisons of sections 5 and 6.3, each paired on the same seeds (``seed_pair_rows``)."""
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
    "02_lr_sweep": table_lr_sweep,
    "02_centre_scale": table_centre_scale,
    "02_seed_pairs": table_seed_pairs,
    "02_own_baseline": table_own_baseline,
}
"""The report's tables of this notebook: name -> function returning its rows."""
