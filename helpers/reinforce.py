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

The episode is collected with the policy's numpy copy (no autograd graph per
step) and the log-probabilities of all T steps are computed in one batch:
``obs (T, n)``, ``z (T, d)``, ``log_prob (T,)``, ``w (T,)``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch
from tqdm.auto import tqdm

from helpers.evaluation import evaluate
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
    """Training episodes, one update each."""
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
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {self.gamma}")
        if not self.lr > 0:
            raise ValueError(f"lr must be positive, got {self.lr}")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["wrappers"] = [list(w) if not isinstance(w, str) else w for w in self.wrappers]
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
    The reference of notebook 02's exercise; ``train`` computes the same.
    """
    def plain(x: torch.Tensor | np.ndarray) -> np.ndarray:
        return np.asarray(x.detach().cpu().numpy() if isinstance(x, torch.Tensor) else x, dtype=np.float64)

    G = plain(returns)
    if log_probs.shape != G.shape:
        raise ValueError(f"log_probs {tuple(log_probs.shape)} and returns {G.shape} must both have shape (T,)")
    w = episode_weights(G, baseline, b, None if values is None else plain(values))
    return -(log_probs * torch.as_tensor(w, dtype=log_probs.dtype)).mean()


def test_policy(policy: Policy, env_id: str, env_kwargs: dict, wrappers: tuple, episodes: int, seed: int) -> np.ndarray:
    """Returns of ``episodes`` deterministic episodes (action = the policy's mean), the course's test.

    ``helpers.evaluation.evaluate`` on a fresh env: episode i from ``reset(seed=seed + i)``.
    """
    env = make_env(env_id, env_kwargs, wrappers)
    out = evaluate(env, policy, episodes, seed)
    env.close()
    return out


def train(config: ReinforceConfig, seed: int = 0, progress: bool = False,
          on_episode: Callable[[int, dict[str, float]], None] | None = None,
          on_update: Callable[[int, Policy], None] | None = None) -> TrainResult:
    """Train REINFORCE with ``config`` from ``seed``; a ``helpers.results.TrainResult``.

    Per training episode: ``returns`` (undiscounted, the course's 'reward') and
    ``lengths``; in ``extras``, ``grad_norms`` (L2 norm of the policy gradient
    before the step), ``mean_abs_requested_force`` / ``mean_abs_applied_force``
    and ``clip_fraction`` (continuous env only, else empty), and whatever the
    policy's optional ``diagnostics(obs, z) -> dict`` reports (e.g.
    ``entropy``). A policy with ``importance_weights(obs, z) -> (T,)``
    (off-policy behaviour) has them multiplied into w_t. After training:
    ``test_returns`` (``test_episodes`` deterministic episodes), ``steps``,
    ``seconds`` (training); no ``evaluations``. Same seed, same machine: the
    same numbers.

    ``on_update(steps, policy)``, if given, is called after every update with
    the env steps taken so far and the updated policy (e.g. to evaluate it
    during training); the time spent in it is left out of ``seconds``
    and it must not draw from the training's random streams.
    """
    torch.set_num_threads(1)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    env = make_env(config.env_id, config.env_kwargs, config.wrappers)
    env.action_space.seed(seed)
    n_obs = int(np.prod(env.observation_space.shape))
    policy = make_policy(config.policy, n_obs=n_obs, **config.policy_kwargs)
    opt = torch.optim.Adam(policy.parameters(), lr=config.lr)
    value = value_opt = None
    if config.baseline == "value":
        value = ValueBaseline(n_obs)
        value_opt = torch.optim.Adam(value.parameters(), lr=config.value_lr)

    log: dict[str, list[float]] = {k: [] for k in (
        "returns", "lengths", "grad_norms", "mean_abs_requested_force", "mean_abs_applied_force", "clip_fraction")}
    t0 = time.perf_counter()
    hook_seconds, steps = 0.0, 0
    obs, _ = env.reset(seed=seed)
    for episode in tqdm(range(config.episodes), disable=not progress, desc=f"REINFORCE {config.baseline}"):
        if episode > 0:
            obs, _ = env.reset()
        # --- collect one episode with the numpy copy of the policy (no graph)
        states, samples, rewards, requested, applied = [], [], [], [], []
        done = False
        while not done:
            z, action = policy.sample(obs, rng)
            states.append(obs)
            samples.append(z)
            obs, r, terminated, truncated, info = env.step(action)
            rewards.append(r)
            if "force" in info:
                requested.append(info["requested_force"])
                applied.append(info["force"])
            done = terminated or truncated

        # --- returns-to-go and weights, shapes (T,)
        G = discounted_returns(rewards, config.gamma)
        obs_t = torch.as_tensor(np.asarray(states), dtype=torch.float32)  # (T, n)
        z_t = torch.as_tensor(np.asarray(samples), dtype=torch.float32)  # (T, d)
        values = None
        if value is not None:
            v = value(obs_t)  # (T,)
            value_loss = ((torch.as_tensor(G, dtype=torch.float32) - v) ** 2).mean()
            value_opt.zero_grad()
            value_loss.backward()
            value_opt.step()
            values = v.detach().numpy().astype(np.float64)
        w = torch.as_tensor(episode_weights(G, config.baseline, config.baseline_value, values), dtype=torch.float32)
        if hasattr(policy, "importance_weights"):  # off-policy behaviour (e.g. epsilon-greedy): w_t <- rho_t w_t
            w = w * policy.importance_weights(obs_t, z_t)

        if hasattr(policy, "diagnostics"):  # optional records of the policy that acted (e.g. its entropy)
            for key, val in policy.diagnostics(obs_t, z_t).items():
                log.setdefault(key, []).append(val)

        # --- one policy-gradient step on loss = -mean_t w_t log pi(A_t|S_t)
        loss = -(policy.log_prob(obs_t, z_t) * w).mean()
        opt.zero_grad()
        loss.backward()
        grad_norm = torch.sqrt(sum((p.grad**2).sum() for p in policy.parameters() if p.grad is not None))
        opt.step()
        policy.sync()

        ret = float(np.sum(rewards))
        log["returns"].append(ret)
        log["lengths"].append(len(rewards))
        log["grad_norms"].append(float(grad_norm))
        if applied:
            req = np.abs(requested)
            app = np.abs(applied)
            log["mean_abs_requested_force"].append(float(req.mean()))
            log["mean_abs_applied_force"].append(float(app.mean()))
            log["clip_fraction"].append(float(np.mean(req != app)))
        if on_episode is not None:
            on_episode(episode, {"return": ret, "length": len(rewards), "grad_norm": float(grad_norm)})
        steps += len(rewards)
        if on_update is not None:
            h0 = time.perf_counter()
            on_update(steps, policy)
            hook_seconds += time.perf_counter() - h0
    train_seconds = time.perf_counter() - t0 - hook_seconds
    env.close()

    test = test_policy(policy, config.env_id, config.env_kwargs, config.wrappers, config.test_episodes,
                       seed=10_000 + 1000 * seed) if config.test_episodes else np.array([])
    extras = {k: v for k, v in log.items() if k not in ("returns", "lengths")}
    return TrainResult(steps=int(np.sum(log["lengths"])), seconds=train_seconds, returns=log["returns"],
                       lengths=log["lengths"], test_returns=test.tolist(), extras=extras)
