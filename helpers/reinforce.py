"""REINFORCE (Williams, 1992), the Monte-Carlo policy gradient.

Sutton & Barto's box (section 13.3), in the course's variant:

    for each episode:
        generate S_0, A_0, R_1, ..., S_{T-1}, A_{T-1}, R_T following pi_theta
        G_t = sum_{k=t}^{T-1} gamma^(k-t) R_{k+1}              (return-to-go)
        w_t = G_t                                              (a) no baseline
            = G_t - b                                          (b) constant baseline
            = (G_t - mean G) / std G                           (c) normalised returns
            = G_t - V_w(S_t)                                   (d) learned value baseline
        loss(theta) = -(1/T) sum_t w_t log pi_theta(A_t | S_t)  (the course: mean over steps)
        one Adam step on theta (and, for (d), on w with (G_t - V_w(S_t))^2)

Three more weights take normalisation apart into its two steps, centring and
scaling, for notebook 02's fair comparison (std over the episode's steps):

        w_t = G_t - mean G                                     'centred'
            = G_t / std G                                      'scaled'
            = (G_t - b) / std G                                'constant_scaled'

As in the course template, the gamma^t factor of the policy-gradient theorem
is left out (notebook 01 discusses this).

``train`` is this box, one line per step of it, and notebook 02's exercise
line for line: ``collect_episode``, ``discounted_returns`` (eq. 1 of the
notebook), the critic's ``value_step`` for (d), ``reinforce_loss`` (eq. 2),
one Adam step (eq. 3), then ``record_episode`` keeps what the figures need.
The episode is collected with the policy's numpy copy (no autograd graph per
step) and the log-probabilities of all T steps are computed in one batch:
``obs (T, n)``, ``z (T, d)``, ``log_prob (T,)``, ``w (T,)``.

The update is on-policy: the actions are pi_theta's own. (Notebook 04's
epsilon-greedy behaviour, which acts with another distribution than the one it
trains, has its importance-weighted update in ``helpers.studies.nb04``.)
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from functools import partial
from typing import Any

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

from helpers import seeds
from helpers.evaluation import course_test
from helpers.policies import Policy, ValueBaseline
from helpers.registry import make_policy
from helpers.results import TrainResult
from helpers.returns import discounted_returns, normalise
from helpers.wrappers import make_env

BASELINES = ("none", "constant", "normalised", "value", "centred", "scaled", "constant_scaled")


@dataclass(frozen=True)
class ReinforceConfig:
    """REINFORCE settings. The defaults are the course template's (COURSE_FACTS.md)."""

    baseline: str = "none"
    """'none', 'constant' (w = G - baseline_value), 'normalised' or 'value' (learned V(s)); or one of
    normalisation's two halves, 'centred', 'scaled', 'constant_scaled' (module docstring)."""
    baseline_value: float = 20.0
    """b of the constant baseline ('constant' and 'constant_scaled')."""
    episodes: int = 1000
    """Training episodes, one update each (at most this many when ``total_steps`` is set)."""
    total_steps: int | None = None
    """A budget in env steps instead of episodes (None: ``episodes`` alone decides): training stops at the end of
    the episode during which the env-step count reaches ``total_steps`` (an episode is never cut), or after
    ``episodes`` episodes if that comes first. The actor-critic's unit, for a comparison at equal env steps."""
    gamma: float = 0.98
    """Discount factor of the return-to-go."""
    lr: float = 5e-3
    """Adam learning rate of the policy."""
    value_lr: float = 5e-3
    """Adam learning rate of the value baseline (baseline='value')."""
    policy: str = "gaussian"
    """Name in ``helpers.registry.POLICIES``."""
    policy_kwargs: dict[str, Any] = field(default_factory=lambda: {"hidden": 64, "sigma2": 5.0, "init": "normal"})
    """Keyword arguments of the policy (the template: 4-64-1 ReLU, N(0,1) weights, sigma^2 = 5)."""
    env_id: str = "ContinuousCartPole-v0"
    """Gymnasium id of the environment."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments of ``gymnasium.make`` (e.g. ``{"force_bound": 10.0}``)."""
    wrappers: tuple[Any, ...] = ()
    """``(name, kwargs)`` pairs from ``helpers.wrappers.WRAPPERS``, applied in order."""
    test_episodes: int = 100
    """Deterministic test episodes after training (the course: 100)."""

    def __post_init__(self) -> None:
        if self.baseline not in BASELINES:
            raise ValueError(f"baseline must be one of {BASELINES}, got {self.baseline!r}")
        if self.episodes < 1 or self.test_episodes < 0:
            raise ValueError("episodes must be >= 1 and test_episodes >= 0")
        if self.total_steps is not None and (
            isinstance(self.total_steps, bool) or not isinstance(self.total_steps, int) or self.total_steps < 1
        ):
            raise ValueError(f"total_steps must be None or a positive integer (env steps), got {self.total_steps!r}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {self.gamma}")
        if not self.lr > 0:
            raise ValueError(f"lr must be positive, got {self.lr}")

    def finished(self, episodes: int, steps: int) -> bool:
        """Whether training stops after ``episodes`` episodes that took ``steps`` env steps in all: the episode
        budget is spent, or the env-step budget (``total_steps``, if set) is reached. ``train``'s stopping rule."""
        return episodes >= self.episodes or (self.total_steps is not None and steps >= self.total_steps)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (the cache key); ``total_steps`` only when set, so runs by episodes keep their keys."""
        d = asdict(self)
        d["wrappers"] = [list(w) if not isinstance(w, str) else w for w in self.wrappers]
        if self.total_steps is None:
            del d["total_steps"]
        return d


def episode_weights(
    returns: np.ndarray, baseline: str, b: float = 20.0, values: np.ndarray | None = None
) -> np.ndarray:
    """The weight w_t of log pi(A_t|S_t) for each baseline variant (module docstring)."""
    if baseline == "none":
        return returns
    if baseline == "constant":
        return returns - b
    if baseline == "normalised":
        return normalise(returns)
    if baseline == "value":
        if values is None:
            raise ValueError("baseline='value' needs the values V(S_t)")
        return returns - values
    if baseline == "centred":
        return returns - returns.mean()
    if baseline in ("scaled", "constant_scaled"):
        shifted = returns - b if baseline == "constant_scaled" else returns
        std = float(np.std(returns))
        return shifted / std if std > 1e-8 else shifted
    raise ValueError(f"unknown baseline {baseline!r}")


def reinforce_loss(
    log_probs: torch.Tensor,
    returns: torch.Tensor | np.ndarray,
    baseline: str,
    b: float = 20.0,
    values: torch.Tensor | np.ndarray | None = None,
) -> torch.Tensor:
    """REINFORCE's loss for one episode, -(1/T) sum_t w_t log pi(A_t|S_t), a 0-d tensor (the course's mean).

    ``log_probs (T,)`` carries the policy's gradient; ``returns (T,)`` are the
    G_t; w_t = ``episode_weights(G, baseline, b, values)`` is a constant: the
    values ``V(S_t) (T,)`` of the 'value' baseline are detached, so this loss
    moves only the policy (the critic has its own loss, (G_t - V(S_t))^2).
    The reference of notebook 02's exercise, and the loss of ``train``.
    """
    def plain(x: torch.Tensor | np.ndarray) -> np.ndarray:
        return np.asarray(x.detach().cpu().numpy() if isinstance(x, torch.Tensor) else x, dtype=np.float64)

    G = plain(returns)
    if log_probs.shape != G.shape:
        raise ValueError(f"log_probs {tuple(log_probs.shape)} and returns {G.shape} must both have shape (T,)")
    w = torch.as_tensor(episode_weights(G, baseline, b, None if values is None else plain(values)),
                        dtype=log_probs.dtype)
    return -(log_probs * w).mean()


RECORDS = ("returns", "lengths", "grad_norms", "mean_abs_requested_force", "mean_abs_applied_force", "clip_fraction")
"""The per-episode lists of ``train``'s result (the policy's ``diagnostics`` add their own keys after these)."""


def collect_episode(
    env: Any, policy: Policy, obs: np.ndarray, rng: np.random.Generator
) -> tuple[list[np.ndarray], list[np.ndarray], list[float], list[dict[str, Any]]]:
    """Play one episode from ``obs`` with ``policy.sample``: the states S_t, the draws z_t (what ``log_prob``
    needs of A_t), the rewards R_{t+1} and the env's ``info`` dicts (the continuous env's forces), T of each."""
    states, zs, rewards, infos = [], [], [], []
    sample, step = policy.sample, env.step
    done = False
    while not done:
        z, action = sample(obs, rng)
        states.append(obs)
        zs.append(z)
        obs, reward, terminated, truncated, info = step(action)
        rewards.append(reward)
        infos.append(info)
        done = terminated or truncated
    return states, zs, rewards, infos


def value_step(value: ValueBaseline, value_opt: torch.optim.Optimizer, states_t: torch.Tensor,
               G: np.ndarray) -> torch.Tensor:
    """One Adam step of the critic on mean_t (G_t - V_w(S_t))^2; the values ``V_w(S_t) (T,)`` from before it."""
    values = value(states_t)
    value_loss = ((torch.as_tensor(G, dtype=torch.float32) - values) ** 2).mean()
    value_opt.zero_grad()
    value_loss.backward()
    value_opt.step()
    return values


def grad_norm(module: nn.Module) -> float:
    """The L2 norm of the gradient over all parameters, sqrt(sum_p ||grad p||^2) (``torch.nn.utils.get_total_norm``)."""
    grads = [p.grad for p in module.parameters() if p.grad is not None]
    if not grads:
        raise ValueError("grad_norm: no parameter has a gradient (call backward() first)")
    return float(torch.nn.utils.get_total_norm(grads))


def record_episode(log: dict[str, list[float]], rewards: list[float], infos: list[dict[str, Any]], norm: float,
                   diagnostics: dict[str, float]) -> None:
    """Append one episode to ``train``'s ``log``: its return, length and gradient norm, the requested and applied
    forces of the continuous env (its ``info``), and the policy's ``diagnostics``."""
    log["returns"].append(float(np.sum(rewards)))
    log["lengths"].append(len(rewards))
    log["grad_norms"].append(norm)
    forced = [info for info in infos if "force" in info]
    if forced:
        req = np.abs([info["requested_force"] for info in forced])
        app = np.abs([info["force"] for info in forced])
        log["mean_abs_requested_force"].append(float(np.mean(req)))
        log["mean_abs_applied_force"].append(float(np.mean(app)))
        log["clip_fraction"].append(float(np.mean(req != app)))
    for key, val in diagnostics.items():
        log.setdefault(key, []).append(val)


class Stopwatch:
    """Training seconds: a clock that runs from its creation and stops while ``paused()`` (an ``on_update`` hook's
    evaluation is no training)."""

    def __init__(self) -> None:
        self._t0, self._paused = time.perf_counter(), 0.0

    @contextmanager
    def paused(self) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self._paused += time.perf_counter() - t0

    def seconds(self) -> float:
        return time.perf_counter() - self._t0 - self._paused


def train(config: ReinforceConfig, seed: int = 0, progress: bool = False,
          on_update: Callable[[int, Policy], None] | None = None) -> TrainResult:
    """Train REINFORCE with ``config`` from ``seed``; a ``helpers.results.TrainResult``.

    The loop is the module docstring's box, notebook 02's exercise line for
    line. Per training episode: ``returns`` (undiscounted, the course's
    'reward') and ``lengths``; in ``extras``, ``grad_norms`` (L2 norm of the
    policy gradient before the step), ``mean_abs_requested_force`` /
    ``mean_abs_applied_force`` and ``clip_fraction`` (continuous env only, else
    empty), and whatever the policy's ``diagnostics(obs, z)`` reports (e.g.
    ``entropy``). After training: ``test_returns`` (``test_episodes``
    deterministic episodes) and ``stochastic_test_returns`` (the same starts,
    actions sampled), ``steps``, ``seconds`` (training); no ``evaluations``.
    Same seed, same machine: the same numbers. ``seed`` (0-99) seeds torch,
    numpy and the action space; the env's seeds come from ``helpers.seeds``
    (training: the seed itself; test: ``helpers.seeds.test(seed, i)``).
    With ``config.total_steps`` set, the loop ends after the
    episode during which the env-step count reaches it (``steps`` is then
    ``total_steps`` plus the rest of that episode).

    ``on_update(steps, policy)``, if given, is called after every update with
    the env steps taken so far and the updated policy (e.g. to evaluate it
    during training); the clock is paused meanwhile (its time is not in
    ``seconds``), and it must not draw from the training's random streams.
    """
    torch.set_num_threads(1)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    env = make_env(config.env_id, config.env_kwargs, config.wrappers)
    env.action_space.seed(seed)
    n_obs = int(np.prod(env.observation_space.shape or ()))
    policy = make_policy(config.policy, n_obs=n_obs, **config.policy_kwargs)
    # foreach=True: torch's multi-tensor Adam (its default on a GPU), the same update in fewer calls on a CPU
    opt = torch.optim.Adam(policy.parameters(), lr=config.lr, foreach=True)
    value: ValueBaseline | None = None
    value_opt: torch.optim.Optimizer | None = None
    if config.baseline == "value":
        value = ValueBaseline(n_obs)
        value_opt = torch.optim.Adam(value.parameters(), lr=config.value_lr, foreach=True)

    log: dict[str, list[float]] = {key: [] for key in RECORDS}
    clock, steps = Stopwatch(), 0
    for episode in tqdm(range(config.episodes), disable=not progress, desc=f"REINFORCE {config.baseline}"):
        obs, _ = env.reset(seed=seeds.training(seed)) if episode == 0 else env.reset()
        states, zs, rewards, infos = collect_episode(env, policy, obs, rng)  # one episode with the current policy
        G = discounted_returns(rewards, config.gamma)  # eq. (1), the returns-to-go G_t, (T,)
        states_t = torch.as_tensor(np.asarray(states), dtype=torch.float32)  # (T, n)
        zs_t = torch.as_tensor(np.asarray(zs), dtype=torch.float32)  # (T, d)
        values = None
        if value is not None and value_opt is not None:  # (d): one step of the critic; V_w(S_t) from before it
            values = value_step(value, value_opt, states_t, G)  # (T,)
        loss = reinforce_loss(policy.log_prob(states_t, zs_t), G, config.baseline, config.baseline_value,
                              values)  # eq. (2)
        diagnostics = policy.diagnostics(states_t, zs_t)  # of the policy that acted, before its step
        opt.zero_grad()
        loss.backward()
        norm = grad_norm(policy)  # of the gradient of eq. (2), before the step
        opt.step()  # eq. (3), with Adam
        policy.sync()  # the numpy copy the policy acts with
        record_episode(log, rewards, infos, norm, diagnostics)

        steps += len(rewards)
        if on_update is not None:
            with clock.paused():
                on_update(steps, policy)
        if config.finished(episode + 1, steps):
            break  # the last episode, or the env-step budget reached at the end of this one
    train_seconds = clock.seconds()
    env.close()

    make = partial(make_env, config.env_id, config.env_kwargs, config.wrappers)
    test = sampled = np.array([])
    if config.test_episodes:  # the course's deterministic test, then the policy that acted in training
        test = course_test(make, policy, config.test_episodes, seed)
        sampled = course_test(make, policy, config.test_episodes, seed, deterministic=False)
    extras = {k: v for k, v in log.items() if k not in ("returns", "lengths")}
    return TrainResult(steps=int(np.sum(log["lengths"])), seconds=train_seconds, returns=log["returns"],
                       lengths=[int(n) for n in log["lengths"]], test_returns=test.tolist(),
                       stochastic_test_returns=sampled.tolist(), extras=extras)
