"""Run one episode of a policy and keep what happened, step by step.

A policy here is any function from an observation ``s = [x, x_dot, theta,
theta_dot]`` to an action (one force in newtons, shape ``(1,)``); a helpers
policy or an SB3 model acts with its deterministic action
(``helpers.evaluation.run_episode`` runs the episode).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from helpers.evaluation import run_episode

Policy = Callable[[np.ndarray], np.ndarray | float | int]

#: The hand-written controller's default gains ``(k_x, k_xdot, k_theta, k_thetadot)``.
DEFAULT_GAINS: tuple[float, float, float, float] = (1.0, 2.0, 30.0, 5.0)


@dataclass
class Episode:
    """One episode.

    Shapes: ``states (T+1, 4)`` (the start state first), ``actions, forces,
    rewards (T,)``. ``actions`` are the forces the policy requested
    (``info["requested_force"]``), ``forces`` the ones the env applied
    (``info["force"]``, after the clip).
    """

    states: np.ndarray
    actions: np.ndarray
    forces: np.ndarray
    rewards: np.ndarray
    terminated: bool
    truncated: bool
    frames: list[np.ndarray] = field(default_factory=list)

    @property
    def length(self) -> int:
        return len(self.rewards)

    @property
    def ret(self) -> float:
        """The undiscounted return (the course's 'reward'): sum_t r_t."""
        return float(self.rewards.sum())

    @property
    def clipped(self) -> np.ndarray:
        """``(T,)`` booleans: True where the applied force differs from the requested one."""
        return self.actions != self.forces


def rollout(
    env: gym.Env,
    policy: Policy,
    seed: int | None = None,
    max_steps: int | None = None,
    render: bool = False,
    options: dict[str, Any] | None = None,
) -> Episode:
    """Run ``policy`` (observation -> action) for one episode of ``env``.

    ``options`` goes to ``env.reset`` (``{"state": [x, x_dot, theta, theta_dot]}``
    starts ContinuousCartPole-v0 from a chosen state). ``max_steps`` stops the
    episode early (neither terminated nor truncated then). ``actions`` and
    ``forces`` are ``info["requested_force"]`` and ``info["force"]`` where the env
    reports them, otherwise the action itself.
    """
    if max_steps is not None and max_steps < 1:
        raise ValueError(f"max_steps must be a positive number of steps or None, got {max_steps!r}")
    if render and getattr(env, "render_mode", None) != "rgb_array":
        raise ValueError(
            f"render=True needs an env made with render_mode='rgb_array', this one has "
            f"render_mode={getattr(env, 'render_mode', None)!r}"
        )
    states: list[np.ndarray] = []
    actions: list[float] = []
    forces: list[float] = []
    rewards: list[float] = []
    frames: list[np.ndarray] = []

    def start(obs: np.ndarray, _info: dict[str, Any]) -> None:
        states.append(obs)
        if render:
            frames.append(np.asarray(env.render()))

    def record(_obs: np.ndarray, action: Any, reward: float, next_obs: np.ndarray, info: dict[str, Any]) -> None:
        a = float(np.asarray(action).reshape(-1)[0])
        states.append(next_obs)
        actions.append(float(info.get("requested_force", a)))
        forces.append(float(info.get("force", a)))
        rewards.append(reward)
        if render:
            frames.append(np.asarray(env.render()))

    end = run_episode(env, policy, seed, options=options, max_steps=max_steps, on_reset=start, on_step=record)
    return Episode(
        states=np.asarray(states, dtype=np.float64),
        actions=np.asarray(actions, dtype=np.float64),
        forces=np.asarray(forces, dtype=np.float64),
        rewards=np.asarray(rewards, dtype=np.float64),
        terminated=end.terminated,
        truncated=end.truncated,
        frames=frames,
    )


def episode_returns(env: gym.Env, policy: Policy, seeds: Sequence[int]) -> np.ndarray:
    """The return of one episode per seed in ``seeds``, shape ``(len(seeds),)``."""
    if len(seeds) == 0:
        raise ValueError("seeds is empty: give at least one seed")
    return np.array([rollout(env, policy, seed=int(s)).ret for s in seeds], dtype=np.float64)


def linear_controller(gains: Sequence[float] = DEFAULT_GAINS) -> Policy:
    """The hand-written controller F = k . s (push towards where the pole falls).

    ``gains`` are ``(k_x, k_xdot, k_theta, k_thetadot)``; the requested force is
    ``k_x x + k_xdot x_dot + k_theta theta + k_thetadot theta_dot`` in newtons
    (the env then applies it clipped to its bound). A positive ``theta`` is the
    pole leaning towards +x, so ``k_theta > 0`` pushes the cart under the pole.
    """
    message = f"gains must be 4 finite numbers (k_x, k_xdot, k_theta, k_thetadot), got {gains!r}"
    try:
        k = np.asarray(gains, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(message) from None
    if k.shape != (4,) or not np.all(np.isfinite(k)):
        raise ValueError(message)

    def policy(obs: np.ndarray) -> np.ndarray:
        s = np.asarray(obs, dtype=np.float64)
        if s.shape != (4,):
            raise ValueError(f"the controller takes one observation of shape (4,), got shape {s.shape}")
        return np.array([float(k @ s)], dtype=np.float32)

    return policy


def random_policy(env: gym.Env, seed: int | None = None) -> Policy:
    """Uniform random actions from ``env.action_space`` (``seed`` seeds the space, to repeat).

    With an unbounded action space (``force_bound=None``) Gymnasium samples a
    standard normal force instead.
    """
    if seed is not None:
        env.action_space.seed(seed)
    return lambda obs: env.action_space.sample()

