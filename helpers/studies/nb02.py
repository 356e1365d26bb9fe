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
* ``baseline_sweep``: the constant baseline b from 0 to 40.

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
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from helpers import plotting, stats
from helpers.config import budget
from helpers.experiments import mean_and_spread, run
from helpers.reinforce import ReinforceConfig, episode_weights, train
from helpers.results import TrainResult
from helpers.returns import discounted_returns
from helpers.stats import superiority  # noqa: F401 (the notebook calls study.superiority)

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


def default_budget() -> Budget:
    """Full: 10 seeds x 1000 episodes, the course's 100 test episodes; the lr sweep on the first 3 seeds, the b
    sweep on the first 5. Fast: 2 seeds x 80 episodes, 20 test episodes."""
    return budget(
        fast=Budget(80, (0, 1), 20, lr_seeds=(0, 1), b_seeds=(0, 1)),
        full=Budget(1000, tuple(range(10)), 100, lr_seeds=(0, 1, 2), b_seeds=tuple(range(5))),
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


def lr_sweep_rows(sweep: Mapping[str, Mapping[float, Runs]] | None = None) -> list[dict[str, Any]]:
    """One row per (variant, lr): test reward over seeds and the median policy-gradient norm."""
    sweep = sweep if sweep is not None else lr_sweep()
    rows = []
    for v, by_lr in sweep.items():
        for lr, runs in by_lr.items():
            gn = float(np.median([np.median(r.extras["grad_norms"]) for r in runs]))
            rows.append({"variant": VARIANTS[v], "lr": f"{lr:g}", **summarise(runs), "median grad norm": gn})
    return rows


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
    plotting.learning_curves(ax, {VARIANTS[v]: [r.returns for r in runs] for v, runs in results.items()})
    ax.set(ylabel="training return (100-episode running mean)", title="learning curves (mean ± std over seeds)")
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
    ax2.set(xlabel="variant", ylabel="test reward (100 deterministic episodes)", ylim=plotting.RETURN_YLIM,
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
    ax.set(xlabel="Adam learning rate", ylabel="test reward (100 deterministic episodes)", ylim=plotting.RETURN_YLIM,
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
           ylabel="test reward (100 deterministic episodes)", ylim=plotting.RETURN_YLIM,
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
    ax.set(xlabel="constant baseline b (b = 0: no baseline)", ylabel="test reward (100 deterministic episodes)",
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
    """Our test reward per variant (mean, std, n, min, max over seeds) and the course's single-run reports."""
    return test_rewards_rows()


def table_lr_sweep() -> list[dict[str, Any]]:
    """Test reward per variant and learning rate, with the median gradient norm."""
    return lr_sweep_rows()


def table_centre_scale() -> list[dict[str, Any]]:
    """Test reward of each (centre, scale) cell."""
    return centre_scale_rows()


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
}
"""The report's tables of this notebook: name -> function returning its rows."""
