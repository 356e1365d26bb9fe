"""Gymnasium wrappers a config can name (plain data), e.g. ``("force_penalty", {"coef": 0.01})``."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym

WRAPPERS: dict[str, Callable[..., gym.Wrapper]] = {}
"""Wrapper classes by name; modules that define wrappers add themselves here."""


def make_env(env_id: str, env_kwargs: dict[str, Any] | None = None, wrappers: Sequence[Any] = ()) -> gym.Env:
    """``gymnasium.make(env_id, **env_kwargs)`` wrapped by each ``(name, kwargs)`` in turn."""
    import helpers  # noqa: F401  (registers ContinuousCartPole-v0)
    import helpers.bounds  # noqa: F401  (registers its wrappers)

    env = gym.make(env_id, **(env_kwargs or {}))
    for item in wrappers:
        name, kwargs = item if not isinstance(item, str) else (item, {})
        if name not in WRAPPERS:
            raise ValueError(f"unknown wrapper {name!r}; known: {sorted(WRAPPERS)}")
        env = WRAPPERS[name](env, **kwargs)
    return env
