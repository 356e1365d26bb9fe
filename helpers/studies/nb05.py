"""Notebook 05's studies: a one-step actor-critic, REINFORCE, and SB3's PPO and SAC on the same env.

Every arm is a row of ``ARMS`` (its label, short label, job and env-step budget). Every arm is trained on
``ContinuousCartPole-v0`` for a budget in env steps and evaluated the same way during training: on one common grid
(every ``eval_every`` env steps), 10 episodes of the deterministic policy (the Gaussian's mean) from the same start
states for every method (10 copies of the env, seeded from ``helpers.seeds.evaluation``:
``helpers.actor_critic.EvalCopies`` and ``helpers.sb3``), with a clock that stops while it evaluates. So all curves
are "mean deterministic return against env steps" and "against training seconds", and "solved" means the same for
all: ``SOLVED_EVALUATIONS`` (3) consecutive evaluations with a mean of at least 475 (``solved_at``: why 3). After
training, the course's test (100 deterministic episodes) and the stochastic test on the same starts.

* ``actor_critic``: ``helpers.actor_critic.train`` (the notebook's method), and the same with the time limit
  treated as a fall (the slip it measures), on 10 paired seeds;
* ``reinforce``: ``helpers.reinforce.train`` with notebook 02's settings (the course template), b = 20 and the
  learned V(s) baseline, and a third arm, ``reinforce_ac``, with the actor-critic's settings (its policy, gamma,
  learning rates, the learned V(s) baseline): the difference left between it and the actor-critic is the advantage
  (the Monte-Carlo return minus V(s), one update per episode, against the one-step TD error over batches of 32
  steps). All three are evaluated through REINFORCE's ``on_update`` hook;
* ``sb3``: ``helpers.sb3.train``, PPO and SAC with SB3's defaults and with tuned settings (``helpers.sb3.SETTINGS``;
  tuned SAC uses 3-step returns). The tuned settings were chosen on seeds 0-2 (``helpers.sb3.settings.TUNING``).
* ``experiment_runs``: section 11's experiment of the student's own, one SB3 setting changed from SB3's defaults
  (``Experiment``) against those defaults on the same fresh seeds (``EXPERIMENT_SEEDS``, 50-54), paired by seed
  (``experiment_rows``, ``sign_flip_p``); its worked example is the table ``05_experiment``.

Seeds (``default_budget``): every arm runs on some of seeds 5-14 (none of them an SB3 tuning seed; the
actor-critic's settings have no tuning record: ``ac_config``), the first n of them, so that any two arms are paired
on the seeds they share. Budgets: ``ARMS``.

Statistics over seeds (``helpers.stats``): the test reward's median with its order-statistic interval and that
interval's exact coverage, counts (seeds at 500, seeds solved) with Clopper-Pearson intervals, every seed in the
per-seed tables (``seed_rows``: ``05_comparison_seeds``, ``05_truncation_seeds``); steps and seconds to solve as
Kaplan-Meier medians, the seeds never solved censored at their own budget; the family of tests the prose ranks
(``COMPARISONS``: paired sign-flip for test rewards, the logrank for censored times, Holm over the family) in
``05_tests``, whose verdict is "not settled" where the seeds cannot settle it (tuned SAC against tuned PPO on test
reward needs about 50 seeds); evaluation returns at fixed points as median and interquartile range, as the curves
draw them.

Seconds are wall-clock seconds of training on the machine that ran the study, two runs at a time on two cores
(one torch thread each): compare them with each other, not across machines.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from functools import partial
from typing import Any, Literal

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from helpers import plotting
from helpers import sb3 as sb3_module
from helpers.actor_critic import ActorCriticConfig, EvalCopies
from helpers.actor_critic import train as train_actor_critic
from helpers.claims import Claim
from helpers.config import budget
from helpers.evaluation import SOLVED_RETURN, Evaluator
from helpers.experiments import mean_and_spread, run
from helpers.reinforce import ReinforceConfig
from helpers.reinforce import train as reinforce_train
from helpers.results import Evaluations, TrainResult
from helpers.sb3.settings import Algo, SettingsName
from helpers.stats import (
    holm,
    logrank,
    median_ci,
    paired,
    seeds_needed,
    share_ci,
    sign_flip_p,
    sign_test_p,
    time_to_threshold,
)
from helpers.wrappers import make_env

Runs = list[TrainResult]
CACHE_NAME = "nb05"

Family = Literal["actor_critic", "reinforce", "sb3"]


@dataclass(frozen=True)
class Arm:
    """One arm of the notebook: a row of ``ARMS``, from which every label, order, group and budget is read."""

    key: str
    """Short name in code (``results[key]``)."""
    label: str
    """Label in figures and tables (the ``arm``/``method`` column)."""
    short: str
    """Label under the ticks of the time-to-solve figure."""
    family: Family
    """The job that trains it: ``helpers.actor_critic.train``, ``train_reinforce`` or ``train_sb3``."""
    steps: tuple[int, int]
    """Env-step budget (fast, full): every arm trains for env steps, none for a number of episodes."""
    sb3: tuple[Algo, SettingsName] | None = None
    """PPO's or SAC's settings (``helpers.sb3.SETTINGS``), for an SB3 arm."""
    n_seeds: int | None = None
    """Seeds in full mode: the first ``n_seeds`` of its family's (None: the family's number, ``default_budget``)."""
    compared: bool = True
    """In the comparison of section 10 (False: the truncation study's slip only)."""


ARMS: tuple[Arm, ...] = (
    Arm("ac", "actor-critic (one-step TD)", "actor-critic", "actor_critic", (10_000, 100_000)),
    Arm("ac_fall", "truncation as a fall", "AC, limit as a fall", "actor_critic", (10_000, 100_000), compared=False),
    Arm("reinforce_b20", "REINFORCE, b = 20", "REINFORCE, b = 20", "reinforce", (10_000, 100_000)),
    Arm("reinforce_value", "REINFORCE, learned V(s)", "REINFORCE, V(s)", "reinforce", (10_000, 100_000)),
    Arm("reinforce_ac", "REINFORCE, actor-critic's settings", "REINFORCE, AC's settings", "reinforce",
        (10_000, 100_000), n_seeds=10),
    Arm("ppo_default", "PPO, SB3 defaults", "PPO defaults", "sb3", (2048, 50_000), ("ppo", "default")),
    Arm("ppo_tuned", "PPO, tuned", "PPO tuned", "sb3", (2048, 30_000), ("ppo", "tuned")),
    Arm("sac_default", "SAC, SB3 defaults", "SAC defaults", "sb3", (150, 6_000), ("sac", "default"), n_seeds=2),
    Arm("sac_tuned", "SAC, tuned (3-step returns)", "SAC tuned (3-step)", "sb3", (1200, 15_000), ("sac", "tuned")),
)
"""Every arm of the notebook, in the order of its figures and tables (SB3's longest runs are dispatched first:
``sb3``).

Budgets (full mode), chosen for the cost of the whole notebook (about 10 minutes on 2 cores): the actor-critic and
REINFORCE 100k env steps; PPO's defaults 50k (the committed curve is flat at 500 from 50k on; the course used up
to 100k), tuned PPO 30k; SAC about 60 env steps/s with SB3's defaults (one gradient step of three 256-256 networks
per env step: about 17 ms of CPU here), so its defaults get 6k steps on 2 seeds (the curve up to where it is ahead
of PPO's, for "faster at first"; no paired claim on them could be settled on 4 seeds either, the smallest
sign-flip p-value being 2/2^4; an even number of runs keeps both cores busy; the course used 25k), tuned SAC 15k
on 5.

Seeds (full mode): the actor-critic pair of the truncation study and REINFORCE with the actor-critic's settings on
10 (5-14): at 5 paired seeds the sign-flip test cannot go below 2/2^5 = 0.0625, so no paired claim could hold, and
after Holm over ``COMPARISONS`` the smallest p-value must be below 0.05/8, which takes 9 seeds or more; the other
arms on 5 (5-9)."""


def arm(key: str) -> Arm:
    """The arm of ``key``; a clear error for a key ``ARMS`` does not have."""
    for a in ARMS:
        if a.key == key:
            return a
    raise KeyError(f"notebook 05's study has no arm {key!r}; its arms: {[a.key for a in ARMS]}")


METHODS: dict[str, str] = {a.key: a.label for a in ARMS if a.compared}
"""Every arm of the comparison, with its label in figures and tables (from ``ARMS``)."""
SHORT: dict[str, str] = {a.key: a.short for a in ARMS}
"""Labels under the ticks of the time-to-solve figure (from ``ARMS``)."""
SB3_METHODS: dict[str, tuple[Algo, SettingsName]] = {a.key: a.sb3 for a in ARMS if a.sb3 is not None}
"""The SB3 arms and their settings (from ``ARMS``)."""
SB3_ORDER: list[str] = list(SB3_METHODS)
"""The order of the SB3 arms in figures and tables (from ``ARMS``)."""


def style_index(key: str) -> int:
    """The same line style, marker and colour for an arm in every figure (its row of ``ARMS``)."""
    keys = [a.key for a in ARMS]
    return keys.index(key) if key in keys else len(keys)


EVAL_EPISODES = 10
"""Deterministic episodes per evaluation during training, the same for every arm (on 10 copies of the env,
``helpers.actor_critic.EvalCopies`` and ``helpers.sb3``: the same start states for every method)."""

SOLVED_EVALUATIONS = 3
"""k: a run is solved at the k-th of k consecutive evaluations (on the common grid) whose mean is >= 475.

Why 3. One evaluation is a mean of 10 episodes; a policy whose true mean return is 450 (not solved) passes one
with probability about 0.38 (the per-episode returns of such policies: many 500s and a few early falls), so "the
first evaluation >= 475" calls it solved by chance almost surely within a run (one of five evaluations: 0.91).
Three in a row, if evaluations were independent, pass with 0.38^3 = 0.055, and somewhere within a run of 10
evaluations with ``run_probability(0.38, 3, 10)`` = 0.28 (k = 2: 0.67; k = 4: 0.11), while a policy with a true
mean of 490 (a pass probability near 0.9 per evaluation) passes three in a row with 0.73 at its first try. k = 3
keeps the false "solved" rare at a cost of two grid steps (``EVAL_EVERY``) of delay, the same for every method;
a 100-episode mean would cost ten times the evaluation time of k = 1."""


def run_probability(p: float, k: int, n: int) -> float:
    """The chance of at least one run of ``k`` consecutive passes in ``n`` independent evaluations, each a pass
    with probability ``p`` (exact, by the chain over the length of the current run of passes)."""
    if not 0 <= p <= 1 or k < 1 or n < 0:
        raise ValueError(f"need 0 <= p <= 1, k >= 1, n >= 0; got p={p}, k={k}, n={n}")
    state = np.zeros(k + 1)  # state[j]: current run of j passes (j < k), state[k]: a run of k seen
    state[0] = 1.0
    for _ in range(n):
        nxt = np.zeros(k + 1)
        nxt[k] = state[k]
        nxt[0] = (1 - p) * state[:k].sum()
        nxt[1:k + 1] += p * state[:k]
        state = nxt
    return float(state[k])


COURSE_SB3: list[tuple[str, int, float, float]] = [
    ("ppo", 25_000, 168.0, 65.0), ("sac", 25_000, 431.0, 48.0),
    ("ppo", 100_000, 290.0, 88.0), ("sac", 100_000, 434.0, 53.0),
    ("ppo", 100_000, 500.0, 0.0), ("sac", 100_000, 499.0, 5.0),
    ("ppo", 50_000, 500.0, 0.0), ("sac", 50_000, 495.0, 27.0),
]
"""Students' PPO/SAC test rewards (COURSE_FACTS.md): (algo, steps, mean, std over test episodes), one run each."""


# ------------------------------------------------------------------------ budgets
@dataclass(frozen=True)
class Budget:
    """How much every run of the notebook trains."""

    seeds: tuple[int, ...]
    """Seeds of the actor-critic and REINFORCE runs (the truncation study's pairs)."""
    sb3_seeds: tuple[int, ...]
    """Seeds of the PPO and SAC runs, defaults and tuned alike: some of ``seeds`` (so that every arm of the
    comparison is paired with every other on them), none of the seeds the tuned settings were chosen on
    (``helpers.sb3.settings.TUNING``: 0-2)."""
    steps: dict[str, int]
    """Env-step budget per arm (``ARMS``' ``steps``, this mode's)."""
    n_seeds: dict[str, int]
    """Seeds per arm: the first this many of its family's seeds (``ARMS``' ``n_seeds`` in full mode)."""
    eval_every: int
    """Env steps between two evaluations: the common grid of every arm."""
    test_episodes: int
    """Episodes of the final deterministic test (the course: 100)."""


def default_budget() -> Budget:
    """Full: 10 seeds (5-14) for the actor-critic (the truncation study's pairs) and REINFORCE with its settings, 5
    of them (5-9) for the other REINFORCE arms, PPO and SAC (SAC's defaults: 5-6), the env steps of ``ARMS``, an
    evaluation every 2,000 env steps. Fast: seeds 5 and 6 (SB3: 5), tiny budgets (SAC: a few hundred gradient
    steps, its cost per env step being about 25 times PPO's), a smoke test."""
    fast = Budget(seeds=(5, 6), sb3_seeds=(5,), steps={a.key: a.steps[0] for a in ARMS},
                  n_seeds={a.key: 1 if a.family == "sb3" else 2 for a in ARMS}, eval_every=500, test_episodes=20)
    full_seeds = {"actor_critic": 10, "reinforce": 5, "sb3": 5}
    full = Budget(seeds=tuple(range(5, 15)), sb3_seeds=tuple(range(5, 10)), steps={a.key: a.steps[1] for a in ARMS},
                  n_seeds={a.key: a.n_seeds or full_seeds[a.family] for a in ARMS}, eval_every=2000,
                  test_episodes=100)
    return budget(fast=fast, full=full)


def seeds_of(key: str, b: Budget | None = None) -> tuple[int, ...]:
    """The run seeds of arm ``key``: the first ``b.n_seeds[key]`` of its family's (SB3: ``b.sb3_seeds``)."""
    b = b or default_budget()
    family = b.sb3_seeds if arm(key).family == "sb3" else b.seeds
    return tuple(family[: b.n_seeds[key]])


# ---------------------------------------------------------------- the job functions
@dataclass(frozen=True)
class ReinforceEval:
    """A REINFORCE run evaluated during training like the other methods."""

    config: ReinforceConfig
    """The REINFORCE settings (notebook 02's, or the actor-critic's: ``reinforce_ac_config``)."""
    eval_every: int = 2000
    """Env steps between evaluations (at the end of the episode that crosses the mark)."""
    eval_episodes: int = EVAL_EPISODES
    """Deterministic episodes per evaluation."""

    def to_dict(self) -> dict[str, Any]:
        return {"reinforce": self.config.to_dict(), "eval_every": self.eval_every, "eval_episodes": self.eval_episodes,
                "episodes": "copies"}


def train_reinforce(job: ReinforceEval, seed: int) -> TrainResult:
    """``helpers.reinforce.train`` plus the evaluation curve (``evaluations``), as the other methods have.

    The evaluator runs in the ``on_update`` hook (its time is left out of both clocks) on the evaluation episodes
    of every method (``helpers.actor_critic.EvalCopies``), so the training itself is the one notebook 02 runs.
    REINFORCE's policy changes only at an episode's end, so its evaluation at a mark of the grid is the policy after
    the episode that crosses the mark, recorded at that episode's last step (at most one episode late). The first
    point is after the first episode, the last after the last one (the one that reaches ``config.total_steps``).
    ``extras`` gains ``episode_end_steps`` and ``episode_end_seconds``.
    """
    cfg = job.config
    episodes = EvalCopies(partial(make_env, cfg.env_id, cfg.env_kwargs, cfg.wrappers), job.eval_episodes, seed)
    ev = Evaluator(episodes, job.eval_every)
    ends: dict[str, list[float]] = {"episode_end_steps": [], "episode_end_seconds": []}
    n = 0

    def on_update(steps: int, policy: Any) -> None:
        nonlocal n
        n += 1
        ends["episode_end_steps"].append(steps)
        ends["episode_end_seconds"].append(ev.seconds())
        ev(steps, policy, force=n == 1 or cfg.finished(n, steps))

    ev.start()
    out = reinforce_train(cfg, seed, on_update=on_update)
    episodes.close()
    return replace(out, evaluations=ev.evaluations, extras={**out.extras, **ends, "seed": int(seed)})


@dataclass(frozen=True)
class SB3Job:
    """One ``helpers.sb3.train`` run, as plain data (the resolved settings are part of the cache key)."""

    algo: Algo
    """"ppo" or "sac"."""
    settings: SettingsName
    """"default" or "tuned" (``helpers.sb3.SETTINGS``)."""
    total_timesteps: int
    """Training budget in env steps."""
    eval_every: int
    """Env steps between evaluations."""
    n_eval_episodes: int = EVAL_EPISODES
    """Deterministic episodes per evaluation."""
    n_test_episodes: int = 100
    """Episodes of the final test (the course: 100)."""
    eval_envs: int = sb3_module.EVAL_ENVS
    """Copies of the env an evaluation runs on at once (it decides the episodes' start states)."""
    overrides: tuple[tuple[str, Any], ...] = ()
    """Fields of the config changed from ``settings`` (section 11's experiment), as (name, value) pairs."""

    def config(self) -> sb3_module.Config:
        return sb3_module.get_config(self.algo, self.settings, dict(self.overrides))

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        if not self.overrides:  # the comparison's jobs keep the cache key they always had
            del d["overrides"]
        d["config"] = dataclasses.asdict(self.config())
        return d


def train_sb3(job: SB3Job, seed: int) -> TrainResult:
    """``helpers.sb3.train`` with the job's settings, for the cached runner."""
    return sb3_module.train(
        job.algo, job.settings, seed=seed, total_timesteps=job.total_timesteps,
        eval_every=job.eval_every, n_eval_episodes=job.n_eval_episodes, n_test_episodes=job.n_test_episodes,
        eval_envs=job.eval_envs, overrides=dict(job.overrides) or None,
    )


# ------------------------------------------------------------------------ studies
def ac_config(b: Budget | None = None, **changes: Any) -> ActorCriticConfig:
    """The notebook's actor-critic (``ActorCriticConfig`` defaults) with the budget's steps, grid and tests.

    Provenance of its settings (n_steps 32, gamma 0.99, lr 1e-3, critic_lr 5e-3, a learned sigma from 1): set when
    the trainer was written, with no record of a sweep; before this study moved to seeds 5-14 they were scored on
    seeds 0-4, which they may have been chosen on. Read them as untuned settings that work, not as the best ones.
    """
    b = b or default_budget()
    return replace(ActorCriticConfig(), total_steps=b.steps["ac"], eval_every=b.eval_every,
                   eval_episodes=EVAL_EPISODES, test_episodes=b.test_episodes, **changes)


def actor_critic(b: Budget | None = None, progress: bool = True) -> dict[str, Runs]:
    """{"bootstrap": the actor-critic, "truncation as a fall": the slip}, runs over the same seeds (paired)."""
    b = b or default_budget()
    cfgs = {"bootstrap": ac_config(b), arm("ac_fall").label: ac_config(b, bootstrap_truncation=False)}
    res = run(train_actor_critic, list(cfgs.values()), seeds=list(seeds_of("ac", b)), name=CACHE_NAME,
              progress=progress, parse=TrainResult.from_dict)
    return dict(zip(cfgs, res, strict=True))


def reinforce_ac_config(b: Budget | None = None) -> ReinforceConfig:
    """REINFORCE with the actor-critic's settings (``ac_config``), so that what differs is the advantage alone.

    Taken from ``ActorCriticConfig``: the policy and its ``policy_kwargs`` (4-64-1, PyTorch's init, a learned
    sigma from sigma^2 = 1), ``gamma`` (0.99), the actor's ``lr`` (1e-3), the env, and the env-step budget
    (``total_steps``; ``episodes`` is only a cap that this budget always reaches first, every episode
    taking at least one step). The baseline is the learned V(s) with the critic's learning rate
    (``value_lr = critic_lr``, 5e-3) and the critic's network: ``ValueBaseline``'s default hidden size, 64, is
    ``critic_hidden``, PyTorch's init in both. What is left different from the actor-critic, by design: the
    advantage is the Monte-Carlo return-to-go minus V(s) (the return stops at the time limit, no bootstrap),
    the critic regresses on those returns instead of one-step TD targets, and there is one update per episode
    (the loss a mean over its steps) instead of one per batch of 32 steps (``n_steps``) across episodes.
    """
    b = b or default_budget()
    ac = ac_config(b)
    steps = b.steps["reinforce_ac"]
    return replace(ReinforceConfig(), baseline="value", gamma=ac.gamma, lr=ac.lr, value_lr=ac.critic_lr,
                   policy=ac.policy, policy_kwargs=dict(ac.policy_kwargs), env_id=ac.env_id,
                   env_kwargs=dict(ac.env_kwargs), wrappers=ac.wrappers, episodes=steps,
                   total_steps=steps, test_episodes=b.test_episodes)


def reinforce(b: Budget | None = None, progress: bool = True) -> dict[str, Runs]:
    """{"reinforce_b20", "reinforce_value", "reinforce_ac"}: REINFORCE with evaluation, each for its arm's env steps.

    The first two are notebook 02's REINFORCE (the course template: fixed sigma^2 = 5, N(0, 1) init, gamma 0.98,
    lr 5e-3, one update per episode), so they differ from the actor-critic in these settings as well as in the
    advantage; ``reinforce_ac`` (``reinforce_ac_config``) takes the actor-critic's settings, so it differs in the
    advantage only. Every arm trains for env steps (``ReinforceConfig.total_steps``), not for the course's 1000
    episodes: a budget in episodes gives a seed whose episodes stay short fewer env steps, and so censors the poor
    seeds early.
    """
    b = b or default_budget()

    def course(key: str, **changes: Any) -> ReinforceConfig:
        return replace(ReinforceConfig(), episodes=b.steps[key], total_steps=b.steps[key],
                       test_episodes=b.test_episodes, **changes)

    jobs = {
        "reinforce_b20": ReinforceEval(course("reinforce_b20", baseline="constant", baseline_value=20.0),
                                       b.eval_every),
        "reinforce_value": ReinforceEval(course("reinforce_value", baseline="value"), b.eval_every),
        "reinforce_ac": ReinforceEval(reinforce_ac_config(b), b.eval_every),
    }
    out: dict[str, Runs] = {}
    for seeds_ in dict.fromkeys(seeds_of(k, b) for k in jobs):  # one call per set of seeds
        keys_ = [k for k in jobs if seeds_of(k, b) == seeds_]
        res = run(train_reinforce, [jobs[k] for k in keys_], seeds=list(seeds_), name=CACHE_NAME, progress=progress,
                  parse=TrainResult.from_dict)
        out.update(zip(keys_, res, strict=True))
    return {k: out[k] for k in jobs}


def sb3(b: Budget | None = None, progress: bool = True, keys: Sequence[str] | None = None) -> dict[str, Runs]:
    """PPO and SAC, SB3 defaults and tuned: {"ppo_default", "ppo_tuned", "sac_default", "sac_tuned"}, or the
    ``keys`` among them (so that a notebook cell trains only some), in the order of ``ARMS``."""
    b = b or default_budget()
    unknown = sorted(set(keys or ()) - set(SB3_METHODS))
    if unknown:
        raise ValueError(f"unknown SB3 method(s) {unknown}; the methods are {list(SB3_METHODS)}")
    chosen = [k for k in SB3_METHODS if keys is None or k in keys]
    dispatch = sorted(chosen, key=lambda k: SB3_METHODS[k][0] != "sac")  # SAC's long runs first
    out: dict[str, Runs] = {}
    for seeds_ in dict.fromkeys(seeds_of(k, b) for k in dispatch):  # one call per set of seeds, SAC's first
        keys_ = [k for k in dispatch if seeds_of(k, b) == seeds_]
        jobs = [SB3Job(*SB3_METHODS[k], b.steps[k], b.eval_every, n_test_episodes=b.test_episodes) for k in keys_]
        res = run(train_sb3, jobs, seeds=list(seeds_), name=CACHE_NAME, progress=progress,
                  parse=TrainResult.from_dict)
        out.update(zip(keys_, res, strict=True))
    return {k: out[k] for k in chosen}


def all_methods(b: Budget | None = None, progress: bool = True) -> dict[str, Runs]:
    """Every arm of ``METHODS``: {arm: runs over its seeds}."""
    out = {"ac": actor_critic(b, progress)["bootstrap"], **reinforce(b, progress), **sb3(b, progress)}
    return {k: out[k] for k in METHODS}


# ---------------------------------------------------------------------- summaries
def _ordered(results: Mapping[str, Runs]) -> dict[str, Runs]:
    """``results`` in the order of ``METHODS`` (unknown keys last)."""
    return {k: results[k] for k in sorted(results, key=style_index)}


def solved_at(r: TrainResult, target: float = SOLVED_RETURN, k: int = SOLVED_EVALUATIONS
              ) -> tuple[int, float] | None:
    """(env steps, training seconds) at the k-th of the first ``k`` consecutive evaluations whose mean is >=
    ``target`` (``SOLVED_EVALUATIONS``: why k = 3), or None if the run never had ``k`` in a row."""
    ev = _evaluations(r)
    streak = 0
    for i, m in enumerate(ev.mean):
        streak = streak + 1 if m >= target else 0
        if streak == k:
            return int(ev.steps[i]), float(ev.seconds[i])
    return None


def solved_step(r: TrainResult) -> int | None:
    """Env steps to solve (``solved_at``), None if never solved."""
    got = solved_at(r)
    return None if got is None else got[0]


def solved_seconds(r: TrainResult) -> float | None:
    """Training seconds to solve (``solved_at``), None if never solved."""
    got = solved_at(r)
    return None if got is None else got[1]


SOLVED_FIELDS: dict[str, Callable[[TrainResult], int | float | None]] = {
    "solved_step": solved_step, "solved_seconds": solved_seconds}
"""The two clocks of a time to solve: env steps and training seconds."""


def stayed_solved(r: TrainResult, target: float = SOLVED_RETURN) -> float:
    """Share of the evaluations from the one that solved the run (``solved_at``) on that are still >= target (NaN
    if never solved)."""
    got = solved_at(r, target)
    if got is None:
        return float("nan")
    ev = _evaluations(r)
    i = ev.steps.index(got[0])
    return float(np.mean(np.asarray(ev.mean[i:]) >= target))


def _evaluations(r: TrainResult) -> Evaluations:
    if r.evaluations is None:
        raise ValueError("a run without an evaluation curve (every method of this notebook has one)")
    return r.evaluations


def curve(runs: Runs, x: str = "steps", n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Evaluation curves of the seeds on one grid: x = ``"steps"`` (env steps) or ``"seconds"`` (training)."""
    if x not in ("steps", "seconds"):
        raise ValueError(f"x must be 'steps' or 'seconds', got {x!r}")
    xs = [np.asarray(getattr(_evaluations(r), x), dtype=float) for r in runs]
    return plotting.on_grid(xs, [_evaluations(r).mean for r in runs], n=n)


def value_at(runs: Runs, point: float, x: str = "steps") -> np.ndarray:
    """Each seed's evaluation return interpolated at ``point`` (NaN where the run ended before it)."""
    out = []
    for r in runs:
        xs = np.asarray(getattr(_evaluations(r), x), dtype=float)
        out.append(float(np.interp(point, xs, _evaluations(r).mean)) if point <= xs[-1] else float("nan"))
    return np.array(out)


def _fmt(m: float, s: float) -> str:
    return "n/a" if not np.isfinite(m) else f"{m:.1f} ± {s:.1f}"


def _mean_sd(values: Sequence[float | None]) -> tuple[float, float]:
    vals = [v for v in values if v is not None and np.isfinite(v)]
    return mean_and_spread(vals) if vals else (float("nan"), float("nan"))


def _field(field: str) -> Callable[[TrainResult], int | float | None]:
    if field not in SOLVED_FIELDS:
        raise ValueError(f"field must be 'solved_step' or 'solved_seconds', got {field!r}")
    return SOLVED_FIELDS[field]


def budget_of(r: TrainResult, field: str) -> float:
    """A run's own budget in the unit of ``field`` ("solved_step": its env steps; "solved_seconds": its training
    seconds), where a seed that was never solved is censored. A solved run's budget is never below its solved time
    (the evaluation clock and the training clock are read apart, so they may differ by a hair)."""
    got = _field(field)(r)
    total = float(r.steps if field == "solved_step" else r.seconds)
    return total if got is None else max(total, float(got))


def time_to_solve(r: TrainResult, field: str) -> tuple[float, bool]:
    """(time, solved): the time to solve in ``field``'s unit, or the run's own budget (censored) if never solved."""
    got = _field(field)(r)
    return (float(got), True) if got is not None else (budget_of(r, field), False)


def time_to_475(runs: Runs, field: str) -> dict[str, Any]:
    """``helpers.stats.time_to_threshold`` of the runs' times to solve, each unsolved seed censored at its budget."""
    return time_to_threshold([_field(field)(r) for r in runs], [budget_of(r, field) for r in runs])


def _km(runs: Runs, field: str, digits: int | None) -> int | float | str:
    median = time_to_475(runs, field)["median"]
    if median is None:
        return "not by half"
    return round(median) if digits is None else round(median, digits)


def _seed(r: TrainResult) -> int:
    seed = r.extras.get("seed")
    if seed is None:
        raise ValueError("a run without its seed in extras (every trainer of this notebook records it)")
    return int(seed)


def seed_rows(results: Mapping[str, Runs] | None = None, labels: Mapping[str, str] | None = None
              ) -> list[dict[str, Any]]:
    """The per-seed long table: one row per arm and seed, with ``arm`` (its label), ``seed``, ``test reward``,
    ``stochastic test reward``, ``steps to solve`` and ``seconds to solve`` (``solved_at``; a run never solved
    gets its own budget, censored) and ``solved`` (1, or 0 for censored)."""
    results = results if results is not None else all_methods(progress=False)
    labels = labels or {}
    rows = []
    for key, runs in _ordered(results).items():
        for r in runs:
            steps, done = time_to_solve(r, "solved_step")
            seconds, _ = time_to_solve(r, "solved_seconds")
            rows.append({"arm": labels.get(key, METHODS.get(key, key)), "seed": _seed(r),
                         "test reward": round(r.test_return, 2),
                         "stochastic test reward": round(r.stochastic_test_return, 2),
                         "steps to solve": int(steps), "seconds to solve": round(seconds, 2), "solved": int(done)})
    return rows


def _median_columns(values: Sequence[float], what: str) -> dict[str, Any]:
    """``<what> median`` with its order-statistic interval and the interval's exact coverage (``median_ci``)."""
    lo, hi, coverage = median_ci(values)
    return {f"{what}_median": round(float(np.median(values)), 1), f"{what}_median_ci_low": round(lo, 1),
            f"{what}_median_ci_high": round(hi, 1), f"{what}_median_ci_coverage": round(coverage, 4)}


def _share_columns(k: int, n: int, what: str) -> dict[str, Any]:
    """``<what>`` as "k/n" and its Clopper-Pearson 95% interval (``share_ci``)."""
    lo, hi = share_ci(k, n)
    return {what: f"{k}/{n}", f"{what}_ci_low": round(lo, 2), f"{what}_ci_high": round(hi, 2)}


def comparison_rows(results: Mapping[str, Runs] | None = None) -> list[dict[str, Any]]:
    """One row per arm: test reward, steps and seconds to solve, how many seeds got there, stability.

    Test reward over seeds: mean, std and minimum; the median with its distribution-free order-statistic 95%
    interval and that interval's exact coverage (``helpers.stats.median_ci``: at 5 seeds [min, max], 93.75 %); the
    seeds at 500 with a Clopper-Pearson interval (``share_ci``); the stochastic test's median. Every seed's value is
    in the per-seed table (``seed_rows``). Steps and seconds to solve (``solved_at``: k consecutive evaluations >=
    475): the Kaplan-Meier median (``helpers.stats.time_to_threshold``), a seed never solved counted as "later
    than its own budget", "not by half" when fewer than half the seeds got there; the seeds solved with their
    Clopper-Pearson interval.
    """
    results = results if results is not None else all_methods(progress=False)
    rows = []
    for key, runs in _ordered(results).items():
        tests = [r.test_return for r in runs]
        solved = [r for r in runs if solved_at(r) is not None]
        t_m, t_s = _mean_sd(tests)
        tr_m, _ = _mean_sd([r.seconds for r in runs])
        stay = [stayed_solved(r) for r in solved]
        stochastic = [r.stochastic_test_return for r in runs]
        rows.append({
            "method": METHODS.get(key, key),
            "n_seeds": len(runs),
            "budget_steps": int(np.mean([r.steps for r in runs])),
            "train_seconds": round(tr_m, 1),
            "steps_per_second": round(float(np.mean([r.steps / r.seconds for r in runs]))),
            "test_mean": round(t_m, 1),
            "test_std": round(t_s, 1),
            "test_min": round(float(np.min(tests)), 1),
            **_median_columns(tests, "test"),
            **_share_columns(sum(t >= 500.0 for t in tests), len(runs), "seeds_at_500"),
            "stochastic_test_median": (round(float(np.median(stochastic)), 1) if np.all(np.isfinite(stochastic))
                                       else "n/a"),
            **_share_columns(len(solved), len(runs), "seeds_solved"),
            "steps_to_solve_km_median": _km(runs, "solved_step", None),
            "seconds_to_solve_km_median": _km(runs, "solved_seconds", 1),
            "evals_still_solved": f"{100 * np.mean(stay):.0f}%" if stay else "n/a",
        })
    return rows


# ------------------------------------------------------------------ tests between arms
Metric = Literal["test reward", "steps to solve", "seconds to solve"]
_METRIC_FIELDS: dict[str, str] = {"steps to solve": "solved_step", "seconds to solve": "solved_seconds"}


@dataclass(frozen=True)
class Comparison:
    """A comparison the notebook's prose ranks: arm ``first`` against arm ``second`` on ``metric``.

    Test reward: paired by seed, the exact sign-flip test (``helpers.stats.paired``) on the seeds both arms ran on.
    A time to solve: censored (a seed never solved is "later than its budget"), the two-sided logrank test
    (``helpers.stats.logrank``), which compares the two sets of times as independent samples and
    so ignores the pairing by seed; beside it, the paired view: on the shared seeds, how often ``first`` was solved
    earlier, later, or the pair cannot be ordered (both never solved, or one never solved within a budget shorter
    than the other's time), and the exact sign test on the ordered pairs.
    """

    first: str
    second: str
    metric: Metric


COMPARISONS: tuple[Comparison, ...] = (
    Comparison("ac", "ac_fall", "test reward"),
    Comparison("ac", "reinforce_ac", "test reward"),
    Comparison("ac", "reinforce_ac", "steps to solve"),
    Comparison("ac", "reinforce_value", "steps to solve"),
    Comparison("ppo_tuned", "ppo_default", "steps to solve"),
    Comparison("sac_tuned", "ppo_tuned", "test reward"),
    Comparison("sac_tuned", "ppo_tuned", "steps to solve"),
    Comparison("sac_tuned", "ppo_tuned", "seconds to solve"),
)
"""The family of notebook 05's tests (Holm over all of them): the truncation cost, the actor-critic against
REINFORCE, and the rankings of the SB3 arms."""

ALPHA = 0.05
"""The family's level after Holm's adjustment."""


def _by_seed(runs: Runs) -> dict[int, TrainResult]:
    return {_seed(r): r for r in runs}


def _ordered_pairs(a: Runs, b: Runs, field: str) -> tuple[int, int, int]:
    """On the shared seeds: (first solved earlier, first solved later, pairs that cannot be ordered)."""
    ra, rb = _by_seed(a), _by_seed(b)
    earlier = later = undecided = 0
    for s in sorted(set(ra) & set(rb)):
        (ta, da), (tb, db) = time_to_solve(ra[s], field), time_to_solve(rb[s], field)
        if da and (ta < tb or (not db and ta <= tb)):
            earlier += 1
        elif db and (tb < ta or (not da and tb <= ta)):
            later += 1
        else:
            undecided += 1
    return earlier, later, undecided


def _test_reward_row(a: Runs, b: Runs) -> dict[str, Any]:
    ra, rb = _by_seed(a), _by_seed(b)
    shared = sorted(set(ra) & set(rb))
    if not shared:
        raise ValueError("a paired comparison needs seeds both arms ran on; these arms share none")
    x, y = [ra[s].test_return for s in shared], [rb[s].test_return for s in shared]
    diffs = np.subtract(x, y)  # first - second, seed by seed
    one = len(shared) == 1  # one pair: no test (p = 1), the difference alone
    p = 1.0 if one else paired(y, x).p
    needed = seeds_needed(diffs) if np.any(diffs != 0) else None
    return {"design": f"paired on {len(shared)} shared seeds, exact sign-flip test", "n": len(shared),
            "first ahead": int(np.sum(diffs > 0)), "first behind": int(np.sum(diffs < 0)),
            "median difference": round(float(np.median(diffs)), 1), "p": p,
            "direction": 1 if np.mean(diffs) > 0 else -1 if np.mean(diffs) < 0 else 0,
            "seeds for 80% power": needed if needed is not None else "more than 100"}


def _time_row(a: Runs, b: Runs, field: str) -> dict[str, Any]:
    ta = [time_to_solve(r, field) for r in a]
    tb = [time_to_solve(r, field) for r in b]

    p, z = logrank(ta, tb)  # z > 0: the first arm is solved sooner
    earlier, later, undecided = _ordered_pairs(a, b, field)
    sign_p = sign_test_p(earlier, later)
    return {"design": f"censored, logrank on {len(a)} and {len(b)} seeds (ignores the pairing by seed)",
            "n": f"{len(a)}, {len(b)}", "first ahead": earlier, "first behind": later,
            "pairs not ordered": undecided, "paired sign test p": _p_value(sign_p), "p": p,
            "direction": 1 if z > 0 else -1 if z < 0 else 0}



def _p_value(p: float) -> float:
    """A p-value to 3 significant digits for the tables (a small p stays readable: 3.2e-06, never 0)."""
    return float(f"{p:.3g}")


def family_rows(results: Mapping[str, Runs] | None = None,
              comparisons: Sequence[Comparison] = COMPARISONS) -> list[dict[str, Any]]:
    """One row per comparison of ``comparisons`` (a family: Holm over all of them), with its design, its counts, its
    p-value and Holm's, and the verdict: which arm the family's test ranks first at ``ALPHA``, or "not settled".

    "first ahead"/"first behind" count seeds (test reward: the first arm scored more/less; a time: solved
    earlier/later); the direction of a time is the sooner one. Rows of arms absent from ``results`` are left out.
    """
    if results is None:
        results = {**all_methods(progress=False), "ac_fall": actor_critic(progress=False)[arm("ac_fall").label]}
    chosen = [c for c in comparisons if c.first in results and c.second in results]
    rows = []
    for c in chosen:
        a, b = results[c.first], results[c.second]
        body = _test_reward_row(a, b) if c.metric == "test reward" else _time_row(a, b, _METRIC_FIELDS[c.metric])
        rows.append({"first": arm(c.first).label, "second": arm(c.second).label, "metric": c.metric, **body})
    adjusted = holm([r["p"] for r in rows]) if rows else []
    for r, p_holm in zip(rows, adjusted, strict=True):
        word = "scores more" if r["metric"] == "test reward" else "is solved sooner"
        direction = r.pop("direction")
        r["p"], r["Holm p"] = _p_value(r["p"]), _p_value(p_holm)
        r["verdict"] = ("not settled" if p_holm >= ALPHA or direction == 0
                        else f"{r['first'] if direction > 0 else r['second']} {word}")
    return rows


def test_means(results: Mapping[str, Runs]) -> dict[str, float]:
    """Each method's mean test reward over its seeds, keyed by its label (the ``method`` column of the tables), for
    ``helpers.plotting.fast_vs_full``."""
    return {METHODS.get(k, k): float(np.mean([r.test_return for r in runs])) for k, runs in _ordered(results).items()}


def median_iqr(values: Sequence[float] | np.ndarray) -> str:
    """"median [25th percentile, 75th percentile]" over the seeds, as the curves draw them; "n/a" if any is NaN."""
    v = np.asarray(values, dtype=float)
    if v.size == 0 or not np.all(np.isfinite(v)):
        return "n/a"
    q1, q2, q3 = np.percentile(v, [25, 50, 75])
    return f"{q2:.1f} [{q1:.1f}, {q3:.1f}]"


def returns_at_rows(results: Mapping[str, Runs] | None = None, keys: Sequence[str] | None = None,
                    steps: Sequence[int] | None = None, seconds: Sequence[float] | None = None) -> list[dict[str, Any]]:
    """Median [interquartile range] (over seeds) of the evaluation return at fixed env steps and training seconds.

    The evidence for the claims about PPO and SAC: who is ahead at a given
    number of steps, and at a given wall time; the statistics the curves
    draw. ``n/a`` past a run's budget.
    """
    results = results if results is not None else all_methods(progress=False)
    keys = keys or [k for k in ("ppo_default", "sac_default", "ppo_tuned", "sac_tuned") if k in results]
    steps = steps or budget(fast=(1000, 2000, 4000), full=(2000, 5000, 10_000, 15_000, 30_000, 50_000))
    seconds = seconds or budget(fast=(5.0, 10.0), full=(10.0, 30.0, 60.0, 120.0, 300.0))
    rows = []
    for k in keys:
        runs = results[k]
        row: dict[str, Any] = {"method": METHODS.get(k, k), "n_seeds": len(runs)}
        for p in steps:
            row[f"at {p // 1000}k steps"] = median_iqr(value_at(runs, p, "steps"))
        for s in seconds:
            row[f"at {s:g} s"] = median_iqr(value_at(runs, s, "seconds"))
        rows.append(row)
    return rows


def catch_up_step(leader: Runs, follower: Runs) -> float | None:
    """First env step at which ``follower``'s median curve reaches ``leader``'s median return at its last step.

    With PPO as follower and SAC (defaults, at the end of its budget) as leader: where PPO
    "catches up". None if it never does within its budget.
    """
    gl, yl = curve(leader, "steps")
    level = float(np.median(yl, 0)[-1])
    gf, yf = curve(follower, "steps")
    idx = np.nonzero(np.median(yf, 0) >= level)[0]
    return float(gf[idx[0]]) if len(idx) else None


def _at(runs: Runs, point: float, x: str = "steps") -> str:
    out = median_iqr(value_at(runs, point, x))
    return "n/a (past the budget)" if out == "n/a" else out


def claims_evidence(results: Mapping[str, Runs] | None = None) -> list[str]:
    """The evidence these runs hold on the course report's two claims about PPO and SAC (SB3 defaults), one line each.

    1. "SAC is faster at first, PPO catches up after about 50k steps";
    2. "given enough time SAC would yield a better mean return".
    Evaluation returns (10 deterministic episodes) are median [interquartile range]
    over seeds, as the curves and ``returns_at_rows`` give them; the final test
    reward (100 episodes), the claim being about a mean, is mean ± std with the
    median [IQR] beside it; all computed from ``results``. Evidence only: whether it supports a claim, contradicts
    it or cannot test it is the notebook's written question.
    """
    results = results if results is not None else sb3(progress=False)
    ppo, sac = results["ppo_default"], results["sac_default"]
    sac_end = min(r.steps for r in sac)
    early = [p for p in (2_000, 5_000, 10_000, sac_end) if p <= sac_end]
    lines = ["**Claim 1a, SAC is faster at first** (evaluation return at equal env steps, SAC vs PPO, both SB3 "
             "defaults): " + "; ".join(f"{p:,} steps: SAC {_at(sac, p)} vs PPO {_at(ppo, p)}" for p in early) + "."]
    catch = catch_up_step(sac, ppo)
    level = float(np.median(curve(sac, "steps")[1], 0)[-1])
    ppo_end = min(r.steps for r in ppo)
    lines.append(
        f"**Claim 1b, PPO catches up after about 50k steps**: SAC's defaults trained for {sac_end:,} env steps, "
        f"PPO's for {ppo_end:,}. SAC's median evaluation return at the end of its budget is {level:.0f}; PPO's "
        "median curve first reaches that level at "
        + (f"{catch:,.0f} steps." if catch is not None else f"no point of its {ppo_end:,} steps."))
    t_ppo, t_sac = [r.test_return for r in ppo], [r.test_return for r in sac]
    s_ppo, s_sac = _mean_sd([r.seconds for r in ppo]), _mean_sd([r.seconds for r in sac])
    sac_seconds = s_sac[0]
    lines.append(
        "**Claim 2, given enough time SAC yields a better mean return**: final test reward "
        f"({len(sac[0].test_returns)} deterministic episodes), SAC after {sac_end:,} steps "
        f"{_fmt(*_mean_sd(t_sac))} (median {median_iqr(t_sac)}) in {s_sac[0]:.0f} ± {s_sac[1]:.0f} s, "
        f"PPO after {min(r.steps for r in ppo):,} steps {_fmt(*_mean_sd(t_ppo))} (median {median_iqr(t_ppo)}) in "
        f"{s_ppo[0]:.0f} ± {s_ppo[1]:.0f} s. At equal wall time ({sac_seconds:.0f} s, SAC's whole run) PPO's "
        f"evaluation return is {_at(ppo, min(sac_seconds, min(_evaluations(r).seconds[-1] for r in ppo)), 'seconds')}"
        + (" (PPO's runs ended earlier: its last point)" if sac_seconds > min(_evaluations(r).seconds[-1] for r in ppo)
           else "") + ".")
    return lines


# ------------------------------------------------------------------------ figures
def _solved_line(ax: Axes) -> None:
    ax.axhline(SOLVED_RETURN, color="0.4", lw=0.8, ls=":")
    ax.text(ax.get_xlim()[0], SOLVED_RETURN + 6, " solved (475)", fontsize=7, color="0.3", va="bottom")


COURSE_MARKS_REACH = 1.3
"""The course's marks are drawn where they lie within this factor of the longest run's env steps; the others are
named in a note, so that a short run's curves are not squeezed into a corner by marks far beyond them."""


def _course_marks(ax: Axes, run_end: float) -> None:
    """The course reports' PPO and SAC results within reach of ``run_end`` env steps, and a note on the others."""
    beyond = sorted({st for _, st, _, _ in COURSE_SB3 if st > COURSE_MARKS_REACH * run_end})
    for algo, marker, dx in (("ppo", "x", -0.0075), ("sac", "^", 0.0075)):
        pts = [(st, m, sd) for a, st, m, sd in COURSE_SB3 if a == algo and st not in beyond]
        if pts:
            ax.errorbar([st + dx * run_end for st, _, _ in pts], [m for _, m, _ in pts],
                        yerr=[sd for _, _, sd in pts], fmt=marker, color="0.35", mfc="none", ms=6, capsize=3, lw=1,
                        label=f"course reports, {algo.upper()}: one run each (± over test episodes)")
    if beyond:
        ax.set_xlim(0, run_end * 1.02)
        ax.text(0.99, 0.98, "course reports at " + ", ".join(f"{st // 1000}k" for st in beyond) + " env steps lie "
                f"beyond this run's {run_end:,.0f}: not drawn", transform=ax.transAxes, ha="right", va="top",
                fontsize=7, color="0.3")


def curves_figure(results: Mapping[str, Runs], keys: Sequence[str], x: str, title: str,
                  course: bool = False) -> Figure:
    """Evaluation return (median and interquartile band over seeds, each seed thin) of ``keys`` against env steps
    or seconds: the statistics of ``returns_at_rows``. With ``course``, the course reports' results against env
    steps, those within reach of the runs (``COURSE_MARKS_REACH``). The legend sits to the right of the axes."""
    fig, ax = plt.subplots(figsize=(10.5, 4.2))
    for k in keys:
        grid, ys = curve(results[k], x)
        plotting.band(ax, grid, ys, METHODS.get(k, k), style_index(k), centre="median")
    if course and x == "steps":
        _course_marks(ax, max(float(_evaluations(r).steps[-1]) for k in keys for r in results[k]))
    if x == "seconds":
        ax.set_xscale("log")
        ax.set_xlim(left=0.5)
    ax.set(xlabel="env steps" if x == "steps" else "training wall-clock seconds (log scale, evaluation excluded)",
           ylabel=f"return of the deterministic policy\n(mean of {EVAL_EPISODES} episodes)", ylim=plotting.RETURN_YLIM,
           title=title)
    _solved_line(ax)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    return fig


def ac_vs_reinforce_figure(results: Mapping[str, Runs] | None = None) -> Figure:
    """The actor-critic and REINFORCE (b = 20, learned V(s), and with the actor-critic's settings): evaluation
    return (median and interquartile band over seeds) over env steps and over seconds. The arms of ``results``
    among these four are drawn (``reinforce_ac`` isolates the advantage: ``reinforce_ac_config``)."""
    results = results if results is not None else {
        "ac": actor_critic(progress=False)["bootstrap"], **reinforce(progress=False)}
    keys = [k for k in ("ac", "reinforce_ac", "reinforce_b20", "reinforce_value") if k in results]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    for ax, x in zip(axes, ("steps", "seconds"), strict=True):
        for k in keys:
            grid, ys = curve(results[k], x)
            plotting.band(ax, grid, ys, METHODS[k], style_index(k), centre="median")
        ax.set(xlabel="env steps" if x == "steps" else "training wall-clock seconds (evaluation excluded)",
               ylabel=f"return of the deterministic policy\n(mean of {EVAL_EPISODES} episodes)",
               ylim=plotting.RETURN_YLIM)
        _solved_line(ax)
    axes[0].set_title("against env steps", fontsize=10)
    axes[1].set_title("against wall-clock time", fontsize=10)
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, fontsize=8, loc="lower center", ncol=len(keys), frameon=False)  # below, off the curves
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def truncation_figure(results: Mapping[str, Runs] | None = None) -> Figure:
    """Bootstrapping at the time limit versus treating it as a fall: evaluation return, and the critic's mean V(s)."""
    results = results if results is not None else actor_critic(progress=False)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 4.0))
    for i, (label, runs) in enumerate(results.items()):
        grid, ys = curve(runs, "steps")
        plotting.band(ax, grid, ys, label, i, centre="median")
        n = min(len(r.extras["values"]) for r in runs)
        n_steps = runs[0].steps / len(runs[0].extras["values"])
        x = (np.arange(n) + 1) * n_steps
        ys2 = np.array([plotting.running_mean(r.extras["values"][:n], 50) for r in runs])
        plotting.band(ax2, x, ys2, label, i, centre="median")
    gamma = ActorCriticConfig().gamma
    ax2.axhline(1 / (1 - gamma), color="0.4", lw=0.8, ls=":")
    ax2.text(0, 1 / (1 - gamma) + 1, f" 1 / (1 - gamma) = {1 / (1 - gamma):.0f}: the value of balancing forever",
             fontsize=7, color="0.3", va="bottom")
    ax.set(xlabel="env steps", ylabel=f"return of the deterministic policy\n(mean of {EVAL_EPISODES} episodes)",
           ylim=plotting.RETURN_YLIM, title="evaluation return")
    _solved_line(ax)
    ax2.set(xlabel="env steps", ylabel="mean V_w(s) over the batch\n(50-update running mean)",
            title="what the critic believes a state is worth")
    for a in (ax, ax2):
        a.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig


def _censored(ax: Axes, ys: np.ndarray, caps: Sequence[float], s: dict[str, Any], gid: str) -> None:
    """Seeds never solved: open markers at their own budgets, each with an arrow to the right ("> budget")."""
    dots = ax.scatter(caps, ys, facecolors="none", edgecolors=s["color"], marker=s["marker"], s=30, zorder=3)
    dots.set_gid(gid)
    for y, cap in zip(ys, caps, strict=True):
        ax.annotate("", xy=(cap * 1.9, y), xytext=(cap * 1.08, y),
                    arrowprops={"arrowstyle": "->", "color": s["color"], "lw": 0.9})


def time_to_solve_figure(results: Mapping[str, Runs] | None = None) -> Figure:
    """Env steps and seconds to solve (``solved_at``), per seed, and the Kaplan-Meier median over the seeds.

    One row per arm, its label written horizontally at the left (with the seeds solved / seeds), the times on a
    log axis. A seed never solved is an open marker at its own run's budget (its env steps, its training seconds)
    with an arrow to the right: its time is "more than its budget", not one common ceiling. The bar is the
    Kaplan-Meier median of ``time_to_475`` (those seeds censored at their budgets), absent when fewer than half got
    there. The censored markers carry the gid ``"censored:<method>"``.
    """
    results = _ordered(results if results is not None else all_methods(progress=False))
    keys = list(results)
    fig, axes = plt.subplots(1, 2, figsize=(12, 0.55 * len(keys) + 1.9), sharey=True)
    for ax, (field, unit) in zip(axes, (("solved_step", "env steps"), ("solved_seconds", "training seconds")),
                                 strict=True):
        labels = []
        for i, k in enumerate(keys):
            s = plotting.style(style_index(k))
            runs = results[k]
            times = [_field(field)(r) for r in runs]
            got = np.array([t for t in times if t is not None], dtype=float)
            caps = [budget_of(r, field) for r, t in zip(runs, times, strict=True) if t is None]
            jitter = np.linspace(-0.25, 0.25, len(runs)) if len(runs) > 1 else np.zeros(1)
            if len(got):
                ax.scatter(got, i + jitter[: len(got)], color=s["color"], marker=s["marker"], s=22, alpha=0.8,
                           zorder=3)
            if caps:
                _censored(ax, i + jitter[len(got):], caps, s, f"censored:{k}")
            km = time_to_475(runs, field)["median"]
            if km is not None:
                ax.plot([km] * 2, [i - 0.35, i + 0.35], color=s["color"], lw=2)
            labels.append(f"{SHORT.get(k, k)} ({len(got)}/{len(runs)})")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())  # decades only: the minor labels run into one another
        top = max(budget_of(r, field) for runs in results.values() for r in runs)
        ax.set_xlim(right=top * 2.5)
        ax.set_yticks(range(len(keys)), labels, fontsize=9)
        ax.set_ylim(len(keys) - 0.5, -0.5)
        ax.grid(axis="x", which="major", lw=0.4, alpha=0.5)
        ax.set_xlabel(f"{unit} to solve (log scale)", fontsize=9)
        ax.set_title(f"{unit} to solve, per seed", fontsize=10)
    axes[0].set_ylabel("arm (seeds solved / seeds)", fontsize=9)
    fig.suptitle(f"solved: {SOLVED_EVALUATIONS} consecutive evaluations with a mean >= {SOLVED_RETURN:.0f}; open "
                 "marker with an arrow: never solved, drawn at that run's own budget (> budget); bar: Kaplan-Meier "
                 "median, the unsolved seeds censored at their budgets", fontsize=8.5, wrap=True)
    fig.tight_layout()
    return fig


def fig_ppo_sac_steps() -> Figure:
    """PPO and SAC, SB3 defaults and tuned, against env steps (the course report's Figure 4, over seeds)."""
    return curves_figure(sb3(progress=False), SB3_ORDER, "steps",
                         "PPO and SAC against env steps (median and IQR over seeds, thin: each seed)", course=True)


def fig_ppo_sac_seconds() -> Figure:
    """The same runs against training wall-clock seconds (the course report's Figure 5, over seeds)."""
    return curves_figure(sb3(progress=False), SB3_ORDER, "seconds",
                         "PPO and SAC against wall-clock time (median and IQR over seeds, up to the fastest "
                         "seed's end)")


def fig_actor_critic_vs_reinforce() -> Figure:
    """The one-step actor-critic against REINFORCE, over env steps and over seconds."""
    return ac_vs_reinforce_figure()


def fig_truncation() -> Figure:
    """The actor-critic bootstrapping at the time limit versus treating it as a fall."""
    return truncation_figure()


def fig_time_to_solve() -> Figure:
    """Env steps and seconds to a mean return of 475 for every method, per seed."""
    return time_to_solve_figure()


# ------------------------------------------------------------------------- tables
def table_comparison() -> list[dict[str, Any]]:
    """Every arm: test reward (mean, std, min; the median with its order-statistic interval and coverage; seeds at
    500 with Clopper-Pearson), Kaplan-Meier steps and seconds to solve, seeds solved, stability (comparison_rows)."""
    return comparison_rows()


def table_comparison_seeds() -> list[dict[str, Any]]:
    """Every arm's every seed: test rewards, times to solve (censored at the run's budget) and solved 0/1."""
    return seed_rows()


def table_tests() -> list[dict[str, Any]]:
    """The family of notebook 05's tests (``COMPARISONS``), each with its design, p-value, Holm's and a verdict."""
    return family_rows()


def table_settings() -> list[dict[str, Any]]:
    """SB3's default and the tuned settings of PPO and SAC, and the budgets and seeds of this study."""
    rows: list[dict[str, Any]] = [dict(r) for r in sb3_module.settings_table()]
    b = default_budget()
    for algo in ("ppo", "sac"):
        d, t = b.steps[f"{algo}_default"], b.steps[f"{algo}_tuned"]
        rows.append({"algo": algo.upper(), "setting": "total_timesteps (this study)", "default": f"{d:,}",
                     "tuned": f"{t:,}", "changed": "*" if d != t else "", "meaning": "training budget in env steps"})
        rows.append({"algo": algo.upper(), "setting": "eval_every (this study)", "default": f"{b.eval_every:,}",
                     "tuned": f"{b.eval_every:,}", "changed": "",
                     "meaning": f"env steps between evaluations ({EVAL_EPISODES} deterministic episodes), the grid "
                                "of every arm of this notebook"})
        tuned_on = ", ".join(map(str, sb3_module.settings.TUNING[algo].seeds))
        scored = {kind: seed_list(seeds_of(f"{algo}_{kind}", b)) for kind in ("default", "tuned")}
        rows.append({"algo": algo.upper(), "setting": "seeds (this study)", "default": scored["default"],
                     "tuned": scored["tuned"],
                     "changed": "", "meaning": f"seeds scored here; the tuned settings were chosen on seeds "
                                               f"{tuned_on}, none of them scored"})
    return rows


def seed_list(seeds_: Sequence[int]) -> str:
    """"1 seed: 5", "5 seeds: 5, 6, 7, 8, 9": how many, then which (a bare "5" reads as a count)."""
    return f"{len(seeds_)} seed{'s' if len(seeds_) != 1 else ''}: {', '.join(map(str, seeds_))}"


def table_truncation() -> list[dict[str, Any]]:
    """The actor-critic bootstrapping at the time limit, and the same agent taking it for a fall (comparison_rows),
    on the same seeds; the paired test of the two is the first row of ``05_tests``."""
    return comparison_rows(actor_critic(progress=False))


def table_truncation_seeds() -> list[dict[str, Any]]:
    """The truncation study's every seed (``seed_rows``), both agents on the same seeds."""
    return seed_rows(actor_critic(progress=False))


def table_claims() -> list[dict[str, Any]]:
    """Evaluation return of PPO and SAC at fixed env steps and at fixed training seconds (median [IQR] over seeds)."""
    return returns_at_rows()


# ------------------------------------------------------------- your own experiment
EXPERIMENT_SEEDS = (50, 51, 52, 53, 54)
"""Seeds of the student's experiment (section 11), fresh: no other study of the collection runs them (the
comparison of this notebook: 5-14), and the tuned settings were not chosen on them (``helpers.sb3.settings.TUNING``:
0-2). Full mode uses all five, fast mode the first two (``experiment_seeds``)."""


def experiment_seeds() -> tuple[int, ...]:
    """This mode's seeds of the experiment: all of ``EXPERIMENT_SEEDS`` in full mode (five paired seeds: the
    smallest sign-flip p-value is 2/2^5 = 0.0625), the first two in fast mode (a smoke test: 0.5)."""
    return budget(fast=EXPERIMENT_SEEDS[:2], full=EXPERIMENT_SEEDS)


@dataclass(frozen=True)
class Experiment:
    """One setting of SB3's defaults changed: PPO's or SAC's ``setting`` (a field of ``PPOConfig``/``SACConfig``)
    set to ``value``, against the same algorithm's defaults on the same seeds (``experiment_seeds``)."""

    algo: Algo
    """"ppo" or "sac"."""
    setting: str
    """The field of ``helpers.sb3.PPOConfig`` (or ``SACConfig``) to change, e.g. "n_steps"."""
    value: Any
    """Its new value (validated by the config: a bad one raises a ValueError that says why)."""

    def __post_init__(self) -> None:
        default = sb3_module.get_config(self.algo, "default")
        changed = sb3_module.get_config(self.algo, "default", {self.setting: self.value})
        if changed == default:
            raise ValueError(f"{self.setting} = {self.value!r} is SB3's default for {self.algo.upper()}: choose "
                             "another value, or another setting")

    @property
    def label(self) -> str:
        return f"{self.algo.upper()}, {self.setting} = {self.value!r}"

    @property
    def default_label(self) -> str:
        return f"{self.algo.upper()}, SB3 defaults"


WORKED_EXPERIMENT = Experiment("ppo", "n_steps", 256)
"""The solved notebook's worked example: PPO with rollouts of 256 env steps instead of SB3's 2048."""


def experiment_steps(algo: str) -> int:
    """Env steps per run of the experiment: fast, a few updates (PPO: two rollouts of SB3's default 2048 steps;
    SAC, about 25 times dearer per step, 300), each cell within half a minute on a loaded 2-core machine; full, PPO
    15k (where the comparison's defaults are still low: the change has room to show), SAC 6k (SAC's defaults of
    the comparison)."""
    steps = {"ppo": budget(fast=4_096, full=15_000), "sac": budget(fast=300, full=6_000)}
    if algo not in steps:
        raise ValueError(f"algo must be 'ppo' or 'sac', got {algo!r}")
    return steps[algo]


def experiment_runs(exp: Experiment, changed: bool = True, progress: bool = True,
                    seeds: Sequence[int] | None = None) -> Runs:
    """``exp``'s changed setting (``changed``) or the same algorithm's defaults, on ``seeds`` (default: this mode's
    ``experiment_seeds()``; a notebook cell may train one seed at a time).

    Each run is evaluated at its start and at its end only (the experiment compares the final test: 100 episodes in
    full mode, 20 in fast mode), through the cached runner.
    """
    seeds = tuple(experiment_seeds() if seeds is None else seeds)
    if not seeds or not set(seeds) <= set(EXPERIMENT_SEEDS):
        raise ValueError(f"seeds must be some of the experiment's seeds {EXPERIMENT_SEEDS}, got {seeds}")
    steps = experiment_steps(exp.algo)
    overrides = ((exp.setting, exp.value),) if changed else ()
    job = SB3Job(exp.algo, "default", steps, steps, n_test_episodes=default_budget().test_episodes,
                 overrides=overrides)
    return run(train_sb3, [job], seeds=list(seeds), name=CACHE_NAME, progress=progress,
               parse=TrainResult.from_dict)[0]


def experiment_rows(defaults: Runs, changed: Runs, exp: Experiment) -> list[dict[str, Any]]:
    """Per seed: the final test reward of the defaults and of the change, and their difference (paired by seed);
    then one row over the seeds: the medians, the mean difference, on how many seeds the change is ahead, and the
    exact sign-flip p-value (``sign_flip_p``)."""
    if [r.extras["seed"] for r in defaults] != [r.extras["seed"] for r in changed]:
        raise ValueError("the two arms must have run on the same seeds, in the same order, to be paired")
    a, b = [r.test_return for r in defaults], [r.test_return for r in changed]
    diff = [y - x for x, y in zip(a, b, strict=True)]
    rows: list[dict[str, Any]] = [
        {"seed": str(r.extras["seed"]), exp.default_label: round(x, 1), exp.label: round(y, 1),
         "difference": round(d, 1)}
        for r, x, y, d in zip(defaults, a, b, diff, strict=True)]
    ahead = sum(d > 0 for d in diff)
    rows.append({"seed": f"all {len(diff)} (median; mean difference)", exp.default_label: round(float(np.median(a)), 1),
                 exp.label: round(float(np.median(b)), 1), "difference": round(float(np.mean(diff)), 1),
                 "seeds ahead": f"{ahead}/{len(diff)}", "sign-flip p": round(sign_flip_p(diff), 4),
                 "env steps": int(np.mean([r.steps for r in changed]))})
    return rows


def table_experiment() -> list[dict[str, Any]]:
    """The worked example of section 11 (``WORKED_EXPERIMENT``) against PPO's defaults, paired by seed."""
    exp = WORKED_EXPERIMENT
    return experiment_rows(experiment_runs(exp, changed=False, progress=False), experiment_runs(exp, progress=False),
                           exp)


FIGURES: dict[str, Callable[[], Figure]] = {
    "05_ppo_sac_steps": fig_ppo_sac_steps,
    "05_ppo_sac_seconds": fig_ppo_sac_seconds,
    "05_actor_critic_vs_reinforce": fig_actor_critic_vs_reinforce,
    "05_truncation": fig_truncation,
    "05_time_to_solve": fig_time_to_solve,
}
"""The report's figures of this notebook: name -> function drawing it."""
TABLES: dict[str, Callable[[], list[dict[str, Any]]]] = {
    "05_comparison": table_comparison,
    "05_settings": table_settings,
    "05_claims": table_claims,
    "05_truncation": table_truncation,
    "05_truncation_seeds": table_truncation_seeds,
    "05_comparison_seeds": table_comparison_seeds,
    "05_tests": table_tests,
    "05_experiment": table_experiment,
}
"""The report's tables of this notebook: name -> function returning its rows."""

_AC, _RF_AC, _RF_V = "actor-critic (one-step TD)", "REINFORCE, actor-critic's settings", "REINFORCE, learned V(s)"
_PPO, _PPO_T, _SAC_T = "PPO, SB3 defaults", "PPO, tuned", "SAC, tuned (3-step returns)"
CLAIMS: tuple[Claim, ...] = (
    Claim(id="truncation_cost_unsettled", notebook="05",
          statement="the seeds do not settle whether treating the time limit as a fall lowers the test reward",
          table="05_truncation_seeds", metric="test reward", first="bootstrap", second="truncation as a fall",
          unsettled=True),
    Claim(id="ac_beats_reinforce_same_settings", notebook="05",
          statement="the actor-critic tests higher than REINFORCE with the actor-critic's settings",
          table="05_comparison_seeds", metric="test reward", first=_AC, second=_RF_AC),
    Claim(id="ac_solves_sooner_than_reinforce_same_settings", notebook="05",
          statement="the actor-critic is solved in fewer env steps than REINFORCE with the actor-critic's settings",
          table="05_comparison_seeds", metric="steps to solve", first=_AC, second=_RF_AC,
          design="censored", direction="less", censor="solved"),
    Claim(id="ac_solves_sooner_than_reinforce_value", notebook="05",
          statement="the actor-critic is solved in fewer env steps than REINFORCE with the learned V(s)",
          table="05_comparison_seeds", metric="steps to solve", first=_AC, second=_RF_V,
          design="censored", direction="less", censor="solved"),
    Claim(id="tuned_ppo_solves_sooner_than_defaults", notebook="05",
          statement="tuned PPO is solved in fewer env steps than PPO with SB3's defaults",
          table="05_comparison_seeds", metric="steps to solve", first=_PPO_T, second=_PPO,
          design="censored", direction="less", censor="solved"),
    Claim(id="tuned_sac_vs_ppo_reward_unsettled", notebook="05",
          statement="the seeds do not settle whether tuned SAC or tuned PPO tests higher",
          table="05_comparison_seeds", metric="test reward", first=_SAC_T, second=_PPO_T, unsettled=True),
    Claim(id="tuned_sac_solves_in_fewer_steps", notebook="05",
          statement="tuned SAC is solved in fewer env steps than tuned PPO",
          table="05_comparison_seeds", metric="steps to solve", first=_SAC_T, second=_PPO_T,
          design="censored", direction="less", censor="solved"),
    Claim(id="tuned_ppo_solves_in_fewer_seconds", notebook="05",
          statement="tuned PPO is solved in fewer training seconds than tuned SAC",
          table="05_comparison_seeds", metric="seconds to solve", first=_PPO_T, second=_SAC_T,
          design="censored", direction="less", censor="solved"),
)
"""The comparative claims of notebook 05's prose: the family of ``COMPARISONS`` (table ``05_tests``), checked on the
per-seed tables (paired sign-flip on test rewards, logrank on the censored times to solve, Holm over the eight)."""
