"""Several REINFORCE runs trained side by side in one process, with ``train``'s exact numbers.

``helpers.reinforce.train`` is the loop students read: one env, one step at a time. Much of its time goes to
what Python pays per step (a forward pass on a ``(4,)`` array, an env step of a few float operations), not to
arithmetic. :func:`train_many` runs the same loop for several runs (seeds, or configs on the same env) at once:
at every step, all their states go through one stacked forward pass and one vectorised env step, and each run's
updates are ``train``'s own calls, on its own policy, optimiser and random streams, at the end of each of its
episodes; a run that finishes hands its row to the next. :func:`train_seeds` is the same for the seeds of one
config. The updates themselves cost what they cost in ``train``, so the gain is the per-step part
(``benchmarks/side_by_side.py`` measures it).

The operations of each run are ``train``'s, in ``train``'s order, so every number comes out the same. The tests
check it bit for bit against ``train`` for every baseline, on whatever machine the suite runs; should one fail on
some machine, the sweeps there would give other numbers than ``train`` does (as another CPU does), not wrong ones.
Why the numbers are the same:

* the forward pass is ``numpy.matmul`` on the stacked weights, which computes each seed's slice as ``np.dot``
  computes it alone;
* the env step is ``ContinuousCartPoleEnv.dynamics`` on arrays (the same IEEE operations, elementwise),
  with ``math.cos`` and ``math.sin`` per seed; starts come from each seed's own env (``env.reset``), so its
  random stream is ``train``'s;
* each seed's noise is drawn from its own ``numpy.random.Generator`` in blocks, the same values in the same
  order as one draw per step (the generator is used for nothing else);
* the test (``test_episodes`` deterministic episodes, then the stochastic test on the same starts) plays each
  seed's episodes one after another, as ``helpers.evaluation.course_test`` does, all seeds side by side.

What it covers: :func:`supports` says which configs (the Gaussian policy with a fixed sigma, on
``ContinuousCartPole-v0`` with no wrappers, every baseline, an episode or env-step budget: notebook 02's
runs). ``helpers.experiments.run`` computes such jobs this way, up to ``helpers.experiments.SIDE_BY_SIDE`` in a
group.

The clock: ``seconds`` of each result is its share of the group's training seconds, in proportion to its env
steps (the runs train at once, so none has a clock of its own).
"""

from __future__ import annotations

import collections
import inspect
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from torch import nn

from helpers import seeds as seed_streams
from helpers.envs import ENV_ID, ContinuousCartPoleEnv
from helpers.policies import GaussianPolicy, NumpyMLP, ValueBaseline, _float64, _relu
from helpers.registry import make_policy
from helpers.reinforce import RECORDS, ReinforceConfig, grad_norm, reinforce_loss, value_step
from helpers.results import TrainResult
from helpers.returns import discounted_returns
from helpers.wrappers import make_env

_DEFAULTS = {"force_bound": inspect.signature(ContinuousCartPoleEnv).parameters["force_bound"].default,
             "hidden": inspect.signature(GaussianPolicy).parameters["hidden"].default}
"""The defaults ``batch_key`` fills in: the env's bound and the policy's hidden size."""

_NOISE_BLOCK = 512
"""Normal draws taken from each run's generator at a time."""


def supports(config: Any) -> bool:
    """Whether :func:`train_many` gives ``train``'s numbers for ``config``: a ``ReinforceConfig`` of the Gaussian
    policy with a fixed sigma, on ``ContinuousCartPole-v0`` (its ``force_bound`` only), with no wrappers."""
    return (
        isinstance(config, ReinforceConfig)
        and config.policy == "gaussian"
        and not config.policy_kwargs.get("learn_sigma", False)
        and config.env_id == ENV_ID
        and set(config.env_kwargs) <= {"force_bound"}
        and not config.wrappers
    )


def batch_key(config: ReinforceConfig) -> tuple[Any, ...]:
    """Runs whose configs share this key can be trained side by side: the same force bound and the same hidden size
    (what a config leaves out is the env's and the policy's default)."""
    return (config.env_kwargs.get("force_bound", _DEFAULTS["force_bound"]),
            config.policy_kwargs.get("hidden", _DEFAULTS["hidden"]))


@dataclass
class _Run:
    """One run: what ``train`` holds in its locals."""

    config: ReinforceConfig
    seed: int
    env: Any
    policy: GaussianPolicy
    opt: torch.optim.Optimizer
    value: ValueBaseline | None = None
    value_opt: torch.optim.Optimizer | None = None
    log: dict[str, list[float]] = field(default_factory=lambda: {key: [] for key in RECORDS})
    episodes: int = 0
    steps: int = 0


def _layers(net: NumpyMLP) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    match net.layers:
        case [(W1, b1), act, (W2, b2)] if act is _relu and W2.shape[0] == 1:
            return W1, b1, W2, b2
    raise TypeError("side by side: the policy's mean must be Linear - ReLU - Linear with one output")


class _Rows:
    """The runs acting now, side by side: row i of every array is ``runs[i]``'s.

    ``forward(X)`` is each row's ``NumpyMLP`` mean at its state (``numpy.matmul`` on the stacked weights);
    ``noise()`` one standard normal draw per row from the row's own generator, taken ``_NOISE_BLOCK`` at a time
    (every row draws once a step, so one position serves all; a row that joins later gets its first draws at that
    position). ``put(row, run, rng)`` puts a run in a row, ``drop(rows, ...)`` stops rows.
    """

    def __init__(self, runs: list[_Run], rngs: list[np.random.Generator] | None) -> None:
        self.runs = list(runs)
        layers = [_layers(r.policy._mean_np) for r in runs]
        self.W1 = np.stack([w[0] for w in layers])  # (k, hidden, n)
        self.b1 = np.stack([w[1] for w in layers])[:, :, None]  # (k, hidden, 1)
        self.W2 = np.stack([w[2] for w in layers])  # (k, 1, hidden)
        self.b2 = np.stack([w[3] for w in layers])[:, :, None]  # (k, 1, 1)
        self.sigma = np.array([r.policy._sigma_np for r in runs])
        self.rngs = None if rngs is None else list(rngs)
        self.position = 0
        if self.rngs is not None:
            self.block = np.stack([rng.standard_normal(_NOISE_BLOCK) for rng in self.rngs])
        self.index = np.arange(len(self.runs))

    def refresh(self, row: int) -> None:
        """Row ``row``'s weights after its policy's update: what its ``sync`` would copy to its numpy copy."""
        first, _, last = self.runs[row].policy.mean_net
        assert isinstance(first, nn.Linear) and isinstance(last, nn.Linear)  # as _layers checked
        self.W1[row], self.b1[row, :, 0] = _float64(first.weight), _float64(first.bias)
        self.W2[row], self.b2[row, :, 0] = _float64(last.weight), _float64(last.bias)

    def put(self, row: int, run: _Run, rng: np.random.Generator) -> None:
        """``run`` acts in row ``row`` from the next step on, drawing from ``rng``."""
        assert self.rngs is not None
        self.runs[row], self.rngs[row] = run, rng
        self.refresh(row)
        self.sigma[row] = run.policy._sigma_np
        self.block[row, self.position:] = rng.standard_normal(_NOISE_BLOCK - self.position)

    def forward(self, X: np.ndarray) -> np.ndarray:
        """``(k, n)`` states -> ``(k,)`` means: per row, ``dot(W2, maximum(dot(W1, x) + b1, 0)) + b2``."""
        h = np.maximum(np.matmul(self.W1, X[:, :, None]) + self.b1, 0.0)
        return (np.matmul(self.W2, h) + self.b2)[:, 0, 0]

    def noise(self) -> np.ndarray:
        """``(k,)``: each row's next draw."""
        assert self.rngs is not None
        if self.position == _NOISE_BLOCK:
            for row, rng in enumerate(self.rngs):
                self.block[row] = rng.standard_normal(_NOISE_BLOCK)
            self.position = 0
        self.position += 1
        return self.block[:, self.position - 1]

    def drop(self, rows: list[int], *arrays: np.ndarray) -> tuple[np.ndarray, ...]:
        """Stop ``rows`` (their runs finished); the others keep their order. Returns ``arrays`` (one row per row of
        this) without those rows."""
        keep = np.setdiff1d(self.index, rows)
        self.runs = [self.runs[i] for i in keep]
        self.W1, self.b1, self.W2, self.b2, self.sigma = (a[keep] for a in (self.W1, self.b1, self.W2, self.b2,
                                                                              self.sigma))
        if self.rngs is not None:
            self.rngs = [self.rngs[i] for i in keep]
            self.block = self.block[keep]
        self.index = np.arange(len(self.runs))
        return tuple(a[keep] for a in arrays)


class _Physics:
    """``ContinuousCartPoleEnv.step`` on ``(k,)`` arrays of states and forces (its ``dynamics``, its bound, its end)."""

    def __init__(self, env: ContinuousCartPoleEnv) -> None:
        if env.on_out_of_bound != "clip":
            raise ValueError("side by side: the env must clip out-of-bound forces")
        self.env = env
        self.bound = env.force_bound

    def applied(self, requested: np.ndarray) -> np.ndarray:
        """The forces the env applies: ``requested`` clipped to the bound; a ValueError for a non-finite one."""
        if not math.isfinite(requested.sum()) and not np.all(np.isfinite(requested)):
            bad = requested[~np.isfinite(requested)][0]
            raise ValueError(f"action must be a finite force in newtons, got {bad} (NaN or infinite)")
        b = self.bound
        return requested if b is None else np.minimum(np.maximum(requested, -b), b)

    def step(self, X: np.ndarray, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The states after one step from ``X (k, 4)`` with ``force (k,)``, and which of them ended the episode."""
        e = self.env
        x, x_dot, theta, theta_dot = X.T
        costheta = np.fromiter(map(math.cos, theta.tolist()), np.float64, len(theta))
        sintheta = np.fromiter(map(math.sin, theta.tolist()), np.float64, len(theta))
        new = np.stack(e.dynamics(x, x_dot, theta, theta_dot, force, costheta, sintheta), axis=1)
        terminated = (np.abs(new[:, 0]) > e.x_threshold) | (np.abs(new[:, 2]) > e.theta_threshold_radians)
        return new, terminated


def _start(config: ReinforceConfig, seed: int) -> _Run:
    """What ``train`` sets up before its loop, in its order (torch's generator seeds the policy, then the critic)."""
    torch.manual_seed(seed)
    env = make_env(config.env_id, config.env_kwargs, config.wrappers)
    env.action_space.seed(seed)
    n_obs = int(np.prod(env.observation_space.shape or ()))
    policy = make_policy(config.policy, n_obs=n_obs, **config.policy_kwargs)
    assert isinstance(policy, GaussianPolicy)
    run = _Run(config, seed, env, policy, torch.optim.Adam(policy.parameters(), lr=config.lr, foreach=True))
    if config.baseline == "value":
        run.value = ValueBaseline(n_obs)
        run.value_opt = torch.optim.Adam(run.value.parameters(), lr=config.value_lr, foreach=True)
    return run


def _update(run: _Run, states: np.ndarray, zs: np.ndarray, requested: np.ndarray, applied: np.ndarray) -> None:
    """``train``'s body after ``collect_episode``, for one episode of ``run`` (T steps, every reward 1)."""
    config = run.config
    rewards = [1.0] * len(states)
    G = discounted_returns(rewards, config.gamma)
    states_t = torch.as_tensor(states, dtype=torch.float32)
    zs_t = torch.as_tensor(zs, dtype=torch.float32)
    values = None
    if run.value is not None and run.value_opt is not None:
        values = value_step(run.value, run.value_opt, states_t, G)
    policy = run.policy
    loss = reinforce_loss(policy.log_prob(states_t, zs_t), G, config.baseline, config.baseline_value, values)
    diagnostics = policy.diagnostics(states_t, zs_t)
    run.opt.zero_grad()
    loss.backward()
    norm = grad_norm(policy)
    run.opt.step()  # train's policy.sync() follows: here the row's weights (_Rows.refresh), and sync at the end
    log = run.log  # helpers.reinforce.record_episode, on the arrays of the episode
    log["returns"].append(float(np.sum(rewards)))
    log["lengths"].append(len(rewards))
    log["grad_norms"].append(norm)
    req, app = np.abs(requested), np.abs(applied)
    log["mean_abs_requested_force"].append(float(np.mean(req)))
    log["mean_abs_applied_force"].append(float(np.mean(app)))
    log["clip_fraction"].append(float(np.mean(req != app)))
    for key, val in diagnostics.items():
        log.setdefault(key, []).append(val)
    run.episodes += 1
    run.steps += len(rewards)


def _physics_and_limit(env: Any) -> tuple[_Physics, int]:
    unwrapped = env.unwrapped
    assert isinstance(unwrapped, ContinuousCartPoleEnv)
    return _Physics(unwrapped), int(env.spec.max_episode_steps)


def _train(jobs: list[tuple[ReinforceConfig, int]], width: int) -> list[_Run]:
    """Every job's training loop, at most ``width`` side by side; a finished run's row goes to the next job."""
    pending = collections.deque(jobs)
    first = [_start(*pending.popleft()) for _ in range(min(width, len(pending)))]
    done_runs: list[_Run] = list(first)
    physics, limit = _physics_and_limit(first[0].env)
    rows = _Rows(first, [np.random.default_rng(r.seed) for r in first])  # train's generator, one per run
    X = np.stack([r.env.reset(seed=seed_streams.training(r.seed))[0] for r in first])
    buf_s = np.empty((len(first), limit, X.shape[1]))  # each row's episode so far: states, draws, applied forces
    buf_z, buf_f = np.empty((len(first), limit)), np.empty((len(first), limit))
    t = np.zeros(len(first), dtype=np.intp)
    while rows.runs:
        A = rows.forward(X) + rows.sigma * rows.noise()  # each run's mu + sigma * eps
        F = physics.applied(A)
        index = rows.index
        buf_s[index, t], buf_z[index, t], buf_f[index, t] = X, A, F
        X, terminated = physics.step(X, F)
        t += 1
        ended = terminated | (t >= limit)
        if not ended.any():
            continue
        finished = []
        for row in np.flatnonzero(ended).tolist():
            run, T = rows.runs[row], int(t[row])
            _update(run, buf_s[row, :T].copy(), buf_z[row, :T, None].copy(), buf_z[row, :T], buf_f[row, :T])
            rows.refresh(row)
            t[row] = 0
            if not run.config.finished(run.episodes, run.steps):
                X[row] = run.env.reset()[0]
                continue
            run.env.close()
            if pending:  # the next job takes the row
                new = _start(*pending.popleft())
                done_runs.append(new)
                rows.put(row, new, np.random.default_rng(new.seed))
                X[row] = new.env.reset(seed=seed_streams.training(new.seed))[0]
            else:
                finished.append(row)
        if finished:
            X, t, buf_s, buf_z, buf_f = rows.drop(finished, X, t, buf_s, buf_z, buf_f)
    for run in done_runs:
        run.policy.sync()  # its numpy copy, for the test and whoever reads the policy
    return done_runs


def _test(runs: list[_Run], deterministic: bool) -> dict[int, list[float]]:
    """``course_test`` of every run's final policy (``config.test_episodes`` episodes; stochastic: the policy samples
    from ``default_rng(seeds.test(seed))``), side by side: each run's episodes one after another, as there."""
    runs = [r for r in runs if r.config.test_episodes]
    returns: dict[int, list[float]] = {id(r): [] for r in runs}
    if not runs:
        return returns
    envs = {id(r): make_env(r.config.env_id, r.config.env_kwargs, r.config.wrappers) for r in runs}
    physics, limit = _physics_and_limit(envs[id(runs[0])])
    rows = _Rows(runs, None if deterministic else [np.random.default_rng(seed_streams.test(r.seed)) for r in runs])
    starts = {id(r): seed_streams.first("test", r.seed, r.config.test_episodes) for r in runs}
    X = np.stack([envs[id(r)].reset(seed=starts[id(r)][0])[0] for r in runs])
    t = np.zeros(len(runs), dtype=np.intp)
    while rows.runs:
        A = rows.forward(X)
        if not deterministic:
            A = A + rows.sigma * rows.noise()
        X, terminated = physics.step(X, physics.applied(A))
        t += 1
        ended = terminated | (t >= limit)
        if not ended.any():
            continue
        finished = []
        for row in np.flatnonzero(ended).tolist():
            key = id(rows.runs[row])
            returns[key].append(float(t[row]))  # run_episode's sum of the rewards, 1.0 a step
            t[row] = 0
            if len(returns[key]) < len(starts[key]):
                X[row] = envs[key].reset(seed=starts[key][len(returns[key])])[0]
            else:
                finished.append(row)
        if finished:
            X, t = rows.drop(finished, X, t)
    for env in envs.values():
        env.close()
    return returns


def train_many(jobs: Sequence[tuple[ReinforceConfig, int]], width: int | None = None) -> list[TrainResult]:
    """``[helpers.reinforce.train(config, seed) for config, seed in jobs]``, computed side by side: the same numbers
    (module docstring) but for ``seconds``, each run's share of the batch's training seconds in proportion to its
    env steps. Every config must be one :func:`supports`, all with one :func:`batch_key`; at most ``width`` runs
    act at once (None: all of them; ``helpers.experiments.run`` passes groups of ``SIDE_BY_SIDE``)."""
    jobs = [(config, int(seed)) for config, seed in jobs]
    if not jobs:
        raise ValueError("train_many needs at least one (config, seed) job")
    for config, seed in jobs:
        if not supports(config):
            raise ValueError(
                "side by side (train_many, train_seeds) trains only the Gaussian policy with a fixed sigma on "
                "ContinuousCartPole-v0 (force_bound only) with no wrappers (see supports()); use "
                f"helpers.reinforce.train for this config: {config!r}")
        seed_streams.training(seed)  # a run seed of the streams' range, or a ValueError saying so
    keys = sorted({batch_key(config) for config, _ in jobs}, key=repr)
    if len(keys) > 1:
        raise ValueError("side by side, every config needs the same force bound and hidden size; these jobs have "
                         f"(force bound, hidden) = {', '.join(map(str, keys))}: group them by batch_key(config)")
    if width is not None and (isinstance(width, bool) or not isinstance(width, int) or width < 1):
        raise ValueError(f"width must be a positive integer (runs side by side) or None, got {width!r}")
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    runs = _train(jobs, len(jobs) if width is None else width)
    seconds = time.perf_counter() - t0
    tests, sampled = _test(runs, True), _test(runs, False)
    total = sum(r.steps for r in runs)
    results = []
    for run in runs:
        log = run.log
        extras = {key: v for key, v in log.items() if key not in ("returns", "lengths")}
        results.append(TrainResult(steps=int(np.sum(log["lengths"])), seconds=seconds * run.steps / total,
                                   returns=log["returns"], lengths=[int(n) for n in log["lengths"]],
                                   test_returns=tests.get(id(run), []),
                                   stochastic_test_returns=sampled.get(id(run), []), extras=extras))
    return results


def train_seeds(config: ReinforceConfig, seeds: Sequence[int], width: int | None = None) -> list[TrainResult]:
    """``[helpers.reinforce.train(config, s) for s in seeds]`` side by side (:func:`train_many`)."""
    return train_many([(config, s) for s in seeds], width)
