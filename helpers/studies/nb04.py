"""Notebook 04's experiments: softmax over action preferences on CartPole-v1, against epsilon-greedy.

Every run is ``helpers.reinforce.train`` (the same REINFORCE as notebook 02)
with a discrete policy from ``helpers.discrete``:

* the softmax policy at three fixed temperatures T (0.1, 1, 10);
* epsilon-greedy behaviour over the same preferences, eps in (0.05, 0.2), training
  the softmax with per-step importance weights rho = pi / b, and eps = 0.2
  without them (the biased update that ignores the mismatch);
* the student's own experiment (``own_experiment``): one temperature or epsilon
  of their choice against the softmax at T = 1 on seeds the study does not use,
  compared seed by seed (``sign_flip_p``).

The course's settings otherwise (Adam, lr 5e-3, gamma 0.98, one update per
episode, 100 deterministic test episodes with the argmax action); weights w_t
are the normalised returns (the course's variant (c)); PyTorch's default
initialisation, so that pi starts near uniform. Budgets: fast 40 episodes x 2
seeds, full 500 episodes x 5 seeds.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import torch
from matplotlib.figure import Figure

from helpers import discrete as D
from helpers import seeds as seed_streams
from helpers.config import budget
from helpers.evaluation import run_episode
from helpers.experiments import mean_and_spread, run
from helpers.plotting import RETURN_YLIM, learning_curves, style
from helpers.reinforce import ReinforceConfig, train
from helpers.results import TrainResult
from helpers.stats import effective_sample_size, sign_flip_p, summary_columns
from helpers.wrappers import make_env

ENV_ID = "CartPole-v1"
TEMPERATURES = (0.1, 1.0, 10.0)
EPSILONS = (0.05, 0.2)
EPS_UNCORRECTED = 0.2
CACHE_NAME = "04_discrete"
SOFTMAX_T1 = "softmax, T = 1"
LN2 = float(np.log(2.0))
FULL_RUN_SEEDS = (0, 1, 2, 3, 4)
"""The seeds of the committed full run (``default_budget`` in full mode): the first-episode entropies are shown for
these in both modes."""
AT_500 = 499.5
"""A test reward at or above this counts as the ceiling of CartPole-v1 (500)."""


def train_discrete(config: ReinforceConfig, seed: int) -> TrainResult:
    """``helpers.reinforce.train``; importable from a worker process with the discrete policies registered."""
    return train(config, seed)


@dataclass(frozen=True)
class Budget:
    """What the mode changes in this notebook's runs."""

    seeds: tuple[int, ...]
    """Training seeds of every method."""
    episodes: int
    """Training episodes per run."""
    test_episodes: int
    """Deterministic test episodes after training."""
    window: int
    """Running-mean window of the curves, in episodes."""


def default_budget() -> Budget:
    """This mode's budget: fast and full side by side."""
    return Budget(
        seeds=tuple(range(budget(fast=2, full=5))),
        episodes=budget(fast=40, full=500),
        test_episodes=budget(fast=10, full=100),
        window=budget(fast=10, full=50),
    )


def seeds() -> list[int]:
    return list(default_budget().seeds)


def window() -> int:
    """Running-mean window of the curves (episodes)."""
    return default_budget().window


def config(policy: str = "softmax", **policy_kwargs: Any) -> ReinforceConfig:
    """The notebook's REINFORCE settings with a discrete ``policy`` (module docstring)."""
    kwargs = {"hidden": 64, "init": "default", "temperature": 1.0, **policy_kwargs}
    b = default_budget()
    return ReinforceConfig(
        env_id=ENV_ID,
        policy=policy,
        policy_kwargs=kwargs,
        baseline="normalised",
        episodes=b.episodes,
        test_episodes=b.test_episodes,
    )


def methods() -> dict[str, ReinforceConfig]:
    """Every configuration of the notebook, by label."""
    out = {f"softmax, T = {t:g}": config(temperature=t) for t in TEMPERATURES}
    for eps in EPSILONS:
        out[f"eps-greedy, eps = {eps:g}, rho-weighted"] = config("egreedy", epsilon=eps, correction="importance")
    out[f"eps-greedy, eps = {EPS_UNCORRECTED:g}, uncorrected"] = config(
        "egreedy", epsilon=EPS_UNCORRECTED, correction="none")
    return out


def study(progress: bool = True) -> dict[str, list[TrainResult]]:
    """Run (or load from the cache) every method on every seed: ``{label: [result per seed]}``."""
    ms = methods()
    grid = run(train_discrete, list(ms.values()), seeds(), name=CACHE_NAME, progress=progress,
               parse=TrainResult.from_dict)
    return dict(zip(ms, grid, strict=True))


def temperature_labels() -> list[str]:
    return [f"softmax, T = {t:g}" for t in TEMPERATURES]


def comparison_labels() -> list[str]:
    return [SOFTMAX_T1] + [k for k in methods() if k.startswith("eps-greedy")]


def short_label(label: str) -> str:
    """Two short lines for a tick: 'softmax\nT = 1', 'eps = 0.2\nrho-weighted'..."""
    if label.startswith("softmax"):
        return "softmax\n" + label.split(", ", 1)[1]
    return label.split(", ", 1)[1].replace(", ", "\n")


def trained_entropy(result: TrainResult) -> list[float]:
    """Per-episode mean entropy of the softmax pi being trained, over the visited states (nats).

    The softmax's ``entropy``; epsilon-greedy's ``entropy`` is its acting distribution's, so its
    ``softmax_entropy`` (``helpers.discrete``, the policies' ``diagnostics``).
    """
    return result.extras.get("softmax_entropy", result.extras["entropy"])


def test_medians(results: dict[str, list[TrainResult]], labels: Sequence[str] | None = None) -> dict[str, float]:
    """The median over seeds of the test reward of each label (all of ``results``'s by default): what
    ``helpers.plotting.fast_vs_full`` compares with the committed table's column "test reward median"."""
    return {k: float(np.median([r.test_return for r in results[k]])) for k in (labels or list(results))}


def first_episode_entropies(temperatures: Sequence[float] = TEMPERATURES,
                            seeds: Sequence[int] = FULL_RUN_SEEDS) -> dict[float, list[float]]:
    """The softmax's mean entropy over the states of each seed's FIRST training episode, before any update (nats).

    One episode of ``train`` per temperature and seed (the same initial weights and the same first episode as the
    study's runs of that seed, whatever the budget): where training starts, computed in a fraction of a second.
    """
    out: dict[float, list[float]] = {}
    for t in temperatures:
        cfg = dataclasses.replace(config(temperature=t), episodes=1, test_episodes=0)
        out[t] = [float(trained_entropy(train(cfg, s))[0]) for s in seeds]
    return out


# ------------------------------------------------------------------ the student's own experiment
def own_seeds() -> list[int]:
    """Seeds of the student's experiment: after the study's (fast 5-7, full 5-9), so that no comparison of the
    notebook used them."""
    return list(range(5, 5 + budget(fast=3, full=5)))


def own_config(temperature: float | None = None, epsilon: float | None = None) -> ReinforceConfig:
    """The arm the student chooses: the softmax at ``temperature``, or epsilon-greedy with rho at ``epsilon``."""
    if (temperature is None) == (epsilon is None):
        raise ValueError("choose either a temperature or an epsilon (one of the two, not both)")
    if temperature is not None and not temperature > 0:
        raise ValueError(f"the temperature must be > 0, got {temperature!r}")
    if epsilon is not None and not 0 < epsilon <= 1:
        raise ValueError(f"epsilon must be in (0, 1], got {epsilon!r}")
    cfg = config(temperature=temperature) if temperature is not None else config(
        "egreedy", epsilon=epsilon, correction="importance")
    return dataclasses.replace(cfg, episodes=budget(fast=150, full=500))


@dataclass(frozen=True)
class OwnResult:
    """The student's arm against the softmax at T = 1, paired by seed: every seed's test reward of both."""

    label: str
    """The chosen arm, "softmax, T = ..." or "eps-greedy, eps = ..., rho"."""
    seeds: tuple[int, ...]
    mine: tuple[float, ...]
    """Test reward of the chosen arm, per seed."""
    reference: tuple[float, ...]
    """Test reward of the softmax at T = 1, per seed (the same seeds: same initial weights, same test starts)."""

    @property
    def differences(self) -> list[float]:
        return [a - b for a, b in zip(self.mine, self.reference, strict=True)]

    def rows(self) -> list[dict[str, Any]]:
        """One row per seed: both test rewards and their difference."""
        return [{"seed": s, self.label: a, SOFTMAX_T1: b, "difference": a - b}
                for s, a, b in zip(self.seeds, self.mine, self.reference, strict=True)]

    def summary(self) -> str:
        """Seeds ahead, behind and tied; seeds at 500 per arm; the exact sign-flip p and the smallest one possible."""
        d, n = self.differences, len(self.seeds)
        ahead, behind = sum(x > 0 for x in d), sum(x < 0 for x in d)
        return (f"{n} paired seeds: {self.label} ahead on {ahead}, behind on {behind}, tied on {n - ahead - behind}; "
                f"at 500: {sum(a >= AT_500 for a in self.mine)} of {n} against "
                f"{sum(b >= AT_500 for b in self.reference)} of {n} for {SOFTMAX_T1}.\n"
                f"Exact two-sided sign-flip test of the mean difference: p = {sign_flip_p(d):.3f} "
                f"(with {n} seeds it cannot be below 2 / 2^{n} = {2 / 2 ** n:.4f}).")


def own_experiment(temperature: float | None = None, epsilon: float | None = None,
                   progress: bool = False) -> OwnResult:
    """The chosen arm and the softmax at T = 1, trained and tested alike on ``own_seeds()`` (cached with the study's
    runs, under other seeds)."""
    mine = own_config(temperature, epsilon)
    reference = dataclasses.replace(config(temperature=1.0), episodes=mine.episodes)
    label = f"softmax, T = {temperature:g}" if temperature is not None else f"eps-greedy, eps = {epsilon:g}, rho"
    seeds = own_seeds()
    ours, ref = run(train_discrete, [mine, reference], seeds, name=CACHE_NAME, progress=progress,
                    parse=TrainResult.from_dict)
    return OwnResult(label, tuple(seeds), tuple(r.test_return for r in ours), tuple(r.test_return for r in ref))


# ------------------------------------------------------------------ pictures of the softmax
def temperature_figure(
    temperatures: Sequence[float] = (0.25, 1.0, 4.0), prefs: Sequence[float] = (2.0, 1.0, 0.5, -1.0)
) -> Figure:
    """pi(a) = softmax(h / T) for fixed preferences h at each T; its entropy against T; pi(right) on CartPole.

    (a) bars of pi(a) per T; (b) H(pi) = -sum pi log pi against T (log axis,
    max log |A|), the given T marked; (c) the two-action case: pi(right) =
    sigmoid((h_R - h_L) / T) against the preference gap.
    """
    h = np.asarray(prefs, dtype=np.float64)
    n = len(h)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    ax = axes[0]
    width = 0.8 / len(temperatures)
    for i, t in enumerate(temperatures):
        s = style(i)
        x = np.arange(n) + (i - (len(temperatures) - 1) / 2) * width
        ax.bar(x, D.softmax(h, t), width, color=s["color"], hatch=["", "//", "..", "xx"][i % 4], edgecolor="k",
               lw=0.5, label=f"T = {t:g}")
    ax.set_xticks(range(n), [f"a{k}\nh={v:g}" for k, v in enumerate(h)])
    ax.set(ylabel="pi(a|s)", ylim=(0, 1), title="(a) softmax(h / T)")
    ax.legend(fontsize=8)

    ax = axes[1]
    grid = np.logspace(-2, 2, 200)
    ax.plot(grid, [D.entropy(h, t) for t in grid], color="k", lw=1.5, label="H(pi)")
    ax.axhline(np.log(n), color="gray", ls=":", label=f"log |A| = {np.log(n):.2f} (uniform)")
    for i, t in enumerate(temperatures):
        s = style(i)
        ax.plot([t], [D.entropy(h, t)], marker=s["marker"], color=s["color"], ms=8, ls="none", label=f"T = {t:g}")
    ax.set(xscale="log", xlabel="temperature T", ylabel="entropy (nats)", title="(b) cold = greedy, hot = uniform")
    ax.legend(fontsize=8)

    ax = axes[2]
    gap = np.linspace(-6, 6, 200)
    for i, t in enumerate(temperatures):
        s = style(i)
        ax.plot(gap, 1 / (1 + np.exp(-gap / t)), color=s["color"], ls=s["linestyle"], marker=s["marker"],
                markevery=25, ms=4, label=f"T = {t:g}")
    ax.set(xlabel="preference gap h(s, right) - h(s, left)", ylabel="pi(right|s)",
           title="(c) two actions: a sigmoid of the gap / T")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def egreedy_gradient_figure(epsilon: float = 0.2, seed: int = 0, span: float = 3.0) -> Figure:
    """log pi(a|s) and log b(a|s) along a line theta + t d in parameter space, one state, both actions.

    The softmax's log-probability is smooth in t; epsilon-greedy's is a step
    function (log(1 - eps + eps/2) or log(eps/2)): zero slope wherever the
    argmax does not change, undefined where it does.
    """
    torch.manual_seed(seed)
    policy = D.SoftmaxPolicy()
    obs = torch.tensor([[0.02, 0.3, -0.04, -0.5]])
    params = list(policy.parameters())
    base = [p.detach().clone() for p in params]
    direction = [torch.randn_like(p) * 0.1 for p in params]
    ts = np.linspace(-span, span, 401)
    logits = []
    with torch.no_grad():
        for t in ts:
            for p, b0, d in zip(params, base, direction, strict=True):
                p.copy_(b0 + float(t) * d)
            logits.append(policy.pref_net(obs)[0].numpy().astype(np.float64))
    h = np.array(logits)  # (len(ts), 2)
    fig, ax = plt.subplots(figsize=(9.5, 3.8))
    for a, name in enumerate(("left", "right")):
        s = style(a)
        ax.plot(ts, D.log_softmax(h)[:, a], color=s["color"], ls="-", marker=s["marker"], markevery=50, ms=4,
                label=f"softmax: log pi({name}|s)")
        ax.plot(ts, np.log(D.egreedy_probs(h, epsilon)[:, a]), color=s["color"], ls="--", lw=2.2,
                label=f"eps-greedy (eps = {epsilon:g}): log b({name}|s)")
    ax.set(xlabel="t, position along a random direction d in parameter space (theta + t d)",
           ylabel="log-probability (nats)", title="Gradient of log b is zero almost everywhere")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------ full importance weights
def trained_policy(cfg: ReinforceConfig, seed: int = 0) -> D.SoftmaxPolicy:
    """The policy at the end of ``train(cfg, seed)`` (caught through train's ``on_update`` hook)."""
    caught: dict[str, D.SoftmaxPolicy] = {}

    def keep(_steps: int, policy: Any) -> None:
        caught["policy"] = policy

    train(dataclasses.replace(cfg, test_episodes=0), seed, on_update=keep)
    return caught["policy"]


def episode_log_ratios(
    policy: D.EpsilonGreedyPolicy, episodes: int, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """``(log_weights, lengths)``: sum_t log(pi(a_t|s_t) / b(a_t|s_t)) and T of ``episodes`` eps-greedy episodes.

    The log of the whole-episode importance weight, the unbiased off-policy
    correction; its spread across episodes, which grows with T, is what makes
    that correction useless. Episode i from ``reset(seed=helpers.seeds.probe(seed, i))``.
    """
    rng = np.random.default_rng(seed)
    env = make_env(ENV_ID)
    log_w = [0.0]  # the running sum of log(pi / b) of the episode being played

    def act(obs: np.ndarray) -> int:
        z, a = policy.sample(obs, rng)
        log_w[0] += float(D.log_softmax(policy.preferences(obs), policy.temperature)[a] - np.log(z[1]))
        return a

    out, lengths = np.empty(episodes), np.empty(episodes, dtype=int)
    for i in range(episodes):
        log_w[0] = 0.0
        lengths[i] = run_episode(env, act, seed=seed_streams.probe(seed, i)).length
        out[i] = log_w[0]
    env.close()
    return out, lengths


def log_ratio_figure(log_weights: np.ndarray, lengths: np.ndarray, epsilon: float) -> Figure:
    """Each episode's log importance weight against its length, and the weights' share of the total."""
    lw = np.asarray(log_weights, dtype=np.float64)
    w = np.exp(lw - lw.max())
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    s = style(0)
    axes[0].plot(lengths, lw / np.log(10), ls="none", marker=s["marker"], color=s["color"], alpha=0.6, ms=4)
    axes[0].set(xlabel="episode length T (steps)", ylabel="log10 of prod_t pi(a_t|s_t) / b(a_t|s_t)",
                title=f"(a) whole-episode importance weights, eps = {epsilon:g}")
    share = np.sort(w / w.sum())[::-1]
    axes[1].plot(np.arange(1, len(share) + 1), np.cumsum(share), color=s["color"], marker=s["marker"], ms=4,
                 markevery=max(len(share) // 8, 1))
    axes[1].set(xscale="log", xlabel="number of episodes (largest weights first)",
                ylabel="share of the total weight", ylim=(0, 1.02),
                title=f"(b) effective sample size {effective_sample_size(lw):.1f} of {len(lw)}")
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------ report figures
def figure_temperature() -> Figure:
    return temperature_figure()


def figure_egreedy_gradient() -> Figure:
    return egreedy_gradient_figure()


def _curves(results: dict[str, list[TrainResult]], labels: Sequence[str],
            curve: Callable[[TrainResult], list[float]]) -> dict[str, list[list]]:
    return {k: [curve(r) for r in results[k]] for k in labels}


def _returns(result: TrainResult) -> list[float]:
    return result.returns


def figure_entropy(results: dict[str, list[TrainResult]] | None = None) -> Figure:
    """Entropy of pi over the visited states, and the return, over training at T = 0.1, 1, 10."""
    results = results or study()
    labels = temperature_labels()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    learning_curves(axes[0], _curves(results, labels, trained_entropy), window(), centre="median",
                    ylabel=f"entropy of pi over visited states (nats, {window()}-episode mean)")
    axes[0].axhline(LN2, color="gray", ls=":", label="log 2 (uniform)")
    axes[0].set_ylim(bottom=0)
    axes[0].legend(fontsize=8)
    axes[0].set_title("(a) from exploration to exploitation")
    learning_curves(axes[1], _curves(results, labels, _returns), window(), centre="median",
                    ylabel=f"return ({window()}-episode running mean)")
    axes[1].set_title("(b) return, CartPole-v1 (max 500)")
    fig.tight_layout()
    return fig


def figure_softmax_vs_egreedy(results: dict[str, list[TrainResult]] | None = None) -> Figure:
    """Learning curves, entropy of the trained softmax, and test reward: softmax vs epsilon-greedy."""
    results = results or study()
    labels = comparison_labels()
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.0), gridspec_kw={"width_ratios": [1.2, 1.2, 1]})
    learning_curves(axes[0], _curves(results, labels, _returns), window(), centre="median",
                    ylabel=f"return ({window()}-episode running mean)")
    axes[0].get_legend().remove()  # one legend for (a) and (b), below them: the curves fill both panels
    axes[0].set_title("(a) training return (behaviour policy)")
    learning_curves(axes[1], _curves(results, labels, trained_entropy), window(), centre="median",
                    ylabel=f"entropy of softmax pi (nats, {window()}-episode mean)")
    for i, eps in enumerate(EPSILONS):
        axes[1].axhline(D.EpsilonGreedyPolicy(epsilon=eps).behaviour_entropy(), color="gray",
                        ls=["--", ":"][i % 2], lw=1, label=f"acting entropy of eps-greedy, eps = {eps:g}")
    axes[1].set_ylim(bottom=0)
    axes[1].get_legend().remove()
    handles, names = axes[1].get_legend_handles_labels()
    axes[1].set_title("(b) entropy of the softmax being trained")
    ax = axes[2]
    for i, k in enumerate(labels):
        s = style(i)
        tests = [r.test_return for r in results[k]]
        jitter = np.linspace(-0.15, 0.15, len(tests)) if len(tests) > 1 else [0.0]
        ax.plot(i + np.asarray(jitter), tests, ls="none", marker=s["marker"], color=s["color"], alpha=0.7)
        m, sd = mean_and_spread(tests)
        ax.errorbar(i + 0.3, m, yerr=sd, color=s["color"], marker="_", ms=14, capsize=4, lw=1.5)
    ax.set_xticks(range(len(labels)), [short_label(k) for k in labels], fontsize=8)
    ax.set(ylabel="test reward (mean of deterministic episodes)", ylim=RETURN_YLIM,
           title="(c) test: argmax h, each seed + mean +- std")
    fig.legend(handles, names, loc="lower left", bbox_to_anchor=(0.04, 0.0), ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.13, 1, 1))
    return fig


def table_discrete(results: dict[str, list[TrainResult]] | None = None) -> list[dict[str, Any]]:
    """Test reward (argmax action) per method: mean, std over seeds, n; the median, the IQM with its 95% bootstrap
    interval and every seed (``helpers.stats.summary_columns``: a seed reaches 500 or stays low, and a mean ± std hides
    that); the late entropy and return."""
    results = results or study()
    rows = []
    last = window()
    for k, rs in results.items():
        m, s = mean_and_spread([r.test_return for r in rs])
        late_ret = mean_and_spread([float(np.mean(r.returns[-last:])) for r in rs])[0]
        late_ent = mean_and_spread([float(np.mean(trained_entropy(r)[-last:])) for r in rs])[0]
        rows.append({
            "method": k,
            "test reward mean": m,
            "test reward std": s,
            "n seeds": len(rs),
            **summary_columns([r.test_return for r in rs]),
            f"training return, last {last} ep.": late_ret,
            f"entropy of pi, last {last} ep. (nats)": late_ent,
            "seeds at 500": sum(r.test_return >= AT_500 for r in rs),
            "train s per seed": mean_and_spread([r.seconds for r in rs])[0],
        })
    return rows


FIGURES: dict[str, Callable[[], Figure]] = {
    "04_temperature": figure_temperature,
    "04_egreedy_gradient": figure_egreedy_gradient,
    "04_entropy": figure_entropy,
    "04_softmax_vs_egreedy": figure_softmax_vs_egreedy,
}
"""The report's figures of this notebook: name -> function drawing it."""
TABLES: dict[str, Callable[[], list[dict[str, Any]]]] = {
    "04_discrete": table_discrete,
}
"""The report's tables of this notebook: name -> function returning its rows."""
