"""Gymnasium wrappers a config can name (plain data), e.g. ``("action_penalty", {"coef": 0.01})``."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym

from helpers.bounds import ActionPenalty, ForceCurriculum, RequestLog

WRAPPERS: dict[str, Callable[..., gym.Wrapper]] = {
    "action_penalty": ActionPenalty,
    "force_curriculum": ForceCurriculum,
    "request_log": RequestLog,
}
"""Wrapper classes by name: the names a config's ``wrappers`` may use."""


def make_env(env_id: str, env_kwargs: dict[str, Any] | None = None, wrappers: Sequence[Any] = ()) -> gym.Env:
    """``gymnasium.make(env_id, **env_kwargs)`` wrapped by each ``(name, kwargs)`` in turn.

    ``ContinuousCartPole-v0`` is known to Gymnasium here: importing this module imports ``helpers``, which registers it.
    """
    env = gym.make(env_id, **(env_kwargs or {}))
    for item in wrappers:
        name, kwargs = item if not isinstance(item, str) else (item, {})
        if name not in WRAPPERS:
            raise ValueError(f"unknown wrapper {name!r}; known: {sorted(WRAPPERS)}")
        env = WRAPPERS[name](env, **kwargs)
    return env
