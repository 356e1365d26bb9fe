"""Soft limits on the force: a penalty in the reward, and a curriculum on the bound.

Both are Gymnasium wrappers around ``ContinuousCartPole-v0`` (which reports
``info["force"]``, the force applied, and ``info["requested_force"]``), and
``helpers.wrappers.WRAPPERS`` lists both, so that a config can name them::

    ("action_penalty", {"coef": 0.01})                   r' = r - c F^2            (eq. 3.3)
    ("action_penalty", {"coef": 0.05, "kind": "power"})  r' = r - c |F x_dot|      (eq. 3.4)
    ("force_curriculum", {"start": 1.0, "end": 10.0, "episodes": 500})
    ("request_log", {"sink": peaks})                     the largest request of each episode, into peaks

The penalty uses the APPLIED force: a request beyond the bound costs the
actuator nothing more than the bound. ``x_dot`` in eq. 3.4 is the cart's
velocity at the start of the step, the one explicit Euler moves the cart with,
so ``|F x_dot| tau`` is exactly the mechanical work of the step (joules).

The curriculum clips the force to a bound that widens linearly with the
episode index, ``B_k = start + (end - start) min(k / episodes, 1)``; it counts
``reset()`` calls, so it needs no help from the trainer.
"""

from __future__ import annotations

import math
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from helpers import seeds
from helpers.evaluation import run_episode

PENALTY_KINDS = ("force2", "abs_force", "power")


def penalised_reward(reward: float, info: dict[str, Any], coef: float) -> float:
    """r - c F^2 with F = ``info["force"]``, the applied force (eq. 3.3); the reference of notebook 03."""
    return float(reward) - coef * float(info["force"]) ** 2


def step_penalty(info: dict[str, Any], x_dot: float, coef: float, kind: str = "force2") -> float:
    """The penalty subtracted from the reward: c F^2, c |F| or c |F x_dot| (eqs. 3.3-3.4)."""
    force = float(info["force"])
    if kind == "force2":
        return coef * force**2
    if kind == "abs_force":
        return coef * abs(force)
    if kind == "power":
        return coef * abs(force * x_dot)
    raise ValueError(f"kind must be one of {PENALTY_KINDS}, got {kind!r}")


class ActionPenalty(gym.Wrapper):
    """Subtracts a force or power penalty from every reward (eqs. 3.3-3.4).

    ``info`` gains ``penalty`` (what was subtracted) and ``unpenalised_reward``.

    Args:
        coef: c >= 0, in reward per N^2 (force2), per N (abs_force) or per W (power).
        kind: ``"force2"``, ``"abs_force"`` or ``"power"``.
    """

    def __init__(self, env: gym.Env, coef: float = 0.01, kind: str = "force2") -> None:
        super().__init__(env)
        if not (math.isfinite(coef) and coef >= 0):
            raise ValueError(f"coef must be a finite number >= 0, got {coef!r}")
        if kind not in PENALTY_KINDS:
            raise ValueError(f"kind must be one of {PENALTY_KINDS}, got {kind!r}")
        self.coef = float(coef)
        self.kind = kind
        self._x_dot = 0.0

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._x_dot = float(obs[1])
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if "force" not in info:
            raise ValueError("ActionPenalty needs an env that reports info['force'] (ContinuousCartPole-v0)")
        penalty = step_penalty(info, self._x_dot, self.coef, self.kind)
        self._x_dot = float(obs[1])
        info = {**info, "penalty": penalty, "unpenalised_reward": float(reward)}
        return obs, float(reward) - penalty, terminated, truncated, info


def curriculum_bound(episode: int, start: float, end: float, episodes: int) -> float:
    """B_k = start + (end - start) min(k / episodes, 1): the force bound of episode k (0-based)."""
    if episode < 0:
        raise ValueError(f"episode must be >= 0, got {episode}")
    frac = min(episode / episodes, 1.0)
    return start + (end - start) * frac


class ForceCurriculum(gym.Wrapper):
    """Clips the force to a bound that widens from ``start`` to ``end`` newtons over ``episodes`` resets.

    The episode index is the number of ``reset()`` calls so far minus one. The
    wrapped env should allow at least ``end`` (e.g. ``force_bound=10.0``).
    ``info["requested_force"]`` is the policy's request, ``info["force"]`` what
    was applied, ``info["bound"]`` this episode's bound and ``info["episode"]`` k.
    """

    def __init__(self, env: gym.Env, start: float = 1.0, end: float = 10.0, episodes: int = 500) -> None:
        super().__init__(env)
        if not (math.isfinite(start) and math.isfinite(end) and 0 < start and 0 < end):
            raise ValueError(f"start and end must be positive finite forces in newtons, got {start!r}, {end!r}")
        if not (isinstance(episodes, int) and episodes >= 1):
            raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
        self.start, self.end, self.episodes = float(start), float(end), episodes
        self.resets = 0

    @property
    def episode(self) -> int:
        return max(self.resets - 1, 0)

    @property
    def bound(self) -> float:
        return curriculum_bound(self.episode, self.start, self.end, self.episodes)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self.resets += 1
        obs, info = self.env.reset(**kwargs)
        return obs, {**info, "bound": self.bound, "episode": self.episode}

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if self.resets == 0:
            raise RuntimeError("call reset() before step()")
        arr = np.asarray(action, dtype=np.float64)
        if arr.size != 1 or not np.all(np.isfinite(arr)):
            return self.env.step(action)  # let the env raise its own clear error
        requested = float(arr.reshape(()))
        b = self.bound
        obs, reward, terminated, truncated, info = self.env.step(np.clip(arr, -b, b))
        info = {**info, "requested_force": requested, "clipped": info["force"] != requested,
                "bound": b, "episode": self.episode}
        return obs, reward, terminated, truncated, info


class RequestLog(gym.Wrapper):
    """Keeps the largest requested |F| of every episode: ``peaks[k]`` is episode k's (N), one entry per ``reset()``.

    Put it outermost (last in a config's ``wrappers``), so that it sees the request before any other wrapper clips
    it; it reads ``info["requested_force"]`` where the env reports it, else the action itself. ``sink``, a list,
    receives the peaks (so that a trainer that builds and closes its own env can still hand them back); by
    default the wrapper keeps a list of its own. Nothing of the episode changes.
    """

    def __init__(self, env: gym.Env, sink: list[float] | None = None) -> None:
        super().__init__(env)
        if sink is not None and not isinstance(sink, list):
            raise TypeError(f"sink must be a list (the peaks are appended to it), got {type(sink).__name__}")
        self.peaks: list[float] = [] if sink is None else sink

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.peaks.append(0.0)
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if not self.peaks:
            raise RuntimeError("call reset() before step()")
        obs, reward, terminated, truncated, info = self.env.step(action)
        requested = info["requested_force"] if "requested_force" in info else \
            np.asarray(action, dtype=np.float64).reshape(-1)[0]
        self.peaks[-1] = max(self.peaks[-1], abs(float(requested)))
        return obs, reward, terminated, truncated, info


# ---------------------------------------------------------------- measuring
def episode_forces(
    policy: Any,
    env: gym.Env,
    seed: int,
    deterministic: bool = True,
    rng: np.random.Generator | None = None,
) -> dict[str, Any]:
    """One episode of ``policy`` in ``env``: what it asked for, what it got, and what that cost.

    Returns per step ``requested``, ``applied`` (N), ``x_dot`` (m/s, at the start of
    the step) and ``mean_action`` (the policy's deterministic action in the visited
    state), and per episode ``length``, ``mean_abs_force`` (mean |F|, N) and
    ``work`` = sum_t |F_t x_dot_t| tau (J), the mechanical work the actuator did.
    ``deterministic=False`` samples with ``rng`` instead (``policy.sample``).
    """
    if not deterministic and rng is None:
        raise ValueError("deterministic=False needs an rng")
    tau = float(getattr(env.unwrapped, "tau", 0.02))
    out: dict[str, list[float]] = {"requested": [], "applied": [], "x_dot": [], "mean_action": []}

    def act(obs: np.ndarray) -> Any:
        mean_action = policy.deterministic(obs)
        out["x_dot"].append(float(obs[1]))
        out["mean_action"].append(float(np.asarray(mean_action).reshape(-1)[0]))
        return mean_action if deterministic else policy.sample(obs, rng)[1]

    def record(_obs: np.ndarray, _action: Any, _reward: float, _next: np.ndarray, info: dict[str, Any]) -> None:
        out["requested"].append(float(info["requested_force"]))
        out["applied"].append(float(info["force"]))

    run_episode(env, act, seed, on_step=record)
    applied = np.asarray(out["applied"])
    return {
        **out,
        "length": len(applied),
        "mean_abs_force": float(np.mean(np.abs(applied))),
        "max_abs_force": float(np.max(np.abs(applied))),
        "work": float(np.sum(np.abs(applied * np.asarray(out["x_dot"]))) * tau),
    }


def evaluate_forces(policy: Any, env: gym.Env, episodes: int = 100, seed: int = 0) -> dict[str, list[float]]:
    """The course's test of run ``seed`` (``episodes`` deterministic episodes), with the force and work of each.

    Episode i from ``reset(seed=helpers.seeds.test(seed, i))``, as ``helpers.evaluation.evaluate``.

    Per episode: ``lengths`` (the unpenalised return: 1 per step), ``mean_abs_force`` and
    ``max_abs_force`` (N), ``work`` (J).
    """
    keys = ("length", "mean_abs_force", "max_abs_force", "work")
    out: dict[str, list[float]] = {k: [] for k in keys}
    for episode_seed in seeds.first("test", seed, episodes):
        ep = episode_forces(policy, env, seed=episode_seed)
        for k in keys:
            out[k].append(ep[k])
    return {"lengths": out["length"], "mean_abs_force": out["mean_abs_force"], "max_abs_force": out["max_abs_force"],
            "work": out["work"]}
