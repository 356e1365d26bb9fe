"""Notebook 03's experiments: bounded and unbounded continuous actions, side by side.

Every arm is REINFORCE with the course's network, on the same seeds, and the
learned value baseline (variant (d) of ``helpers.reinforce``); only the way the
force is bounded changes. The exception is the course's own algorithm
(``clip_1N_course``), the clipped Gaussian with the constant baseline b = 20,
which differs from ``clip_1N`` in the baseline alone. Clip and tanh keep the
course's sigma^2 = 5 (more than B^2: the applied force is close to bang-bang)
while the Beta learns its concentration, so each has a twin that learns log
sigma from the same start (``learn_sigma=True``, nothing else changed).

The arms are the rows of one table, ``ARMS`` (key, label, group, config), each
arm written once: the order of the tables, bars and panels, the groups of the
learning curves and the fast-versus-full notes all come from it. To add an arm,
add a row.

Two untrained arms (one update, then the test) give each bound its own floor: a trained arm is compared with the
untrained policy of its own env, never with another env's.

The arms under the 1 N bound run on more seeds (``Budget.seeds_1N``) than the others (``Budget.seeds``): their seeds
spread over the whole range of test rewards, and the notebook ranks them. The arms of one bound share their run
seeds, so they compare seed by seed (paired).

The test is the course's (100 deterministic episodes; tanh: B tanh(mu), Beta:
its mean) on the env WITHOUT training wrappers, so the test reward is the number
of steps survived (the unpenalised return) and the curriculum is tested at its
final 10 N. Each test episode also reports the mean |F| and the mechanical work
sum |F x_dot| tau (``helpers.bounds.evaluate_forces``). Beside it, the stochastic
test: the same starts with the policy sampling its actions, as it did in training.
Every training step's request is seen by ``helpers.bounds.RequestLog``, so the
largest request of training is a maximum over all of its steps.

Two tables: ``03_bounding_seeds``, one row per arm and run seed (``seed_rows``),
and ``03_bounding``, one row per arm (``summary_rows``): the median test reward
with its order-statistic interval and that interval's exact coverage, the seeds
at the 500 ceiling with their Clopper-Pearson interval, and the forces.

Every ``record_every`` updates a sampled episode of the current policy is kept
(requested force, applied force, the policy's mean in each visited state), the
data of the requested-versus-applied figures; the j-th kept episode starts from
``helpers.seeds.probe(seed, j)``.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import torch
from IPython.display import Markdown
from matplotlib.figure import Figure

from helpers import plotting
from helpers import seeds as seed_streams
from helpers.bounds import PENALTY_KINDS, episode_forces, evaluate_forces
from helpers.claims import Claim
from helpers.config import budget
from helpers.distributions import scaled_beta_density, squashed_density
from helpers.envs import MAX_EPISODE_STEPS
from helpers.evaluation import evaluate
from helpers.experiments import mean_and_spread, run
from helpers.policies import GaussianPolicy
from helpers.reinforce import ReinforceConfig, train
from helpers.results import TrainResult
from helpers.stats import median_ci, share_ci, sign_flip_p
from helpers.wrappers import make_env

SIGMA2 = 5.0
"""The course's fixed variance, for every Gaussian (before the squash for tanh)."""
CACHE_NAME = "nb03"
"""The cache folder of this notebook's runs (named after the module, as every study's)."""
PENALTY_COEF = 0.02
"""c of r - c F^2 (per N^2). The exploration noise alone costs c sigma^2 = 0.1 per step."""
PENALTY_SWEEP = (0.05, 0.2)
"""Larger c, run as well: at c = 0.2, c sigma^2 = 1 cancels the survival reward."""
POWER_COEF = 0.1
"""c of r - c |F x_dot| (per W)."""
COURSE_B = 20.0
"""b of the course's constant baseline (notebook 02), the one arm without the learned V(s)."""
TAU = 0.02
"""The env's time step (s): the work of a step is |F x_dot| tau."""


# ------------------------------------------------------------------ the arms
@dataclass(frozen=True)
class Group:
    """A group of arms: a row of the learning-curves figure, and the arms one fast-versus-full note compares."""

    title: str | None
    """Its row's title in ``plot_learning_curves`` (None: the group is in the table and the bars, not the curves)."""
    bound: str
    """The bound its arms are ranked under in ``fast_vs_full_notes`` (a key of ``RANKED_BY``)."""


GROUPS: dict[str, Group] = {
    "1 N": Group("hard bound of 1 N: clip, squash or Beta", "1 N"),
    "10 N": Group("10 N or no bound: penalties and a curriculum", "10 N"),
    "penalty sweep": Group(None, "10 N"),
    "untrained 1 N": Group(None, "1 N"),
    "untrained 10 N": Group(None, "10 N"),
}
"""The groups of ``ARMS``, in the order of the learning curves' rows; the key is the table's column "group"."""

RANKED_BY: dict[str, str] = {"1 N": "test reward median", "10 N": "test reward"}
"""The column of ``03_bounding`` by which the arms of each bound are ranked against the full run: the 10 N arms by
the mean, because most of their full-run medians are the maximum, a tie."""


@dataclass(frozen=True)
class Arm:
    """One arm of the study, named once: the rest (groups, orders, labels of figures and tables) is derived."""

    key: str
    """The short name: the key of ``study()``'s results and of ``method_labels()``."""
    label: str
    """The name in figures and tables (the column "method" of ``03_bounding``)."""
    group: str
    """A key of ``GROUPS``."""
    config: Callable[[int], ReinforceConfig]
    """The REINFORCE config for a number of training episodes (the budget's: every arm trains on the same seeds,
    for the same episodes, and is tested alike)."""


COURSE_GAUSSIAN: dict[str, Any] = {"hidden": 64, "sigma2": SIGMA2, "init": "normal"}
"""The course's Gaussian policy: 4-64-1 ReLU, N(0, 1) weights, the fixed sigma^2 = 5."""
TEN_N: dict[str, Any] = {"force_bound": 10.0}
"""The env kwargs of the 10 N bound (the default env clips at 1 N)."""


def with_value(episodes: int, **changes: Any) -> ReinforceConfig:
    """REINFORCE with the learned V(s) and the course's Gaussian for ``episodes``, with ``changes`` of the config."""
    return replace(ReinforceConfig(baseline="value", episodes=episodes, policy_kwargs=dict(COURSE_GAUSSIAN)),
                   **changes)


def penalty(coef: float, kind: str = "force2") -> tuple[tuple[str, dict[str, Any]], ...]:
    """The training wrappers of the penalty r - c F^2 (eq. 3.3; ``kind`` "power": r - c |F x_dot|, eq. 3.4)."""
    return (("action_penalty", {"coef": float(coef), "kind": kind}),)


def penalty_label(coef: float, kind: str = "force2") -> str:
    """The label of a penalised arm at 10 N, the study's or the student's own (``r - 0.02 F^2``)."""
    terms = {"force2": "F^2", "abs_force": "abs(F)", "power": "abs(F x_dot)"}
    if kind not in terms:
        raise ValueError(f"the penalty kind must be one of {list(terms)}, got {kind!r}")
    term = terms[kind]
    return f"Gaussian, 10 N, r - {coef:g} {term}"


UNTRAINED = "untrained (1 update)"
"""The end of the untrained arms' labels: one update, so that the policy is the one training starts from."""


def _curriculum(episodes: int) -> ReinforceConfig:
    """The bound widened from 1 N to 10 N over the first half of training (tested at 10 N)."""
    widen = {"start": 1.0, "end": 10.0, "episodes": max(episodes // 2, 1)}
    return with_value(episodes, env_kwargs=TEN_N, wrappers=(("force_curriculum", widen),))


def _penalised(coef: float) -> Callable[[int], ReinforceConfig]:
    """The config of the Gaussian at 10 N trained on r - c F^2 with c = ``coef`` (eq. 3.3), for an arm's ``config``."""
    return lambda n: with_value(n, env_kwargs=TEN_N, wrappers=penalty(coef))


ARMS: tuple[Arm, ...] = (
    # a Gaussian N(mu, 5) that the env clips at 1 N, with the course's constant b = 20
    Arm("clip_1N_course", f"Gaussian, clipped at 1 N, b = {COURSE_B:g} (course)", "1 N",
        lambda n: with_value(n, baseline="constant", baseline_value=COURSE_B)),
    Arm("clip_1N", "Gaussian, clipped at 1 N, with V(s)", "1 N", with_value),
    Arm("clip_1N_sigma", "Gaussian, clipped at 1 N, with V(s), learned sigma", "1 N",
        lambda n: with_value(n, policy_kwargs={**COURSE_GAUSSIAN, "learn_sigma": True})),
    # a = B tanh(u), u ~ N(mu, 5) (eq. 3.1)
    Arm("tanh_1N", "tanh-squashed Gaussian, 1 N", "1 N",
        lambda n: with_value(n, policy="tanh_gaussian", policy_kwargs={**COURSE_GAUSSIAN, "bound": 1.0})),
    Arm("tanh_1N_sigma", "tanh-squashed Gaussian, 1 N, learned sigma", "1 N",
        lambda n: with_value(n, policy="tanh_gaussian",
                             policy_kwargs={**COURSE_GAUSSIAN, "bound": 1.0, "learn_sigma": True})),
    # a = B (2x - 1), x ~ Beta(alpha, beta) (eq. 3.2)
    Arm("beta_1N", "scaled Beta, 1 N", "1 N",
        lambda n: with_value(n, policy="beta", policy_kwargs={"hidden": 64, "bound": 1.0, "init": "normal"})),
    # the Gaussian at 10 N: clipped, penalised (eqs. 3.3-3.4), a curriculum, no bound at all
    Arm("clip_10N", "Gaussian, clipped at 10 N", "10 N", lambda n: with_value(n, env_kwargs=TEN_N)),
    Arm("penalty_10N", penalty_label(PENALTY_COEF), "10 N",
        lambda n: with_value(n, env_kwargs=TEN_N, wrappers=penalty(PENALTY_COEF))),
    Arm("power_10N", penalty_label(POWER_COEF, "power"), "10 N",
        lambda n: with_value(n, env_kwargs=TEN_N, wrappers=penalty(POWER_COEF, "power"))),
    Arm("curriculum", "Gaussian, bound 1 -> 10 N (curriculum)", "10 N", _curriculum),
    Arm("no_limit", "Gaussian, no limit", "10 N", lambda n: with_value(n, env_kwargs={"force_bound": None})),
    # larger c of r - c F^2 (PENALTY_SWEEP)
    *(Arm(f"penalty_10N_c{c:g}", penalty_label(c), "penalty sweep", _penalised(c)) for c in PENALTY_SWEEP),
    # each bound's floor: the Gaussian after one update (whatever the budget), tested in its own env
    Arm("untrained_1N", f"Gaussian, clipped at 1 N, {UNTRAINED}", "untrained 1 N", lambda n: with_value(1)),
    Arm("untrained_10N", f"Gaussian, clipped at 10 N, {UNTRAINED}", "untrained 10 N",
        lambda n: with_value(1, env_kwargs=TEN_N)),
)
"""Every arm of notebook 03, in the order of its table, bars and panels (module docstring)."""


def check_arms(arms: tuple[Arm, ...]) -> None:
    """A clear error for a key or a label given twice, or a group ``GROUPS`` does not have."""
    for field in ("key", "label"):
        names = [getattr(a, field) for a in arms]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"two arms have the same {field}: {twice}")
    unknown = [f"{a.key}: {a.group!r}" for a in arms if a.group not in GROUPS]
    if unknown:
        raise ValueError(f"arms in a group GROUPS does not have ({', '.join(unknown)}); GROUPS: {list(GROUPS)}")


check_arms(ARMS)


def arm(key: str) -> Arm:
    """The arm of ``key``; a clear error for a key ``ARMS`` does not have."""
    for a in ARMS:
        if a.key == key:
            return a
    raise KeyError(f"notebook 03's study has no arm {key!r}; its arms: {[a.key for a in ARMS]}")


# ------------------------------------------------------------------ budget and runs
@dataclass(frozen=True)
class Budget:
    """What the mode changes in this notebook's runs."""

    seeds: tuple[int, ...]
    """Run seeds of the arms not under the 1 N bound (10 N, no bound, the penalty sweep, the 10 N floor)."""
    seeds_1N: tuple[int, ...]
    """Run seeds of the arms under the 1 N bound (their floor included): more, because the notebook ranks them."""
    episodes: int
    """Training episodes per run."""
    test_episodes: int
    """Deterministic test episodes after training."""
    density_samples: int
    """Samples of each histogram of ``plot_squash_density``."""


def default_budget() -> Budget:
    """This mode's budget: fast and full side by side."""
    return Budget(
        seeds=budget(fast=(0, 1), full=tuple(range(5))),
        seeds_1N=budget(fast=(0, 1), full=tuple(range(20))),
        episodes=budget(fast=30, full=1000),
        test_episodes=budget(fast=5, full=100),
        density_samples=budget(fast=20_000, full=400_000),
    )


def episodes() -> int:
    return default_budget().episodes


def seeds() -> list[int]:
    """The run seeds of the arms not under the 1 N bound."""
    return list(default_budget().seeds)


def seeds_1N() -> list[int]:
    """The run seeds of the arms under the 1 N bound."""
    return list(default_budget().seeds_1N)


def arm_seeds(key: str, b: Budget | None = None) -> list[int]:
    """The run seeds of arm ``key``: ``Budget.seeds_1N`` under the 1 N bound, ``Budget.seeds`` otherwise."""
    b = b or default_budget()
    return list(b.seeds_1N if GROUPS[arm(key).group].bound == "1 N" else b.seeds)


@dataclass(frozen=True)
class BoundsRun:
    """One method of notebook 03: a REINFORCE config and what to measure about its forces."""

    reinforce: ReinforceConfig
    """What to train (policy, env bound, training wrappers)."""
    test_env_kwargs: dict[str, Any] | None = None
    """``gymnasium.make`` kwargs of the test env (no wrappers); None: the training env's kwargs."""
    test_episodes: int = 100
    """Deterministic test episodes (the course: 100)."""
    record_every: int = 0
    """Keep a sampled episode of the current policy after update 1 and every ``record_every`` updates (0: none)."""
    stochastic_test: bool = True
    """Also test the policy that acted in training (sampling its actions) on the same starts."""

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["reinforce"] = self.reinforce.to_dict()
        return d


def run_bounds(spec: BoundsRun, seed: int) -> TrainResult:
    """Train ``spec.reinforce`` from ``seed``; add snapshots and the force-aware test.

    ``train``'s result with ``test_returns`` (steps survived, the unpenalised
    return), ``stochastic_test_returns`` (the same starts, the policy sampling;
    empty if ``spec.stochastic_test`` is False) and, added to its ``extras``:
    ``seed``; ``snapshots`` (list of dicts with ``episode``, ``requested``,
    ``applied``, ``mean_action``); ``training_largest_request``, the largest
    requested |F| of every training episode (N, ``helpers.bounds.RequestLog``);
    per test episode ``test_mean_abs_force`` and ``test_max_abs_force`` (N) and
    ``test_work`` (J); and ``final_sigma``, the Gaussian's sigma (before the
    squash for tanh) at the end of training (None for the Beta).
    """
    cfg = spec.reinforce
    test_kwargs = cfg.env_kwargs if spec.test_env_kwargs is None else spec.test_env_kwargs
    probe_env = make_env(cfg.env_id, test_kwargs, ())
    peaks: list[float] = []  # filled by the training env's outermost wrapper, one entry per episode
    snapshots: list[dict[str, Any]] = []
    trained: list[Any] = []
    n_updates = [0]

    def on_update(steps: int, policy: Any) -> None:
        if not trained:
            trained.append(policy)
        n_updates[0] += 1
        k = n_updates[0]
        if spec.record_every and (k == 1 or k % spec.record_every == 0):
            rng = np.random.default_rng([seed, 3, k])  # its own stream: training's is untouched
            ep = episode_forces(policy, probe_env, seed=seed_streams.probe(seed, len(snapshots)), deterministic=False,
                                rng=rng)
            snapshots.append({"episode": k, **{key: np.round(ep[key], 4).tolist()
                                               for key in ("requested", "applied", "mean_action")}})

    logged = (*cfg.wrappers, ("request_log", {"sink": peaks}))  # outermost: it sees every request unclipped
    result = train(replace(cfg, test_episodes=0, wrappers=logged), seed, on_update=on_update)
    if len(peaks) != len(result.lengths):
        raise RuntimeError(f"the request log saw {len(peaks)} training episodes, the trainer ran {len(result.lengths)}")
    policy = trained[0]
    test = evaluate_forces(policy, probe_env, spec.test_episodes, seed)
    sampled: list[float] = []
    if spec.stochastic_test:  # the same starts, the policy sampling as in training (its own generator)
        sampled = evaluate(probe_env, policy, spec.test_episodes, seed, deterministic=False).tolist()
    probe_env.close()
    sigma = float(policy.log_sigma.detach().exp()) if isinstance(policy, GaussianPolicy) else None
    extras = {**result.extras, "seed": int(seed), "snapshots": snapshots, "training_largest_request": peaks,
              "test_mean_abs_force": test["mean_abs_force"], "test_max_abs_force": test["max_abs_force"],
              "test_work": test["work"], "final_sigma": sigma}
    return replace(result, test_returns=[float(n) for n in test["lengths"]],
                   stochastic_test_returns=[float(x) for x in sampled], extras=extras)


def specs(n_episodes: int | None = None) -> dict[str, BoundsRun]:
    """Every arm's run at this mode's budget (or ``n_episodes``): ``{key: BoundsRun}``, in the order of ``ARMS``."""
    n = n_episodes or episodes()
    record = max(n // 20, 1)
    test = default_budget().test_episodes
    return {a.key: BoundsRun(a.config(n), test_episodes=test, record_every=record) for a in ARMS}


def study(only: list[str] | None = None, n_episodes: int | None = None) -> dict[str, list[TrainResult]]:
    """Run (or load from the cache) every arm (or those of ``only``) on its seeds (``arm_seeds``):
    ``{key: [result per seed]}``, each result's ``extras["seed"]`` its run seed.

    The results are in the order of ``ARMS``, whatever the order of ``only``.
    """
    for key in only or ():
        arm(key)
    runs = {k: s for k, s in specs(n_episodes).items() if only is None or k in only}
    by_seeds: dict[tuple[int, ...], list[str]] = {}
    for key in runs:
        by_seeds.setdefault(tuple(arm_seeds(key)), []).append(key)
    out: dict[str, list[TrainResult]] = {}
    for run_seeds, keys in by_seeds.items():
        grid = run(run_bounds, [runs[k] for k in keys], list(run_seeds), name=CACHE_NAME, parse=TrainResult.from_dict)
        out.update(zip(keys, grid, strict=True))
    return {k: out[k] for k in runs}


def method_labels() -> dict[str, str]:
    """Each arm's label by its key."""
    return {a.key: a.label for a in ARMS}


def curve_groups() -> dict[str, list[str]]:
    """The rows of the learning-curves figure: ``{group title: [arm keys]}``, the groups that have a title."""
    return {g.title: [a.key for a in ARMS if a.group == name] for name, g in GROUPS.items() if g.title is not None}


# ------------------------------------------------------------------ analysis
def _log_ndtr(x: np.ndarray) -> np.ndarray:
    return torch.special.log_ndtr(torch.as_tensor(x, dtype=torch.float64)).numpy()


def outside_mass(mu: np.ndarray, sigma: float, bound: float) -> np.ndarray:
    """P(|a| > B) for a ~ N(mu, sigma^2), elementwise: the chance the env clips the sample."""
    mu = np.asarray(mu, dtype=np.float64)
    return np.exp(_log_ndtr((-bound - mu) / sigma)) + np.exp(_log_ndtr((mu - bound) / sigma))


def invisible_score_fraction(mu: np.ndarray, sigma: float, bound: float) -> float:
    """Share of Var[d log pi / d mu] that the env cannot see, averaged over states with means ``mu``.

    The score is (a - mu) / sigma^2, of variance 1 / sigma^2. When a is clipped,
    every a beyond the bound gives the same next state, so the spread of the
    score within the clipped tails, E[Var(score | applied force)], is noise that
    no reward can explain. With h = (B - mu)/sigma, l = (-B - mu)/sigma, and the
    truncated-normal variances sigma^2 (1 + h r_h - r_h^2), r_h = phi(h)/(1 - Phi(h)),
    and sigma^2 (1 - l r_l - r_l^2), r_l = phi(l)/Phi(l), the share is
    mean_s [P_hi Var_hi + P_lo Var_lo] / sigma^2.
    """
    mu = np.asarray(mu, dtype=np.float64)
    h, low = (bound - mu) / sigma, (-bound - mu) / sigma
    log_phi = lambda z: -0.5 * z**2 - 0.5 * math.log(2 * math.pi)  # noqa: E731
    log_p_hi, log_p_lo = _log_ndtr(-h), _log_ndtr(low)
    r_h, r_l = np.exp(log_phi(h) - log_p_hi), np.exp(log_phi(low) - log_p_lo)
    var_hi = np.clip(1.0 + h * r_h - r_h**2, 0.0, 1.0)
    var_lo = np.clip(1.0 - low * r_l - r_l**2, 0.0, 1.0)
    return float(np.mean(np.exp(log_p_hi) * var_hi + np.exp(log_p_lo) * var_lo))


def saturation_over_training(results: list[TrainResult], sigma: float = math.sqrt(SIGMA2),
                             bound: float = 1.0) -> dict[str, np.ndarray]:
    """Per snapshot and seed: ``episode``, P(|a| > B) and the invisible score share (Gaussian policies)."""
    eps = np.array([s["episode"] for s in results[0].extras["snapshots"]])
    mass = np.array([[float(np.mean(outside_mass(s["mean_action"], sigma, bound))) for s in r.extras["snapshots"]]
                     for r in results])
    noise = np.array([[invisible_score_fraction(s["mean_action"], sigma, bound) for s in r.extras["snapshots"]]
                      for r in results])
    return {"episode": eps, "outside_mass": mass, "invisible_score": noise}


def seed_metrics(r: TrainResult) -> dict[str, float]:
    """What one run of the study measured (a row of ``03_bounding_seeds`` without its arm and seed).

    ``test reward``: the course's test (steps survived, the mean of the deterministic episodes);
    ``stochastic test reward``: the same starts, the policy sampling; the final policy's forces in the
    deterministic test: ``mean abs(F) in test (N)`` (a mean over the episodes of each episode's mean),
    ``work per test episode (J)``, ``mean power in test (W)`` (all the work over all the test time) and
    ``largest test force (N)``; of training: ``training steps``, ``clipped share of training steps`` (the steps
    the env clipped over all the training steps, not a mean of per-episode shares), ``largest request in training
    (N)`` (over every training step) and ``sigma at the end of training (N)`` (NaN for the Beta, which has none).
    """
    x = r.extras
    lengths = np.asarray(r.lengths, dtype=np.float64)
    clipped = np.round(np.asarray(x["clip_fraction"], dtype=np.float64) * lengths)  # steps clipped, per episode
    return {
        "test reward": r.test_return,
        "stochastic test reward": r.stochastic_test_return,
        "mean abs(F) in test (N)": float(np.mean(x["test_mean_abs_force"])),
        "work per test episode (J)": float(np.mean(x["test_work"])),
        "mean power in test (W)": float(np.sum(x["test_work"]) / (np.sum(r.test_returns) * TAU)),
        "largest test force (N)": float(np.max(x["test_max_abs_force"])),
        "training steps": int(lengths.sum()),
        "clipped share of training steps": float(clipped.sum() / lengths.sum()),
        "largest request in training (N)": float(np.max(x["training_largest_request"])),
        "sigma at the end of training (N)": math.nan if x["final_sigma"] is None else float(x["final_sigma"]),
    }


def seed_rows(results: dict[str, list[TrainResult]]) -> list[dict[str, Any]]:
    """The long table ``03_bounding_seeds``: one row per arm and run seed, ``arm`` (the label, as in
    ``03_bounding``'s ``method``), ``seed``, then ``seed_metrics``; the arms in the order of ``results``."""
    labels = method_labels()
    return [{"arm": labels.get(key, key), "seed": int(r.extras["seed"]), **seed_metrics(r)}
            for key, runs in results.items() for r in runs]


def _spread(values: list[float]) -> tuple[float, float, float]:
    """Median, smallest and largest of the finite values (NaN, NaN, NaN when there are none: the Beta's sigma)."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan, math.nan, math.nan
    return float(np.median(v)), float(v.min()), float(v.max())


def summary_rows(results: dict[str, list[TrainResult]]) -> list[dict[str, Any]]:
    """The table ``03_bounding``: one row per arm, from its seeds' ``seed_metrics`` (every seed: ``seed_rows``).

    The test reward as the median with the distribution-free order-statistic interval and its exact coverage
    (``helpers.stats.median_ci``: [min, max] at 5 seeds covers 93.75 %), the seeds at the 500 ceiling with a
    Clopper-Pearson interval of their share (``helpers.stats.share_ci``), and the mean and standard deviation;
    the stochastic test's median and mean; the forces of the test as mean and standard deviation over the seeds;
    the clipped share of all training steps (every seed's steps pooled), the largest request in training and
    sigma at the end as median, smallest and largest over the seeds. No bootstrap: at 5 seeds it does not cover.
    """
    groups = {a.key: a.group for a in ARMS}
    labels = method_labels()
    rows = []
    for name, runs in results.items():
        m = [seed_metrics(r) for r in runs]

        def col(metric: str, m: list[dict[str, float]] = m) -> list[float]:
            return [x[metric] for x in m]

        test = col("test reward")
        n, at_max = len(test), int(np.sum(np.asarray(test) >= MAX_EPISODE_STEPS))
        lo, hi, coverage = median_ci(test)
        share_lo, share_hi = share_ci(at_max, n)
        (tm, ts), (fm, fs), (wm, ws), (pm, ps) = (mean_and_spread(col(k)) for k in (
            "test reward", "mean abs(F) in test (N)", "work per test episode (J)", "mean power in test (W)"))
        clipped = sum(c * t for c, t in zip(col("clipped share of training steps"), col("training steps"), strict=True))
        req, req_lo, req_hi = _spread(col("largest request in training (N)"))
        sig, sig_lo, sig_hi = _spread(col("sigma at the end of training (N)"))
        rows.append({
            "method": labels.get(name, name), "group": groups.get(name, ""), "n seeds": n,
            "test reward median": float(np.median(test)), "median CI low": lo, "median CI high": hi,
            "median CI coverage": coverage,
            f"seeds at {MAX_EPISODE_STEPS}": at_max, f"share at {MAX_EPISODE_STEPS} CI low": share_lo,
            f"share at {MAX_EPISODE_STEPS} CI high": share_hi,
            "test reward": tm, "test reward std": ts,
            "stochastic test reward median": float(np.median(col("stochastic test reward"))),
            "stochastic test reward": float(np.mean(col("stochastic test reward"))),
            "mean abs(F) (N)": fm, "mean abs(F) std": fs,
            "work per episode (J)": wm, "work std": ws,
            "mean power (W)": pm, "power std": ps,
            "clipped share of training steps": clipped / sum(col("training steps")),
            "largest request in training, median (N)": req, "largest request in training, smallest (N)": req_lo,
            "largest request in training, largest (N)": req_hi,
            "largest test force (N)": float(np.max(col("largest test force (N)"))),
            "sigma at the end, median (N)": sig, "sigma at the end, smallest (N)": sig_lo,
            "sigma at the end, largest (N)": sig_hi,
        })
    return rows


def pivot_seeds(rows: list[dict[str, Any]], metric: str) -> list[dict[str, Any]]:
    """``seed_rows``' (or the committed ``03_bounding_seeds``') ``metric`` as one row per arm and one column per run
    seed (``seed 0``, ``seed 1``, ...; empty where the arm did not run that seed), to read seed by seed."""
    if rows and metric not in rows[0]:
        raise KeyError(f"the per-seed rows have no column {metric!r}; they have {list(rows[0])}")
    seeds_seen = sorted({int(r["seed"]) for r in rows})
    table: dict[str, dict[str, Any]] = {}
    for r in rows:
        table.setdefault(r["arm"], {"arm": r["arm"], **{f"seed {s}": "" for s in seeds_seen}})
        value = r[metric]
        table[r["arm"]][f"seed {int(r['seed'])}"] = float(value) if value not in ("", None) else ""
    return list(table.values())


def full_run_seeds(metric: str = "test reward", floatfmt: str = ".0f") -> Markdown:
    """The committed full run's ``03_bounding_seeds``: ``metric`` arm by run seed (``pivot_seeds``), labelled."""
    rows = pivot_seeds(plotting.read_full_run("03_bounding_seeds"), metric)
    caption = (f"**The committed full run** (`figures/03_bounding_seeds.csv`, made by `python -m helpers.report`): "
               f"{metric}, arm by run seed:\n\n")
    return Markdown(caption + plotting.markdown_table(rows, floatfmt))


def fast_vs_full_notes(rows: list[dict[str, Any]]) -> list[Markdown]:
    """Per bound of ``RANKED_BY``: does this run order its arms as the committed full run does (``fast_vs_full``)?

    ``rows`` are ``summary_rows``'; an arm the committed ``03_bounding`` has no row for (one added since the full
    run) is left out of the order, and the note says so.
    """
    full = {r["method"] for r in plotting.read_full_run("03_bounding")}
    notes = []
    for bound, column in RANKED_BY.items():
        arms = {r["method"]: r[column] for r in rows if GROUPS[r["group"]].bound == bound}
        if not arms:
            continue
        note = plotting.fast_vs_full({k: v for k, v in arms.items() if k in full}, "03_bounding", "method", column,
                                     what=f"{bound} arms")
        new = [k for k in arms if k not in full]
        if new:
            note = Markdown(f"{note.data} *Not in the committed full run, so not compared: {'; '.join(new)}.*")
        notes.append(note)
    return notes


# ------------------------------------------------------------------- figures
def _after(updates: int) -> str:
    return f"after {updates} update" + ("" if updates == 1 else "s")


def plot_requested_vs_applied(results: list[TrainResult], label: str, bound: float = 1.0,
                              n_points: int = 3) -> Figure:
    """Histograms of requested and applied force at a few points of training, and saturation over training."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    snaps = results[0].extras["snapshots"]
    idx = np.unique(np.linspace(0, len(snaps) - 1, n_points).round().astype(int))
    lim = 12.0
    bins = np.linspace(-lim, lim, 61)
    for j, i in enumerate(idx):
        req = np.concatenate([r.extras["snapshots"][i]["requested"] for r in results])
        app = np.concatenate([r.extras["snapshots"][i]["applied"] for r in results])
        st = plotting.style(j)
        ep = snaps[i]["episode"]
        beyond = np.mean(np.abs(req) > lim)
        axes[0].hist(req, bins=bins, weights=np.full(len(req), 1.0 / (len(req) * (bins[1] - bins[0]))),
                     histtype="step", lw=1.6, color=st["color"], ls=st["linestyle"],
                     label=f"{_after(ep)}: {np.mean(np.abs(req) > bound):.0%} beyond +-{bound:g} N"
                     + (f" ({beyond:.0%} beyond the +-{lim:g} N drawn)" if beyond else ""))
        at_bound = np.mean(np.abs(app) >= bound - 1e-9)
        axes[1].hist(app, bins=np.linspace(-1.2 * bound, 1.2 * bound, 49), density=True, histtype="step", lw=1.6,
                     color=st["color"], ls=st["linestyle"],
                     label=f"{_after(ep)}: {at_bound:.0%} at +-{bound:g} N")
    for ax in axes[:2]:
        ax.axvline(-bound, color="k", lw=0.8, ls=":")
        ax.axvline(bound, color="k", lw=0.8, ls=":")
        ax.set(ylabel="density (1/N)", ylim=(0, 1.45 * ax.get_ylim()[1]))  # room for the legend
        ax.legend(fontsize=8, loc="upper left")
    axes[0].set(xlabel=f"requested force (N), drawn within +-{lim:g} N",
                title=f"(a) what the policy asks for\n{label}, {len(results)} seeds pooled")
    axes[1].set(xlabel="applied force (N)", title="(b) what the env applies")

    sat = saturation_over_training(results, bound=bound)
    plotting.band(axes[2], sat["episode"], sat["outside_mass"], "P(|a| > B) under N(mu(s), 5)", 0)
    plotting.band(axes[2], sat["episode"], sat["invisible_score"], "share of score variance the env cannot see", 1)
    window = min(50, len(results[0].extras["clip_fraction"]))
    clip = np.array([plotting.running_mean(r.extras["clip_fraction"], window) for r in results])
    plotting.band(axes[2], np.arange(1, clip.shape[1] + 1), clip, f"clipped steps (mean of the last {window} episodes)",
                  2, seeds=False)
    axes[2].set(xlabel="training episode", ylabel="fraction", ylim=(0, 1),
                title="(c) saturation over training (visited states)")
    axes[2].legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_learning_curves(results: dict[str, list[TrainResult]],
                         groups: dict[str, list[str]] | None = None) -> Figure:
    """Episode length (steps survived, the unpenalised return) over training: small multiples.

    One small panel per method, a row per group (``curve_groups()`` unless ``groups`` is given: {row title: arm
    keys}), every panel on the same axes: each seed thin, the median over the seeds bold with the interquartile band
    (seeds that learn and seeds that do not make a mean misleading).
    """
    groups = curve_groups() if groups is None else groups
    labels = method_labels()
    rows = [[k for k in names if k in results] for names in groups.values()]
    n_cols = max(len(r) for r in rows)
    fig, axes = plt.subplots(len(rows), n_cols, figsize=(2.9 * n_cols, 2.7 * len(rows) + 0.4), squeeze=False,
                             sharex=True, sharey=True)
    n = len(next(iter(results.values()))[0].lengths)
    window = max(min(100, n // 5), 1)
    for row, title, axs in zip(rows, groups, axes, strict=True):
        for j, (ax, name) in enumerate(zip(axs, row, strict=False)):
            ys = np.array([plotting.running_mean(r.lengths[:n], window) for r in results[name]])
            plotting.band(ax, np.arange(1, n + 1), ys, "", 0, centre="median")
            ax.set_title(textwrap.fill(labels.get(name, name), 36), fontsize=8.5)
            ax.set(ylim=plotting.RETURN_YLIM, xlim=(1, n))
            ax.tick_params(labelsize=8)
            if j == 0:
                ax.set_ylabel(f"{textwrap.fill(title, 28)}\n({len(results[name])} seeds)\n\nsteps survived",
                              fontsize=8.5)
        for ax in axs[len(row):]:
            fig.delaxes(ax)
    for c in range(n_cols):  # the lowest panel of each column carries the x axis
        lowest = axes[max(i for i, row in enumerate(rows) if c < len(row)), c]
        lowest.set_xlabel("training episode", fontsize=8.5)
        lowest.xaxis.set_tick_params(labelbottom=True)
    fig.suptitle(f"Steps survived per episode ({window}-episode running mean): each seed thin (the seeds of a row "
                 "beside its title), the median bold, the band from the 25th to the 75th percentile", fontsize=9.5)
    fig.tight_layout()
    return fig


def plot_force_energy(results: dict[str, list[TrainResult]]) -> Figure:
    """Test reward, mean |F| and mean mechanical power of each method's final policy (mean, median, seeds as dots)."""
    labels = method_labels()
    names = list(results)
    tau = 0.02
    metrics = [
        (f"test reward (steps, {len(next(iter(results.values()))[0].test_returns)} deterministic episodes)",
         lambda r: r.test_return),
        ("mean |F| in test (N)", lambda r: float(np.mean(r.extras["test_mean_abs_force"]))),
        ("mean mechanical power |F x_dot| in test (W)",
         lambda r: float(np.sum(r.extras["test_work"]) / (np.sum(r.test_returns) * tau))),
    ]
    fig, axes = plt.subplots(1, 3, figsize=(15, 0.45 * len(names) + 1.8), sharey=True)
    y = np.arange(len(names))
    for ax, (xlabel, fn) in zip(axes, metrics, strict=True):
        for i, name in enumerate(names):
            vals = np.array([fn(r) for r in results[name]])
            st = plotting.style(i)
            ax.barh(i, vals.mean(), color=st["color"], alpha=0.35, edgecolor="k", lw=0.6,
                    hatch=["", "//", "..", "xx", "\\\\", "++", "--", "oo", "**", "||"][i % 10])
            ax.plot(vals, np.full(len(vals), i), ls="none", marker=st["marker"], color="k", ms=4)
            ax.plot([np.median(vals)] * 2, [i - 0.4, i + 0.4], color="k", lw=2.2)  # the median, over the bar
        ax.set(xlabel=xlabel)
    axes[0].set_yticks(y, [labels.get(n, n) for n in names])
    axes[0].invert_yaxis()
    fig.suptitle("The final policies: bars are means over seeds, the black bar across each the median, "
                 "dots single seeds", fontsize=10)
    fig.tight_layout()
    return fig


def squash_density_check(mu: float, sigma: float, bound: float, n_samples: int = 200_000,
                         seed: int = 0) -> dict[str, Any]:
    """The squashed density (eq. 3.1) on a grid dense near +-B, its integral, and samples to histogram.

    The grid in a is geometric in the distance to the bound (down to 1e-15 B),
    because for large sigma the density piles up within 1e-8 B of the bound.
    """
    d = np.geomspace(1e-15, 1.0, 40_000) * bound
    a = np.unique(np.concatenate([-bound + d, bound - d[::-1]]))
    dens = squashed_density(a, mu, sigma, bound)
    y = a / bound
    u = np.arctanh(y)
    uncorrected = np.exp(-0.5 * ((u - mu) / sigma) ** 2) / (sigma * math.sqrt(2 * math.pi))
    rng = np.random.default_rng(seed)
    samples = bound * np.tanh(mu + sigma * rng.standard_normal(n_samples))
    return {"a": a, "density": dens, "integral": float(np.trapezoid(dens, a)),
            "uncorrected_integral": float(np.trapezoid(uncorrected, a)), "uncorrected": uncorrected,
            "samples": samples}


def beta_density_check(alpha: float, beta: float, bound: float, n_samples: int = 200_000,
                       seed: int = 0) -> dict[str, Any]:
    """The scaled Beta density (eq. 3.2) on a fine grid, its integral, and samples to histogram."""
    a = np.linspace(-bound, bound, 200_001)
    dens = scaled_beta_density(a, alpha, beta, bound)
    rng = np.random.default_rng(seed)
    samples = bound * (2.0 * rng.beta(alpha, beta, n_samples) - 1.0)
    return {"a": a, "density": dens, "integral": float(np.trapezoid(dens, a)), "samples": samples}


def plot_squash_density(n_samples: int | None = None) -> Figure:
    """Eqs. 3.1-3.2 checked: the densities against histograms of samples, with their integrals."""
    n = n_samples or default_budget().density_samples
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    cases = [("tanh: B = 2 N, u ~ N(0.5, 1)", squash_density_check(0.5, 1.0, 2.0, n), 2.0),
             ("tanh: B = 1 N, u ~ N(0.5, 5) (the course's sigma)",
              squash_density_check(0.5, math.sqrt(SIGMA2), 1.0, n), 1.0),
             ("Beta: B = 2 N, x ~ Beta(2, 5)", beta_density_check(2.0, 5.0, 2.0, n), 2.0)]
    for ax, (title, c, bound) in zip(axes, cases, strict=True):
        ax.hist(c["samples"], bins=np.linspace(-bound, bound, 81), density=True, color="0.75",
                label=f"{len(c['samples']):,} samples")
        ax.plot(c["a"], c["density"], color=plotting.COLORS[0], lw=1.8,
                label=f"density, integral {c['integral']:.4f}")
        if "uncorrected" in c:
            ax.plot(c["a"], c["uncorrected"], color=plotting.COLORS[1], ls="--", lw=1.4,
                    label=f"N(atanh(a/B)) without the correction, integral {c['uncorrected_integral']:.3f}")
        ax.set(xlabel="force a (N)", ylabel="density (1/N)", title=title, ylim=(0, None))
        ax.legend(fontsize=8, loc="upper left")
    axes[1].set_ylim(0, 3.0)
    fig.tight_layout()
    return fig


# ------------------------------------------------- an experiment of the student's own
@dataclass(frozen=True)
class OwnBudget:
    """The budget of the student's own penalty experiment (``own_experiment``)."""

    seeds: tuple[int, ...]
    """Run seeds no arm of the study uses (it runs seeds 0-19 at 1 N, 0-4 otherwise), so the experiment is a fresh
    sample."""
    episodes: int
    """Training episodes per run."""
    test_episodes: int
    """Deterministic test episodes after training."""


def own_budget() -> OwnBudget:
    """This mode's budget of the own experiment: two arms on a few fresh seeds, trained within a minute in fast mode."""
    return budget(fast=OwnBudget((20, 21, 22), 300, 10), full=OwnBudget((20, 21, 22, 23, 24), 1000, 100))


OWN_REFERENCE = f"{arm('clip_10N').label} (no penalty)"
"""The label of the experiment's reference arm: the study's ``clip_10N`` on the experiment's seeds."""


def own_spec(coef: float | None, kind: str = "force2", b: OwnBudget | None = None) -> BoundsRun:
    """The Gaussian with V(s) at the 10 N bound, with the penalty ``kind`` of coefficient ``coef`` (None: none)."""
    b = b or own_budget()
    if coef is not None and not (isinstance(coef, int | float) and math.isfinite(coef) and coef > 0):
        raise ValueError(f"the penalty coefficient must be a number > 0, got {coef!r}")
    if kind not in PENALTY_KINDS:
        raise ValueError(f"the penalty kind must be one of {PENALTY_KINDS}, got {kind!r}")
    cfg = arm("clip_10N").config(b.episodes)
    return BoundsRun(cfg if coef is None else replace(cfg, wrappers=penalty(coef, kind)), test_episodes=b.test_episodes)


def own_runs(coef: float | None, kind: str = "force2") -> list[TrainResult]:
    """One arm of the own experiment on every seed of ``own_budget()`` (``coef`` None: the unpenalised reference).

    Both arms run on the same seeds (same initial weights, noise and test starts), so they compare seed by seed.
    """
    b = own_budget()
    (row,) = run(run_bounds, [own_spec(coef, kind, b)], list(b.seeds), name=CACHE_NAME, parse=TrainResult.from_dict)
    return row


def _own_metrics(r: TrainResult) -> dict[str, float]:
    return {"test reward": r.test_return, "mean abs(F) (N)": float(np.mean(r.extras["test_mean_abs_force"]))}


def own_rows(ref: list[TrainResult], mine: list[TrainResult]) -> list[dict[str, Any]]:
    """Seed by seed: each arm's test reward and mean |F|, and the chosen arm minus the reference."""
    rows = []
    for seed, r0, r1 in zip(own_budget().seeds, ref, mine, strict=True):
        a, b = _own_metrics(r0), _own_metrics(r1)
        rows.append({"seed": seed, "test reward, reference": a["test reward"], "test reward, yours": b["test reward"],
                     "difference": b["test reward"] - a["test reward"], "mean abs(F), reference (N)":
                     a["mean abs(F) (N)"], "mean abs(F), yours (N)": b["mean abs(F) (N)"],
                     "difference (N)": b["mean abs(F) (N)"] - a["mean abs(F) (N)"]})
    return rows


def own_verdict(rows: list[dict[str, Any]]) -> list[str]:
    """One line per measure: on how many seeds the chosen arm is above the reference, and the paired p-value."""
    lines = []
    for what, key in (("test reward", "difference"), ("mean abs(F)", "difference (N)")):
        d = np.array([r[key] for r in rows])
        p = sign_flip_p(d)
        lines.append(f"{what}: yours higher on {int(np.sum(d > 0))} of {len(d)} seeds, lower on {int(np.sum(d < 0))}; "
                     f"median difference {np.median(d):+.3g}; exact paired sign-flip p = {p:.3g} "
                     f"(the smallest {len(d)} pairs can give is {2 / 2 ** len(d):.3g})")
    return lines


# ----------------------------------------------------- registered for the report
def figure_requested_vs_applied() -> Figure:
    res = study(["clip_1N"])
    return plot_requested_vs_applied(res["clip_1N"], method_labels()["clip_1N"])


def figure_bounding_methods() -> Figure:
    return plot_learning_curves(study())


def figure_force_energy() -> Figure:
    return plot_force_energy(study())


def figure_squash_density() -> Figure:
    return plot_squash_density()


def table_bounding() -> list[dict[str, Any]]:
    return summary_rows(study())


def table_bounding_seeds() -> list[dict[str, Any]]:
    return seed_rows(study())


FIGURES: dict[str, Callable[[], Figure]] = {
    "03_requested_vs_applied": figure_requested_vs_applied,
    "03_bounding_methods": figure_bounding_methods,
    "03_force_energy": figure_force_energy,
    "03_squash_density": figure_squash_density,
}
"""The report's figures of this notebook: name -> function drawing it."""
TABLES: dict[str, Callable[[], list[dict[str, Any]]]] = {
    "03_bounding": table_bounding,
    "03_bounding_seeds": table_bounding_seeds,
}
"""The report's tables of this notebook: name -> function returning its rows."""


_SEEDS_TABLE = "03_bounding_seeds"
_COURSE = "Gaussian, clipped at 1 N, b = 20 (course)"
_CLIP = "Gaussian, clipped at 1 N, with V(s)"
_CLIP_SIGMA = "Gaussian, clipped at 1 N, with V(s), learned sigma"
_TANH = "tanh-squashed Gaussian, 1 N"
_TANH_SIGMA = "tanh-squashed Gaussian, 1 N, learned sigma"
_BETA = "scaled Beta, 1 N"
_CLIP_10 = "Gaussian, clipped at 10 N"
_PENALTY_002 = "Gaussian, 10 N, r - 0.02 F^2"
_POWER = "Gaussian, 10 N, r - 0.1 abs(F x_dot)"
_CURRICULUM = "Gaussian, bound 1 -> 10 N (curriculum)"
_NO_LIMIT = "Gaussian, no limit"
_PENALTY_02 = "Gaussian, 10 N, r - 0.2 F^2"
_UNTRAINED_10 = "Gaussian, clipped at 10 N, untrained (1 update)"


def _claim(id: str, statement: str, first: str, second: str, metric: str = "test reward", **kw: Any) -> Claim:
    return Claim(id=id, notebook="03", statement=statement, table=_SEEDS_TABLE, metric=metric, first=first,
                 second=second, **kw)


CLAIMS: tuple[Claim, ...] = (
    # the 1 N arms: 20 paired seeds
    _claim("value_beats_b20", "at 1 N, the clipped Gaussian with V(s) tests higher than the course's b = 20",
           _CLIP, _COURSE),
    _claim("clip_beats_beta", "at 1 N, the clipped Gaussian with V(s) tests higher than the scaled Beta", _CLIP, _BETA),
    _claim("tanh_beats_beta", "at 1 N, the tanh-squashed Gaussian tests higher than the scaled Beta", _TANH, _BETA),
    _claim("clip_vs_tanh", "the seeds do not settle whether clipping or tanh-squashing tests higher at 1 N",
           _CLIP, _TANH, unsettled=True),
    _claim("learned_sigma_clip", "the seeds do not settle whether learning sigma changes the clipped arm's test",
           _CLIP_SIGMA, _CLIP, unsettled=True),
    _claim("learned_sigma_tanh", "the seeds do not settle whether learning sigma changes the tanh arm's test",
           _TANH_SIGMA, _TANH, unsettled=True),
    _claim("learned_sigma_clips_less", "learning sigma lowers the share of training steps the env clips",
           _CLIP_SIGMA, _CLIP, metric="clipped share of training steps", direction="less"),
    # the 10 N arms: 5 paired seeds, never below p = 0.0625, so none of their comparisons can be settled
    _claim("penalty_force", "the seeds do not settle whether r - 0.02 F^2 lowers the test's mean force at 10 N",
           _PENALTY_002, _CLIP_10, metric="mean abs(F) in test (N)", direction="less", unsettled=True),
    _claim("power_penalty_power", "the seeds do not settle whether r - 0.1 |F x_dot| lowers the test's mean power",
           _POWER, _CLIP_10, metric="mean power in test (W)", direction="less", unsettled=True),
    _claim("no_limit_force", "the seeds do not settle whether the unlimited Gaussian tests with less force than 10 N",
           _NO_LIMIT, _CLIP_10, metric="mean abs(F) in test (N)", direction="less", unsettled=True),
    _claim("curriculum_vs_10N", "the seeds do not settle whether the curriculum tests differently from plain 10 N",
           _CURRICULUM, _CLIP_10, unsettled=True),
    _claim("penalty_02_below_10N", "the seeds do not settle that r - 0.2 F^2 tests below plain 10 N",
           _PENALTY_02, _CLIP_10, direction="less", unsettled=True),
    _claim("penalty_02_vs_untrained", "the seeds do not settle whether r - 0.2 F^2 tests above the untrained policy",
           _PENALTY_02, _UNTRAINED_10, unsettled=True),
)
"""The comparisons the notebook's prose makes, one family (Holm over all of them): the 1 N arms on 20 paired
seeds, the 10 N arms on 5 (whose smallest two-sided sign-flip p, 0.0625, can never reach the 5 % level)."""
