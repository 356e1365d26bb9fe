"""Notebook 04's experiments: softmax over action preferences on CartPole-v1, against epsilon-greedy.

The REINFORCE of notebook 02 with a discrete policy from ``helpers.discrete``:

* the softmax policy at three fixed temperatures T (0.1, 1, 10), trained by ``helpers.reinforce.train``;
* epsilon-greedy behaviour over the same preferences, eps in (0.05, 0.2), training the softmax with per-step
  importance weights rho = pi / b (``train_off_policy``: train's loop with the loss
  ``helpers.discrete.importance_weighted_loss``), and eps = 0.2 without them (the biased update that ignores the
  mismatch: ``helpers.reinforce.train`` itself);
* the student's own experiment (``own_experiment``): one temperature or epsilon of their choice against the softmax
  at T = 1 on seeds the study does not use, compared seed by seed (``helpers.stats.paired``).

The arms are the rows of one table, ``ARMS`` (label, short label, groups, job): the orders of the tables, the
curves of each figure and the tick labels come from it. Every arm trains on the same seeds (a paired design: one
seed gives every arm the same initial weights, the same first training start and the same test starts).

The course's settings otherwise (Adam, lr 5e-3, gamma 0.98, one update per episode, 100 deterministic test episodes
with the argmax action); weights w_t are the normalised returns (the course's variant (c)); PyTorch's default
initialisation, so that pi starts near uniform. Budgets (``FAST``, ``FULL``): fast 40 episodes x 2 seeds, full
500 episodes x 10 seeds.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import torch
from matplotlib.figure import Figure

from helpers import discrete as D
from helpers import seeds as seed_streams
from helpers.claims import Claim
from helpers.config import budget
from helpers.evaluation import course_test, run_episode
from helpers.experiments import mean_and_spread, run
from helpers.plotting import RETURN_YLIM, learning_curves, style
from helpers.registry import make_policy
from helpers.reinforce import (
    RECORDS,
    ReinforceConfig,
    collect_episode,
    episode_weights,
    grad_norm,
    record_episode,
    train,
)
from helpers.results import TrainResult
from helpers.returns import discounted_returns
from helpers.stats import effective_sample_size, median_ci, paired, share_ci
from helpers.wrappers import make_env

ENV_ID = "CartPole-v1"
CACHE_NAME = "nb04"
LN2 = float(np.log(2.0))
AT_500 = 499.5
"""A test reward at or above this counts as the ceiling of CartPole-v1 (500)."""
CORRECTIONS = ("importance", "none")
"""How an epsilon-greedy arm's update treats the mismatch between b and pi: rho-weighted, or not at all."""


# ------------------------------------------------------------------ budget
@dataclass(frozen=True)
class Budget:
    """What the mode changes in this notebook's runs."""

    seeds: tuple[int, ...]
    """Training seeds of every arm (the same for all: paired)."""
    episodes: int
    """Training episodes per run."""
    test_episodes: int
    """Deterministic test episodes after training (and as many with sampled actions)."""
    window: int
    """Running-mean window of the curves, and the "last episodes" of the tables, in episodes."""
    probe_episodes: int
    """Episodes of each trained epsilon-greedy policy over which the whole-episode importance weights are measured."""
    own_seeds: tuple[int, ...]
    """Seeds of the student's own experiment: after the full run's, so that no comparison of the study used them."""
    own_episodes: int
    """Training episodes of each arm of the student's own experiment."""


FULL = Budget(seeds=tuple(range(10)), episodes=500, test_episodes=100, window=50, probe_episodes=50,
              own_seeds=tuple(range(10, 15)), own_episodes=500)
"""The committed full run's budget."""
FAST = Budget(seeds=(0, 1), episodes=40, test_episodes=10, window=10, probe_episodes=20,
              own_seeds=tuple(range(10, 13)), own_episodes=150)
"""Fast mode's: a smoke test."""
FULL_RUN_SEEDS = FULL.seeds
"""The seeds of the committed full run: the first-episode entropies are shown for these in both modes."""


def default_budget() -> Budget:
    """This mode's budget (``FAST`` or ``FULL``)."""
    return budget(fast=FAST, full=FULL)


def seeds() -> list[int]:
    return list(default_budget().seeds)


def window() -> int:
    """Running-mean window of the curves (episodes)."""
    return default_budget().window


def own_seeds() -> list[int]:
    """Seeds of the student's experiment (fast 10-12, full 10-14): none of the study's."""
    return list(default_budget().own_seeds)


# ------------------------------------------------------------------ runs
def config(policy: str = "softmax", b: Budget | None = None, **policy_kwargs: Any) -> ReinforceConfig:
    """The notebook's REINFORCE settings with a discrete ``policy`` (module docstring), at ``b``'s budget."""
    b = b or default_budget()
    kwargs = {"hidden": 64, "init": "default", "temperature": 1.0, **policy_kwargs}
    return ReinforceConfig(env_id=ENV_ID, policy=policy, policy_kwargs=kwargs, baseline="normalised",
                           episodes=b.episodes, test_episodes=b.test_episodes)


@dataclass(frozen=True)
class Job:
    """One run of the study as plain data (its cache key): a REINFORCE config and, for an epsilon-greedy behaviour,
    how its update treats the mismatch (``correction``) and how many episodes probe its whole-episode weights."""

    config: ReinforceConfig
    correction: str | None = None
    """None: the softmax, on-policy (``helpers.reinforce.train``); else one of ``CORRECTIONS``."""
    probe_episodes: int = 0
    """Episodes of the trained epsilon-greedy policy for ``extras["whole_episode_ess"]`` (0: none)."""

    def __post_init__(self) -> None:
        egreedy = self.config.policy == "egreedy"
        if self.correction is not None and self.correction not in CORRECTIONS:
            raise ValueError(f"correction must be None or one of {CORRECTIONS}, got {self.correction!r}")
        if egreedy != (self.correction is not None):
            raise ValueError("an epsilon-greedy config needs a correction, and only it: "
                             f"policy {self.config.policy!r}, correction {self.correction!r}")
        if self.probe_episodes < 0 or (self.probe_episodes and not egreedy):
            raise ValueError(f"probe_episodes must be >= 0, and 0 for the softmax, got {self.probe_episodes}")

    def to_dict(self) -> dict[str, Any]:
        return {"reinforce": self.config.to_dict(), "correction": self.correction,
                "probe_episodes": self.probe_episodes}


def softmax_job(temperature: float, b: Budget | None = None) -> Job:
    return Job(config(temperature=temperature, b=b))


def egreedy_job(epsilon: float, correction: str, b: Budget | None = None) -> Job:
    b = b or default_budget()
    return Job(config("egreedy", b, epsilon=epsilon), correction, b.probe_episodes)


def train_off_policy(config: ReinforceConfig, seed: int, correction: str = "importance"
                     ) -> tuple[TrainResult, D.EpsilonGreedyPolicy]:
    """REINFORCE for a policy that acts with epsilon-greedy b and trains the softmax pi: ``helpers.reinforce.train``'s
    loop (its pieces, seeds and records) with one line changed, the loss, -(1/T) sum_t rho_t w_t log pi(A_t|S_t)
    (``helpers.discrete.importance_weighted_loss``), rho_t = pi(A_t|S_t) / b(A_t|S_t) for ``correction=
    "importance"`` and 1 for ``"none"`` (then it is ``train`` itself). The result, and the trained policy."""
    if correction not in CORRECTIONS:
        raise ValueError(f"correction must be one of {CORRECTIONS}, got {correction!r}")
    if config.baseline == "value":
        raise ValueError("train_off_policy has no critic: choose a baseline other than 'value'")
    torch.set_num_threads(1)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    env = make_env(config.env_id, config.env_kwargs, config.wrappers)
    env.action_space.seed(seed)
    policy = make_policy(config.policy, n_obs=int(np.prod(env.observation_space.shape or ())), **config.policy_kwargs)
    if not isinstance(policy, D.EpsilonGreedyPolicy):
        raise ValueError(f"train_off_policy trains an epsilon-greedy behaviour ('egreedy'), got {config.policy!r}")
    opt = torch.optim.Adam(policy.parameters(), lr=config.lr, foreach=True)
    log: dict[str, list[float]] = {key: [] for key in RECORDS}
    t0, steps = time.perf_counter(), 0
    for episode in range(config.episodes):
        obs, _ = env.reset(seed=seed_streams.training(seed)) if episode == 0 else env.reset()
        states, zs, rewards, infos = collect_episode(env, policy, obs, rng)  # actions from b
        G = discounted_returns(rewards, config.gamma)
        states_t = torch.as_tensor(np.asarray(states), dtype=torch.float32)  # (T, 4)
        zs_t = torch.as_tensor(np.asarray(zs), dtype=torch.float32)  # (T, 2): a_t, b(a_t|s_t)
        w = episode_weights(G, config.baseline, config.baseline_value)
        rho = policy.importance_weights(states_t, zs_t) if correction == "importance" else torch.ones(len(G))
        loss = D.importance_weighted_loss(policy.log_prob(states_t, zs_t), w, rho)  # the one line that differs
        diagnostics = policy.diagnostics(states_t, zs_t)
        opt.zero_grad()
        loss.backward()
        norm = grad_norm(policy)
        opt.step()
        policy.sync()
        record_episode(log, rewards, infos, norm, diagnostics)
        steps += len(rewards)
        if config.finished(episode + 1, steps):
            break
    seconds = time.perf_counter() - t0
    env.close()
    make = partial(make_env, config.env_id, config.env_kwargs, config.wrappers)
    test = sampled = np.array([])
    if config.test_episodes:  # the argmax of h, then b itself (the policy that acted in training)
        test = course_test(make, policy, config.test_episodes, seed)
        sampled = course_test(make, policy, config.test_episodes, seed, deterministic=False)
    extras = {k: v for k, v in log.items() if k not in ("returns", "lengths")}
    result = TrainResult(steps=steps, seconds=seconds, returns=log["returns"], lengths=[int(n) for n in log["lengths"]],
                         test_returns=test.tolist(), stochastic_test_returns=sampled.tolist(), extras=extras)
    return result, policy


def run_job(job: Job, seed: int) -> TrainResult:
    """One arm on one seed (the cached runner's job): the softmax by ``helpers.reinforce.train``, epsilon-greedy by
    ``train_off_policy``, whose trained policy then plays ``job.probe_episodes`` episodes for the effective sample
    size of their whole-episode importance weights (``extras["whole_episode_ess"]``, ``episode_log_ratios``)."""
    if job.correction is None:
        return train(job.config, seed)
    result, policy = train_off_policy(job.config, seed, job.correction)
    if not job.probe_episodes:
        return result
    log_w, _ = episode_log_ratios(policy, job.probe_episodes, seed)
    extras = {**result.extras, "whole_episode_ess": effective_sample_size(log_w), "probe_episodes": len(log_w)}
    return dataclasses.replace(result, extras=extras)


# ------------------------------------------------------------------ the arms
GROUPS: dict[str, str] = {
    "temperatures": "the softmax at three fixed temperatures (section 6, figure 04_entropy)",
    "behaviour": "the softmax at T = 1 against epsilon-greedy behaviour (section 8, figure 04_softmax_vs_egreedy)",
}
"""The groups of ``ARMS``: which arms each figure and comparison shows."""


@dataclass(frozen=True)
class Arm:
    """One arm of the study, named once: the orders, groups and labels of its figures and tables are derived."""

    label: str
    """The name in figures and tables (column "method" of ``04_discrete``, "arm" of ``04_discrete_seeds``)."""
    short: str
    """Two short lines for a tick label."""
    groups: tuple[str, ...]
    """Keys of ``GROUPS``."""
    job: Callable[[Budget], Job]
    """The arm's run at a budget."""


def softmax_label(temperature: float) -> str:
    return f"softmax, T = {temperature:g}"


def _correction_words(correction: str) -> str:
    return "rho-weighted" if correction == "importance" else "uncorrected"


def egreedy_label(epsilon: float, correction: str) -> str:
    return f"eps-greedy, eps = {epsilon:g}, {_correction_words(correction)}"


def softmax_arm(temperature: float, groups: tuple[str, ...]) -> Arm:
    """The softmax at a fixed ``temperature``."""
    def job(b: Budget) -> Job:
        return softmax_job(temperature, b)

    return Arm(softmax_label(temperature), f"softmax\nT = {temperature:g}", groups, job)


def egreedy_arm(epsilon: float, correction: str) -> Arm:
    """Epsilon-greedy behaviour at ``epsilon``, its update rho-weighted or uncorrected."""
    def job(b: Budget) -> Job:
        return egreedy_job(epsilon, correction, b)

    return Arm(egreedy_label(epsilon, correction), f"eps = {epsilon:g}\n{_correction_words(correction)}",
               ("behaviour",), job)


ARMS: tuple[Arm, ...] = (
    softmax_arm(0.1, ("temperatures",)),
    softmax_arm(1.0, ("temperatures", "behaviour")),
    softmax_arm(10.0, ("temperatures",)),
    egreedy_arm(0.05, "importance"),
    egreedy_arm(0.2, "importance"),
    egreedy_arm(0.2, "none"),
)
"""Every arm of notebook 04, in the order of its tables and of each figure's curves."""
SOFTMAX_T1 = softmax_label(1.0)
"""The reference arm: the softmax at T = 1 (the student's experiment is paired with it too)."""


def check_arms(arms: tuple[Arm, ...]) -> None:
    """A clear error for a label or a short label given twice, a group ``GROUPS`` does not have, or no reference."""
    for field in ("label", "short"):
        names = [getattr(a, field) for a in arms]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"two arms have the same {field}: {twice}")
    unknown = [f"{a.label}: {g!r}" for a in arms for g in a.groups if g not in GROUPS]
    if unknown:
        raise ValueError(f"arms in a group GROUPS does not have ({', '.join(unknown)}); GROUPS: {list(GROUPS)}")
    if SOFTMAX_T1 not in [a.label for a in arms]:
        raise ValueError(f"the arms must include the reference {SOFTMAX_T1!r}")


check_arms(ARMS)


def labels(group: str | None = None) -> list[str]:
    """The labels of ``group``'s arms (every arm's for None), in the order of ``ARMS``."""
    if group is not None and group not in GROUPS:
        raise KeyError(f"notebook 04's study has no group {group!r}; its groups: {list(GROUPS)}")
    return [a.label for a in ARMS if group is None or group in a.groups]


def temperature_labels() -> list[str]:
    return labels("temperatures")


def comparison_labels() -> list[str]:
    return labels("behaviour")


def short_label(label: str) -> str:
    """The tick label of the arm ``label``: 'softmax\nT = 1', 'eps = 0.2\nrho-weighted'..."""
    for a in ARMS:
        if a.label == label:
            return a.short
    raise KeyError(f"notebook 04's study has no arm {label!r}; its arms: {labels()}")


def jobs(b: Budget | None = None) -> dict[str, Job]:
    """Every arm's job at ``b`` (this mode's budget by default), by label, in the order of ``ARMS``."""
    b = b or default_budget()
    return {a.label: a.job(b) for a in ARMS}


TEMPERATURES: tuple[float, ...] = tuple(float(jobs(FULL)[k].config.policy_kwargs["temperature"])
                                        for k in temperature_labels())
"""The temperatures of the group "temperatures" (0.1, 1, 10)."""


def study(progress: bool = True, b: Budget | None = None) -> dict[str, list[TrainResult]]:
    """Run (or load from the cache) every arm on every seed: ``{label: [result per seed]}``, in ``ARMS``'s order."""
    b = b or default_budget()
    js = jobs(b)
    grid = run(run_job, list(js.values()), list(b.seeds), name=CACHE_NAME, progress=progress,
               parse=TrainResult.from_dict)
    return dict(zip(js, grid, strict=True))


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
    study's runs of that seed, whatever the budget): where training starts, computed in a fraction of a second per
    seed (the committed ``04_discrete_seeds`` holds the same numbers, column "entropy of pi, first episode (nats)").
    """
    out: dict[float, list[float]] = {}
    for t in temperatures:
        cfg = dataclasses.replace(config(temperature=t), episodes=1, test_episodes=0)
        out[t] = [float(trained_entropy(train(cfg, s))[0]) for s in seeds]
    return out


# ------------------------------------------------------------------ the student's own experiment
def own_job(temperature: float | None = None, epsilon: float | None = None, b: Budget | None = None) -> Job:
    """The arm the student chooses, at the own experiment's budget: the softmax at ``temperature``, or epsilon-greedy
    with rho at ``epsilon``."""
    if (temperature is None) == (epsilon is None):
        raise ValueError("choose either a temperature or an epsilon (one of the two, not both)")
    if temperature is not None and not temperature > 0:
        raise ValueError(f"the temperature must be > 0, got {temperature!r}")
    if epsilon is not None and not 0 < epsilon <= 1:
        raise ValueError(f"epsilon must be in (0, 1], got {epsilon!r}")
    own = dataclasses.replace(b or default_budget(), episodes=(b or default_budget()).own_episodes, probe_episodes=0)
    if temperature is not None:
        return softmax_job(temperature, own)
    assert epsilon is not None  # one of the two, checked above
    return egreedy_job(epsilon, "importance", own)


@dataclass(frozen=True)
class OwnResult:
    """The student's arm against the softmax at T = 1, paired by seed: every seed's test reward of both."""

    label: str
    """The chosen arm, "softmax, T = ..." or "eps-greedy, eps = ..., rho-weighted"."""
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
        p, n = paired(self.reference, self.mine), len(self.seeds)
        return (f"{n} paired seeds: {self.label} ahead on {p.ahead}, behind on {p.behind}, tied on {p.ties}; "
                f"at 500: {sum(a >= AT_500 for a in self.mine)} of {n} against "
                f"{sum(b >= AT_500 for b in self.reference)} of {n} for {SOFTMAX_T1}.\n"
                f"Exact two-sided sign-flip test of the mean difference: p = {p.p:.3f} "
                f"(with {n} seeds it cannot be below 2 / 2^{n} = {2 / 2 ** n:.4f}).")


def own_experiment(temperature: float | None = None, epsilon: float | None = None,
                   progress: bool = False) -> OwnResult:
    """The chosen arm and the softmax at T = 1, trained and tested alike on ``own_seeds()`` (cached with the study's
    runs, under other seeds)."""
    mine = own_job(temperature, epsilon)
    reference = own_job(temperature=1.0)
    label = softmax_label(temperature) if temperature is not None else egreedy_label(float(epsilon or 0), "importance")
    seeds = own_seeds()
    ours, ref = run(run_job, [mine, reference], seeds, name=CACHE_NAME, progress=progress,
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
def trained_policy(cfg: ReinforceConfig, seed: int = 0, correction: str = "importance") -> D.EpsilonGreedyPolicy:
    """The epsilon-greedy policy at the end of ``train_off_policy(cfg, seed, correction)`` (not tested)."""
    return train_off_policy(dataclasses.replace(cfg, test_episodes=0), seed, correction)[1]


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
    """Entropy of pi over the visited states, and the return, over training at T = 0.1, 1, 10 (one legend below the
    panels: the curves and their bands fill both)."""
    results = results or study()
    labels = temperature_labels()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    learning_curves(axes[0], _curves(results, labels, trained_entropy), window(), centre="median",
                    ylabel=f"entropy of pi, visited states\n(nats, {window()}-episode mean)")
    axes[0].axhline(LN2, color="gray", ls=":", label="log 2 (uniform)")
    axes[0].set_ylim(bottom=0)
    axes[0].set_title("(a) from exploration to exploitation")
    learning_curves(axes[1], _curves(results, labels, _returns), window(), centre="median",
                    ylabel=f"return ({window()}-episode running mean)")
    axes[1].set_title("(b) return, CartPole-v1 (max 500)")
    handles, names = axes[0].get_legend_handles_labels()
    for ax in axes:
        if ax.get_legend() is not None:
            ax.get_legend().remove()
    fig.legend(handles, names, loc="lower center", bbox_to_anchor=(0.5, 0.0), ncol=4, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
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
    for i, eps in enumerate(epsilons()):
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
        med, (low, high, _) = float(np.median(tests)), median_ci(tests)
        ax.errorbar(i + 0.3, med, yerr=[[med - low], [high - med]], color=s["color"], marker="_", ms=14, capsize=4,
                    lw=1.5)
    ax.set_xticks(range(len(labels)), [short_label(k) for k in labels], fontsize=8)
    ax.set(ylabel="test reward (mean of deterministic episodes)", ylim=RETURN_YLIM,
           title="(c) test: argmax h, each seed;\nmedian and its order-statistic interval")
    fig.legend(handles, names, loc="lower left", bbox_to_anchor=(0.04, 0.0), ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.13, 1, 1))
    return fig


def epsilons() -> list[float]:
    """The epsilons of the epsilon-greedy arms, in the order of ``ARMS``, each once."""
    eps = [float(j.config.policy_kwargs["epsilon"]) for j in jobs(FULL).values() if j.correction is not None]
    return list(dict.fromkeys(eps))


def _late(values: Sequence[float], last: int) -> float:
    return float(np.mean(values[-last:]))


def seed_row(label: str, seed: int, result: TrainResult, last: int) -> dict[str, Any]:
    """One seed of one arm: its test rewards (argmax of h, and the policy that acted), 1 if the argmax reached 500,
    the training return and the entropy of pi over the last ``last`` episodes, the entropy of the first episode
    (before any update); for epsilon-greedy, how its per-step weights rho spread over the last ``last`` episodes
    (``helpers.discrete.EpsilonGreedyPolicy.diagnostics``) and the effective sample size of the whole-episode
    weights of the trained policy (``run_job``)."""
    x = result.extras
    row: dict[str, Any] = {
        "arm": label,
        "seed": int(seed),
        "test reward": result.test_return,
        "stochastic test reward": result.stochastic_test_return,
        "at 500": int(result.test_return >= AT_500),
        f"training return, last {last} ep.": _late(result.returns, last),
        f"entropy of pi, last {last} ep. (nats)": _late(trained_entropy(result), last),
        "entropy of pi, first episode (nats)": float(trained_entropy(result)[0]),
    }
    if "rho_ess_share" in x:
        row[f"ESS share of rho, last {last} ep."] = _late(x["rho_ess_share"], last)
        row[f"exploratory share of rho, last {last} ep."] = _late(x["exploratory_rho_share"], last)
    if "whole_episode_ess" in x:
        row["whole-episode ESS"] = float(x["whole_episode_ess"])
        row["probe episodes"] = int(x["probe_episodes"])
    return row


def seed_rows(results: dict[str, list[TrainResult]] | None = None,
              seeds: Sequence[int] | None = None) -> list[dict[str, Any]]:
    """``04_discrete_seeds``: one row per arm and seed (``seed_row``), in the order of ``ARMS`` then of the seeds."""
    results = results or study()
    seeds = list(default_budget().seeds if seeds is None else seeds)
    return [seed_row(k, s, r, window()) for k, rs in results.items() for s, r in zip(seeds, rs, strict=True)]


def summary_row(label: str, results: Sequence[TrainResult], last: int) -> dict[str, Any]:
    """One arm over its seeds: the median test reward with its order-statistic interval and that interval's exact
    coverage (``helpers.stats.median_ci``), the seeds at 500 with their Clopper-Pearson interval
    (``helpers.stats.share_ci``), the mean and std over seeds (the course's report), the median stochastic test
    reward, the late training return and entropy (means over seeds), the median whole-episode ESS (epsilon-greedy)."""
    tests = [r.test_return for r in results]
    low, high, coverage = median_ci(tests)
    at_500 = sum(t >= AT_500 for t in tests)
    share_low, share_high = share_ci(at_500, len(tests))
    m, sd = mean_and_spread(tests)
    row: dict[str, Any] = {
        "method": label,
        "n seeds": len(tests),
        "test reward median": float(np.median(tests)),
        "median CI low": low,
        "median CI high": high,
        "median CI coverage": coverage,
        "seeds at 500": at_500,
        "share at 500 CI low": share_low,
        "share at 500 CI high": share_high,
        "test reward mean": m,
        "test reward std": sd,
        "stochastic test reward median": float(np.median([r.stochastic_test_return for r in results])),
        f"training return, last {last} ep.": mean_and_spread([_late(r.returns, last) for r in results])[0],
        f"entropy of pi, last {last} ep. (nats)": mean_and_spread([_late(trained_entropy(r), last)
                                                                   for r in results])[0],
    }
    if all("whole_episode_ess" in r.extras for r in results):
        row["whole-episode ESS median"] = float(np.median([r.extras["whole_episode_ess"] for r in results]))
    row["train s per seed"] = mean_and_spread([r.seconds for r in results])[0]
    return row


def table_discrete(results: dict[str, list[TrainResult]] | None = None) -> list[dict[str, Any]]:
    """``04_discrete``: one row per arm (``summary_row``); every seed's values are in ``04_discrete_seeds``."""
    results = results or study()
    return [summary_row(k, rs, window()) for k, rs in results.items()]


def table_discrete_seeds() -> list[dict[str, Any]]:
    return seed_rows()


FIGURES: dict[str, Callable[[], Figure]] = {
    "04_temperature": figure_temperature,
    "04_egreedy_gradient": figure_egreedy_gradient,
    "04_entropy": figure_entropy,
    "04_softmax_vs_egreedy": figure_softmax_vs_egreedy,
}
"""The report's figures of this notebook: name -> function drawing it."""
TABLES: dict[str, Callable[[], list[dict[str, Any]]]] = {
    "04_discrete": table_discrete,
    "04_discrete_seeds": table_discrete_seeds,
}
"""The report's tables of this notebook: name -> function returning its rows."""

_SEEDS_TABLE = "04_discrete_seeds"
_TEST = "test reward"
CLAIMS: tuple[Claim, ...] = (
    Claim(id="t1_beats_t01", notebook="04", table=_SEEDS_TABLE, metric=_TEST,
          statement="the softmax at T = 1 tests higher than at T = 0.1, where most seeds collapse to one push",
          first=softmax_label(1.0), second=softmax_label(0.1)),
    Claim(id="t1_vs_t10", notebook="04", table=_SEEDS_TABLE, metric=_TEST, unsettled=True,
          statement="the seeds do not settle whether the softmax at T = 1 tests higher than at T = 10",
          first=softmax_label(1.0), second=softmax_label(10.0)),
    Claim(id="t1_vs_egreedy_005", notebook="04", table=_SEEDS_TABLE, metric=_TEST, unsettled=True,
          statement="the seeds do not settle whether the softmax at T = 1 tests higher than rho-weighted "
                    "epsilon-greedy at eps = 0.05",
          first=softmax_label(1.0), second=egreedy_label(0.05, "importance")),
    Claim(id="t1_vs_egreedy_02", notebook="04", table=_SEEDS_TABLE, metric=_TEST, unsettled=True,
          statement="the seeds do not settle whether the softmax at T = 1 tests higher than rho-weighted "
                    "epsilon-greedy at eps = 0.2",
          first=softmax_label(1.0), second=egreedy_label(0.2, "importance")),
    Claim(id="rho_beats_uncorrected", notebook="04", table=_SEEDS_TABLE, metric=_TEST,
          statement="epsilon-greedy at eps = 0.2 tests higher with the importance weights rho than without them",
          first=egreedy_label(0.2, "importance"), second=egreedy_label(0.2, "none")),
    Claim(id="rho_spread_small_eps", notebook="04", table=_SEEDS_TABLE,
          metric=f"ESS share of rho, last {FULL.window} ep.", direction="less", unsettled=True,
          statement="the seeds do not settle whether the per-step weights rho use a smaller effective share of an "
                    "episode's steps at eps = 0.05 than at eps = 0.2",
          first=egreedy_label(0.05, "importance"), second=egreedy_label(0.2, "importance")),
)
"""The comparative claims of notebook 04's prose, one family (Holm over these six), each on every seed of
``04_discrete_seeds`` and paired (every arm trains on the same seeds): sections 6 (the temperatures) and 8 (softmax
against epsilon-greedy, with and without rho; how the per-step weights spread)."""
