"""Notebook 05's studies: a one-step actor-critic, REINFORCE, and SB3's PPO and SAC on the same env.

Every method is trained on ``ContinuousCartPole-v0`` and evaluated the same
way during training: every ``eval_every`` env steps, 10 episodes of the
deterministic policy (the Gaussian's mean) on a separate env (PPO and SAC: on
10 copies at once, ``helpers.sb3.EVAL_ENVS``), with a clock that stops while it
evaluates. So all curves are "mean deterministic return
against env steps" and "against training seconds", and "solved" means the
same thing for all: the first evaluation whose mean reaches 475. After
training, the course's test: 100 deterministic episodes.

* ``actor_critic``: ``helpers.actor_critic.train`` (the notebook's method), and
  the same with the time limit treated as a fall (the slip it measures);
* ``reinforce``: ``helpers.reinforce.train`` with notebook 02's settings
  (the course template), b = 20 and the learned V(s) baseline, and a third
  arm, ``reinforce_ac``, with the actor-critic's settings (its policy, gamma,
  learning rates and env-step budget, the learned V(s) baseline): the only
  difference left between it and the actor-critic is the advantage (the
  Monte-Carlo return minus V(s), one update per episode, against the
  one-step TD error over batches of 32 steps). All three are evaluated
  through REINFORCE's ``on_update`` hook;
* ``sb3``: ``helpers.sb3.train``, PPO and SAC with SB3's defaults and with
  tuned settings (``helpers.sb3.SETTINGS``; tuned SAC uses 3-step returns).
  The tuned settings were chosen on seeds 0-2 (``helpers.sb3.settings.TUNING``),
  so every SB3 run here, defaults and tuned alike, is scored on seeds 5-9.

* ``experiment_runs``: section 11's experiment of the student's own, one SB3
  setting changed from SB3's defaults (``Experiment``) against those defaults on
  the same fresh seeds (``EXPERIMENT_SEEDS``), paired by seed
  (``experiment_rows``, ``sign_flip_p``); its worked example is the table
  ``05_experiment``.

Budgets (``helpers.config.budget``): full mode 5 seeds each; actor-critic
100k env steps, REINFORCE 1000 episodes (the course's; the actor-critic's arm:
100k env steps), PPO 80k (defaults)
and 30k (tuned), SAC 15k (defaults; the course used 25k, but at about 80 steps/s
here 5 seeds of 15k already take about 950 s of training, over 40 % of the whole
report's CPU time) and 15k (tuned). Fast mode: 2 seeds (1 for SB3, seed 5) and tiny budgets.

Statistics over seeds (``helpers.stats``): the test reward's median, IQM with
its 95% bootstrap interval and every seed; steps and seconds to 475 as
Kaplan-Meier medians, the seeds that never got there censored at their own
budget; evaluation returns at fixed points as median and interquartile range,
as the curves draw them.

Seconds are wall-clock seconds of training on the machine that ran the study,
two runs at a time on two cores: compare them with each other, not across machines.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from helpers import plotting, seeds
from helpers import sb3 as sb3_module
from helpers.actor_critic import ActorCriticConfig
from helpers.actor_critic import train as train_actor_critic
from helpers.config import budget
from helpers.evaluation import SOLVED_RETURN, EvalEpisodes, Evaluator
from helpers.experiments import mean_and_spread, run
from helpers.reinforce import ReinforceConfig
from helpers.reinforce import train as reinforce_train
from helpers.results import Evaluations, TrainResult
from helpers.sb3.settings import Algo, SettingsName
from helpers.stats import sign_flip_p, summarise, time_to_threshold
from helpers.wrappers import make_env

Runs = list[TrainResult]
CACHE_NAME = "nb05"

METHODS: dict[str, str] = {
    "ac": "actor-critic (one-step TD)",
    "reinforce_b20": "REINFORCE, b = 20",
    "reinforce_value": "REINFORCE, learned V(s)",
    "reinforce_ac": "REINFORCE, actor-critic's settings",
    "ppo_default": "PPO, SB3 defaults",
    "ppo_tuned": "PPO, tuned",
    "sac_default": "SAC, SB3 defaults",
    "sac_tuned": "SAC, tuned (3-step returns)",
}
"""Every method of the comparison, with its label in figures and tables."""

SHORT: dict[str, str] = {
    "ac": "actor-critic", "reinforce_b20": "REINFORCE, b = 20", "reinforce_value": "REINFORCE, V(s)",
    "reinforce_ac": "REINFORCE, AC's settings", "ppo_default": "PPO defaults", "ppo_tuned": "PPO tuned",
    "sac_default": "SAC defaults", "sac_tuned": "SAC tuned (3-step)",
}
"""Labels under the ticks of the time-to-solve figure (slanted, one line each)."""


def style_index(key: str) -> int:
    """The same line style, marker and colour for a method in every figure."""
    return list(METHODS).index(key) if key in METHODS else len(METHODS)

SB3_METHODS: dict[str, tuple[Algo, SettingsName]] = {
    "sac_default": ("sac", "default"),  # the longest runs first: they are dispatched first
    "sac_tuned": ("sac", "tuned"),
    "ppo_default": ("ppo", "default"),
    "ppo_tuned": ("ppo", "tuned"),
}

SB3_ORDER = ["ppo_default", "ppo_tuned", "sac_default", "sac_tuned"]
"""The order of the SB3 methods in figures and tables."""

EVAL_EPISODES = 10
"""Deterministic episodes per evaluation during training (``helpers.sb3.train``'s default; SB3's EvalCallback: 5)."""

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
    """Seeds of the actor-critic and REINFORCE runs."""
    sb3_seeds: tuple[int, ...]
    """Seeds of the PPO and SAC runs, defaults and tuned alike: none of the seeds the tuned settings were chosen on
    (``helpers.sb3.settings.TUNING``: 0-2), so tuned settings are scored on seeds they never saw (full: 5-9)."""
    ac_steps: int
    """Env steps of an actor-critic run, and of the REINFORCE arm with the actor-critic's settings."""
    reinforce_episodes: int
    """Episodes of a REINFORCE run (the course's unit)."""
    sb3_steps: dict[str, int]
    """Env steps per SB3 method (keys of ``SB3_METHODS``)."""
    sb3_eval_every: dict[str, int]
    """Env steps between evaluations per SB3 method (PPO's policy changes once per rollout)."""
    eval_every: int
    """Env steps between evaluations of the actor-critic and REINFORCE."""
    test_episodes: int
    """Episodes of the final deterministic test (the course: 100)."""


def default_budget() -> Budget:
    """Full: 5 seeds (SB3: 5-9), the budgets of the module docstring. Fast: 2 seeds (SB3: seed 5), tiny budgets
    (SAC: a few hundred gradient steps, its cost per env step being about 25 times PPO's), a smoke test."""
    return budget(
        fast=Budget(
            seeds=(0, 1), sb3_seeds=(5,), ac_steps=10_000, reinforce_episodes=100,
            sb3_steps={"sac_default": 150, "sac_tuned": 1200, "ppo_default": 2048, "ppo_tuned": 2048},
            sb3_eval_every={"sac_default": 75, "sac_tuned": 400, "ppo_default": 2048, "ppo_tuned": 1024},
            eval_every=2500, test_episodes=20,
        ),
        full=Budget(
            seeds=(0, 1, 2, 3, 4), sb3_seeds=(5, 6, 7, 8, 9), ac_steps=100_000, reinforce_episodes=1000,
            sb3_steps={"sac_default": 15_000, "sac_tuned": 15_000, "ppo_default": 80_000, "ppo_tuned": 30_000},
            sb3_eval_every={"sac_default": 1000, "sac_tuned": 1000, "ppo_default": 4096, "ppo_tuned": 2048},
            eval_every=2500, test_episodes=100,
        ),
    )


# ---------------------------------------------------------------- the job functions
@dataclass(frozen=True)
class ReinforceEval:
    """A REINFORCE run evaluated during training like the other methods."""

    config: ReinforceConfig
    """The REINFORCE settings (notebook 02's, or the actor-critic's: ``reinforce_ac_config``)."""
    eval_every: int = 2500
    """Env steps between evaluations (at the end of the episode that crosses the mark)."""
    eval_episodes: int = EVAL_EPISODES
    """Deterministic episodes per evaluation."""

    def to_dict(self) -> dict[str, Any]:
        return {"reinforce": self.config.to_dict(), "eval_every": self.eval_every, "eval_episodes": self.eval_episodes}


def train_reinforce(job: ReinforceEval, seed: int) -> TrainResult:
    """``helpers.reinforce.train`` plus the evaluation curve (``evaluations``), as the other methods have.

    The evaluator runs in the ``on_update`` hook (its time is left out of both
    clocks) on its own env and random stream, so the training itself is the
    one notebook 02 runs. The first point is after the first episode, the
    last after the last one (the one that reaches ``config.total_steps``, if
    set). ``extras`` gains ``episode_end_steps`` and ``episode_end_seconds``.
    """
    cfg = job.config
    eval_env = make_env(cfg.env_id, cfg.env_kwargs, cfg.wrappers)
    ev = Evaluator(EvalEpisodes(eval_env, job.eval_episodes, seed=seeds.evaluation(seed)), job.eval_every)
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
    eval_env.close()
    return replace(out, evaluations=ev.evaluations, extras={**out.extras, **ends})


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
    """The notebook's actor-critic (``ActorCriticConfig`` defaults) with the budget's steps and tests."""
    b = b or default_budget()
    return replace(ActorCriticConfig(), total_steps=b.ac_steps, eval_every=b.eval_every,
                   eval_episodes=EVAL_EPISODES, test_episodes=b.test_episodes, **changes)


def actor_critic(b: Budget | None = None, progress: bool = True) -> dict[str, Runs]:
    """{"bootstrap": the actor-critic, "truncation as a fall": the slip}, runs over the seeds."""
    b = b or default_budget()
    cfgs = {"bootstrap": ac_config(b), "truncation as a fall": ac_config(b, bootstrap_truncation=False)}
    res = run(train_actor_critic, list(cfgs.values()), seeds=list(b.seeds), name=CACHE_NAME, progress=progress,
              parse=TrainResult.from_dict)
    return dict(zip(cfgs, res, strict=True))


def reinforce_ac_config(b: Budget | None = None) -> ReinforceConfig:
    """REINFORCE with the actor-critic's settings (``ac_config``), so that what differs is the advantage alone.

    Taken from ``ActorCriticConfig``: the policy and its ``policy_kwargs`` (4-64-1, PyTorch's init, a learned
    sigma from sigma^2 = 1), ``gamma`` (0.99), the actor's ``lr`` (1e-3), the env, and the env-step budget
    (``total_steps = b.ac_steps``; ``episodes`` is only a cap that this budget always reaches first, every episode
    taking at least one step). The baseline is the learned V(s) with the critic's learning rate
    (``value_lr = critic_lr``, 5e-3) and the critic's network: ``ValueBaseline``'s default hidden size, 64, is
    ``critic_hidden``, PyTorch's init in both. What is left different from the actor-critic, by design: the
    advantage is the Monte-Carlo return-to-go minus V(s) (the return stops at the time limit, no bootstrap),
    the critic regresses on those returns instead of one-step TD targets, and there is one update per episode
    (the loss a mean over its steps) instead of one per batch of 32 steps (``n_steps``) across episodes.
    """
    b = b or default_budget()
    ac = ac_config(b)
    return replace(ReinforceConfig(), baseline="value", gamma=ac.gamma, lr=ac.lr, value_lr=ac.critic_lr,
                   policy=ac.policy, policy_kwargs=dict(ac.policy_kwargs), env_id=ac.env_id,
                   env_kwargs=dict(ac.env_kwargs), wrappers=ac.wrappers, episodes=ac.total_steps,
                   total_steps=ac.total_steps, test_episodes=b.test_episodes)


def reinforce(b: Budget | None = None, progress: bool = True) -> dict[str, Runs]:
    """{"reinforce_b20", "reinforce_value", "reinforce_ac"}: REINFORCE with evaluation.

    The first two are notebook 02's REINFORCE (the course template: fixed sigma^2 = 5, N(0, 1) init, gamma 0.98,
    lr 5e-3, 1000 episodes), so they differ from the actor-critic in these settings as well as in the advantage;
    ``reinforce_ac`` (``reinforce_ac_config``) takes the actor-critic's settings and budget, so it differs in the
    advantage only.
    """
    b = b or default_budget()
    base = replace(ReinforceConfig(), episodes=b.reinforce_episodes, test_episodes=b.test_episodes)
    jobs = {
        "reinforce_b20": ReinforceEval(replace(base, baseline="constant", baseline_value=20.0), b.eval_every),
        "reinforce_value": ReinforceEval(replace(base, baseline="value"), b.eval_every),
        "reinforce_ac": ReinforceEval(reinforce_ac_config(b), b.eval_every),
    }
    res = run(train_reinforce, list(jobs.values()), seeds=list(b.seeds), name=CACHE_NAME, progress=progress,
              parse=TrainResult.from_dict)
    return dict(zip(jobs, res, strict=True))


def sb3(b: Budget | None = None, progress: bool = True, keys: Sequence[str] | None = None) -> dict[str, Runs]:
    """PPO and SAC, SB3 defaults and tuned: {"ppo_default", "ppo_tuned", "sac_default", "sac_tuned"}, or the
    ``keys`` among them (so that a notebook cell trains only some)."""
    b = b or default_budget()
    unknown = sorted(set(keys or ()) - set(SB3_METHODS))
    if unknown:
        raise ValueError(f"unknown SB3 method(s) {unknown}; the methods are {list(SB3_METHODS)}")
    jobs = {k: SB3Job(algo, settings, b.sb3_steps[k], b.sb3_eval_every[k], n_test_episodes=b.test_episodes)
            for k, (algo, settings) in SB3_METHODS.items() if keys is None or k in keys}
    res = run(train_sb3, list(jobs.values()), seeds=list(b.sb3_seeds), name=CACHE_NAME, progress=progress,
              parse=TrainResult.from_dict)
    return dict(zip(jobs, res, strict=True))


def all_methods(b: Budget | None = None, progress: bool = True) -> dict[str, Runs]:
    """Every method of ``METHODS``: {method: runs over the seeds}."""
    out = {"ac": actor_critic(b, progress)["bootstrap"], **reinforce(b, progress), **sb3(b, progress)}
    return {k: out[k] for k in METHODS}


# ---------------------------------------------------------------------- summaries
def _ordered(results: Mapping[str, Runs]) -> dict[str, Runs]:
    """``results`` in the order of ``METHODS`` (unknown keys last)."""
    return {k: results[k] for k in sorted(results, key=style_index)}


def stayed_solved(r: TrainResult, target: float = SOLVED_RETURN) -> float:
    """Share of the evaluations after the first solved one that are still >= target (NaN if never solved)."""
    if r.evaluations is None or r.solved_step is None:
        return float("nan")
    means = np.asarray(r.evaluations.mean)
    i = int(np.argmax(means >= target))
    return float(np.mean(means[i:] >= target))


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


def budget_of(r: TrainResult, field: str) -> float:
    """A run's own budget in the unit of ``field`` ("solved_step": its env steps; "solved_seconds": its training
    seconds), where a seed that never reached 475 is censored. A solved run's budget is never below its solved time
    (the evaluation clock and the training clock are read apart, so they may differ by a hair)."""
    if field not in ("solved_step", "solved_seconds"):
        raise ValueError(f"field must be 'solved_step' or 'solved_seconds', got {field!r}")
    total = float(r.steps if field == "solved_step" else r.seconds)
    got = getattr(r, field)
    return total if got is None else max(total, float(got))


def time_to_475(runs: Runs, field: str) -> dict[str, Any]:
    """``helpers.stats.time_to_threshold`` of the runs' ``field``, each unsolved seed censored at its own budget."""
    return time_to_threshold([getattr(r, field) for r in runs], [budget_of(r, field) for r in runs])


def _km(runs: Runs, field: str, digits: int | None) -> int | float | str:
    median = time_to_475(runs, field)["median"]
    if median is None:
        return "not by half"
    return round(median) if digits is None else round(median, digits)


def comparison_rows(results: Mapping[str, Runs] | None = None) -> list[dict[str, Any]]:
    """One row per method: test reward, steps and seconds to 475, how many seeds got there, stability.

    Test reward over seeds: mean, std and minimum; median, IQM and its 95% percentile-bootstrap interval
    (``helpers.stats.summarise``), and every seed's value in seed order (``test_per_seed``). Steps and seconds to
    475: the Kaplan-Meier median (``helpers.stats.time_to_threshold``), a seed that never got there counted as
    "later than its own budget" (its env steps, its training seconds), "not by half" when fewer than half the
    seeds got there; the ``*_solved_only`` columns are the mean and std over the seeds that got there alone
    (biased towards the fast seeds: read them with ``seeds_solved``).
    """
    results = results if results is not None else all_methods(progress=False)
    rows = []
    for key, runs in _ordered(results).items():
        tests = [r.test_return for r in runs]
        solved = [r for r in runs if r.solved_step is not None]
        t_m, t_s = _mean_sd(tests)
        summary = summarise(tests)
        st_m, st_s = _mean_sd([r.solved_step for r in solved])
        se_m, se_s = _mean_sd([r.solved_seconds for r in solved])
        tr_m, _ = _mean_sd([r.seconds for r in runs])
        stay = [stayed_solved(r) for r in solved]
        rows.append({
            "method": METHODS.get(key, key),
            "n_seeds": len(runs),
            "budget_steps": int(np.mean([r.steps for r in runs])),
            "train_seconds": round(tr_m, 1),
            "steps_per_second": round(float(np.mean([r.steps / r.seconds for r in runs]))),
            "test_mean": round(t_m, 1),
            "test_std": round(t_s, 1),
            "test_min": round(float(np.min(tests)), 1),
            "test_median": round(summary["median"], 1),
            "test_iqm": round(summary["iqm"], 1),
            "test_iqm_ci95_low": round(summary["iqm_lo"], 1),
            "test_iqm_ci95_high": round(summary["iqm_hi"], 1),
            "test_per_seed": " ".join(f"{v:.1f}" for v in summary["seeds"]),
            "seeds_solved": f"{len(solved)}/{len(runs)}",
            "steps_to_475_km_median": _km(runs, "solved_step", None),
            "seconds_to_475_km_median": _km(runs, "solved_seconds", 1),
            "steps_to_475_mean_solved_only": round(st_m) if np.isfinite(st_m) else "n/a",
            "steps_to_475_std_solved_only": round(st_s) if np.isfinite(st_s) else "n/a",
            "seconds_to_475_mean_solved_only": round(se_m, 1) if np.isfinite(se_m) else "n/a",
            "seconds_to_475_std_solved_only": round(se_s, 1) if np.isfinite(se_s) else "n/a",
            "evals_still_solved": f"{100 * np.mean(stay):.0f}%" if stay else "n/a",
        })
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
    steps = steps or budget(fast=(1000, 2000, 4000), full=(5000, 10_000, 15_000, 30_000, 50_000, 80_000))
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
        ax.legend(fontsize=7, loc="lower right")
    axes[0].set_title("against env steps", fontsize=10)
    axes[1].set_title("against wall-clock time", fontsize=10)
    fig.tight_layout()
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


def _censored(ax: Axes, xs: np.ndarray, caps: Sequence[float], s: dict[str, Any], gid: str) -> None:
    """Seeds that never reached 475: open markers at their own budgets, each with an arrow up ("> budget")."""
    dots = ax.scatter(xs, caps, facecolors="none", edgecolors=s["color"], marker=s["marker"], s=30, zorder=3)
    dots.set_gid(gid)
    for x, cap in zip(xs, caps, strict=True):
        ax.annotate("", xy=(x, cap * 1.9), xytext=(x, cap * 1.08),
                    arrowprops={"arrowstyle": "->", "color": s["color"], "lw": 0.9})


def time_to_solve_figure(results: Mapping[str, Runs] | None = None) -> Figure:
    """Env steps and seconds to the first evaluation >= 475, per seed, and the Kaplan-Meier median over the seeds.

    A seed that never got there is an open marker at its own run's budget (its env steps, its training seconds)
    with an arrow up: its time is "more than its budget", not one common ceiling. The bar is the Kaplan-Meier
    median of ``time_to_475`` (those seeds censored at their budgets), absent when fewer than half got there.
    The censored markers carry the gid ``"censored:<method>"``.
    """
    results = _ordered(results if results is not None else all_methods(progress=False))
    keys = list(results)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.4))
    for ax, (field, unit) in zip(axes, (("solved_step", "env steps"), ("solved_seconds", "training seconds")),
                                 strict=True):
        labels = []
        for i, k in enumerate(keys):
            s = plotting.style(style_index(k))
            runs = results[k]
            got = np.array([getattr(r, field) for r in runs if getattr(r, field) is not None], dtype=float)
            caps = [budget_of(r, field) for r in runs if getattr(r, field) is None]
            jitter = np.linspace(-0.25, 0.25, len(runs)) if len(runs) > 1 else np.zeros(1)
            if len(got):
                ax.scatter(i + jitter[: len(got)], got, color=s["color"], marker=s["marker"], s=22, alpha=0.8,
                           zorder=3)
            if caps:
                _censored(ax, i + jitter[len(got):], caps, s, f"censored:{k}")
            km = time_to_475(runs, field)["median"]
            if km is not None:
                ax.plot([i - 0.3, i + 0.3], [km] * 2, color=s["color"], lw=2)
            labels.append(f"{SHORT.get(k, k)} ({len(got)}/{len(runs)})")
        ax.set_yscale("log")
        top = max(budget_of(r, field) for runs in results.values() for r in runs)
        ax.set_ylim(top=top * 2.5)
        ax.set_xticks(range(len(keys)), labels, fontsize=7, rotation=35, ha="right", rotation_mode="anchor")
        ax.set_xlabel("method (seeds that reached 475 / seeds)", fontsize=8)
        ax.set(ylabel=f"{unit} to a mean return of 475 (log scale)", title=f"{unit} to solve, per seed")
        ax.title.set_fontsize(9)
    fig.suptitle("open marker with an arrow up: not reached, drawn at that run's own budget (> budget); "
                 "bar: Kaplan-Meier median over the seeds, the unsolved ones censored at their budgets", fontsize=9)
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
    """Every method: test reward (mean, std, min; median, IQM with its 95% interval; every seed), Kaplan-Meier
    steps and seconds to 475 (unsolved seeds censored at their budgets), seeds solved, stability."""
    return comparison_rows()


def table_settings() -> list[dict[str, Any]]:
    """SB3's default and the tuned settings of PPO and SAC, and the budgets and seeds of this study."""
    rows: list[dict[str, Any]] = [dict(r) for r in sb3_module.settings_table()]
    b = default_budget()
    for algo in ("ppo", "sac"):
        d, t = b.sb3_steps[f"{algo}_default"], b.sb3_steps[f"{algo}_tuned"]
        de, te = b.sb3_eval_every[f"{algo}_default"], b.sb3_eval_every[f"{algo}_tuned"]
        rows.append({"algo": algo.upper(), "setting": "total_timesteps (this study)", "default": f"{d:,}",
                     "tuned": f"{t:,}", "changed": "*" if d != t else "", "meaning": "training budget in env steps"})
        rows.append({"algo": algo.upper(), "setting": "eval_every (this study)", "default": f"{de:,}",
                     "tuned": f"{te:,}", "changed": "*" if de != te else "",
                     "meaning": f"env steps between evaluations ({EVAL_EPISODES} deterministic episodes)"})
        tuned_on = ", ".join(map(str, sb3_module.settings.TUNING[algo].seeds))
        scored = seed_list(b.sb3_seeds)
        rows.append({"algo": algo.upper(), "setting": "seeds (this study)", "default": scored, "tuned": scored,
                     "changed": "", "meaning": f"seeds scored here; the tuned settings were chosen on seeds "
                                               f"{tuned_on}, none of them scored"})
    return rows


def seed_list(seeds_: Sequence[int]) -> str:
    """"1 seed: 5", "5 seeds: 5, 6, 7, 8, 9": how many, then which (a bare "5" reads as a count)."""
    return f"{len(seeds_)} seed{'s' if len(seeds_) != 1 else ''}: {', '.join(map(str, seeds_))}"


def table_truncation() -> list[dict[str, Any]]:
    """The actor-critic bootstrapping at the time limit, and the same agent taking it for a fall (comparison_rows)."""
    return comparison_rows(actor_critic(progress=False))


def table_claims() -> list[dict[str, Any]]:
    """Evaluation return of PPO and SAC at fixed env steps and at fixed training seconds (median [IQR] over seeds)."""
    return returns_at_rows()


# ------------------------------------------------------------- your own experiment
EXPERIMENT_SEEDS = (3, 4)
"""Seeds of the student's experiment (section 11): no PPO or SAC run of this notebook used them (the comparison:
5-9), and the tuned settings were not chosen on them (``helpers.sb3.settings.TUNING``: 0-2). The same in both modes:
only the budget changes."""


@dataclass(frozen=True)
class Experiment:
    """One setting of SB3's defaults changed: PPO's or SAC's ``setting`` (a field of ``PPOConfig``/``SACConfig``)
    set to ``value``, against the same algorithm's defaults on the same seeds (``EXPERIMENT_SEEDS``)."""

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
    30k (where the comparison's defaults are mid-way), SAC 15k."""
    steps = {"ppo": budget(fast=4_096, full=30_000), "sac": budget(fast=300, full=15_000)}
    if algo not in steps:
        raise ValueError(f"algo must be 'ppo' or 'sac', got {algo!r}")
    return steps[algo]


def experiment_runs(exp: Experiment, changed: bool = True, progress: bool = True,
                    seeds: Sequence[int] | None = None) -> Runs:
    """``exp``'s changed setting (``changed``) or the same algorithm's defaults, on ``seeds`` (default: all of
    ``EXPERIMENT_SEEDS``; a notebook cell may train one seed at a time).

    Each run is evaluated at its start and at its end only (the experiment compares the final test: 100 episodes in
    full mode, 20 in fast mode), through the cached runner.
    """
    seeds = tuple(EXPERIMENT_SEEDS if seeds is None else seeds)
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
    "05_experiment": table_experiment,
}
"""The report's tables of this notebook: name -> function returning its rows."""
