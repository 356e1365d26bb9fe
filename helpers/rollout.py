"""Run one episode of a policy and keep what happened, step by step."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

Policy = Callable[[np.ndarray], np.ndarray | float | int]


@dataclass
class Episode:
    """One episode. Shapes: ``states (T+1, 4)``, ``actions/forces/rewards (T,)``."""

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
        """The undiscounted return (the course's 'reward')."""
        return float(self.rewards.sum())


def rollout(
    env: gym.Env,
    policy: Policy,
    seed: int | None = None,
    max_steps: int | None = None,
    render: bool = False,
) -> Episode:
    """Run ``policy`` (observation -> action) for one episode of ``env``.

    ``forces`` is the force the env applied (``info["force"]``) where the env
    reports it, otherwise the action itself.
    """
    obs, _ = env.reset(seed=seed)
    states, actions, forces, rewards = [obs], [], [], []
    frames = [env.render()] if render else []
    terminated = truncated = False
    while not (terminated or truncated):
        if max_steps is not None and len(rewards) >= max_steps:
            break
        action = policy(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        a = float(np.asarray(action).reshape(-1)[0])
        states.append(obs)
        actions.append(a)
        forces.append(float(info.get("force", a)))
        rewards.append(float(reward))
        if render:
            frames.append(env.render())
    return Episode(
        states=np.asarray(states, dtype=np.float64),
        actions=np.asarray(actions, dtype=np.float64),
        forces=np.asarray(forces, dtype=np.float64),
        rewards=np.asarray(rewards, dtype=np.float64),
        terminated=bool(terminated),
        truncated=bool(truncated),
        frames=frames,
    )


def linear_controller(gains: tuple[float, float, float, float] = (1.0, 2.0, 30.0, 5.0)) -> Policy:
    """The hand-written controller F = k . s (push towards where the pole falls).

    ``gains`` are ``(k_x, k_xdot, k_theta, k_thetadot)``; the force is
    ``k_x x + k_xdot xdot + k_theta theta + k_thetadot thetadot`` in newtons.
    """
    k = np.asarray(gains, dtype=np.float64)

    def policy(obs: np.ndarray) -> np.ndarray:
        return np.array([float(k @ obs)], dtype=np.float32)

    return policy


def random_policy(env: gym.Env) -> Policy:
    """Uniform random actions from ``env.action_space`` (seed the space to repeat)."""
    return lambda obs: env.action_space.sample()
