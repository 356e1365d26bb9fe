"""Running a policy: one episode, the course's deterministic test, and the evaluation during training.

A policy is any of

* a function from an observation to an action (``helpers.rollout.linear_controller``);
* a ``helpers.policies.Policy``: ``policy.deterministic(obs)`` (the Gaussian's mean,
  the argmax preference), or ``policy.sample(obs, rng)`` with ``deterministic=False``;
* an SB3 model: ``model.predict(obs, deterministic=True)``.

:func:`run_episode` runs one episode of any of them and returns its return and
length (the return summed step by step, in the order of the steps); its
``on_reset``/``on_step`` callbacks let a caller keep what it needs of each step
(``helpers.rollout.rollout`` keeps states and forces, ``helpers.bounds`` the
work). :func:`evaluate` is the course's test of a run, episode i from
``reset(seed=helpers.seeds.test(seed, i))`` (:func:`course_test`: on a fresh env, once training ends).
:class:`Evaluator` evaluates every ``every`` env steps during training, with a clock that stops meanwhile, and
writes the curve into a ``helpers.results.Evaluations``; its episodes come from :class:`EvalEpisodes`
(one env seeded once, whose random stream runs on, as SB3's ``EvalCallback``
does) or from any function of the policy that returns episode returns
(``helpers.sb3`` passes SB3's batched ``evaluate_policy``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np

from helpers import seeds
from helpers.results import Evaluations

SOLVED_RETURN = 475.0
"""The usual "solved" threshold for 500-step CartPole: mean deterministic return >= 475."""

Action = Any
StepFn = Callable[[np.ndarray, Action, float, np.ndarray, dict[str, Any]], None]
"""``on_step(obs, action, reward, next_obs, info)``, called after each step."""


def action_fn(policy: Any, deterministic: bool = True, rng: np.random.Generator | None = None
              ) -> Callable[[np.ndarray], Action]:
    """The function observation -> action of any kind of policy (module docstring).

    ``deterministic=False`` samples: ``policy.sample(obs, rng)`` for a helpers
    policy (``rng`` required), ``predict(obs, deterministic=False)`` for an SB3
    model; a plain function is used as it is either way.
    """
    if hasattr(policy, "deterministic") and hasattr(policy, "sample"):  # a helpers.policies.Policy
        if deterministic:
            return policy.deterministic
        if rng is None:
            raise ValueError("deterministic=False needs an rng to sample a helpers policy with")
        return lambda obs: policy.sample(obs, rng)[1]
    if hasattr(policy, "predict"):  # an SB3 model
        return lambda obs: policy.predict(obs, deterministic=deterministic)[0]
    if callable(policy):
        return policy
    raise TypeError(f"not a policy: {type(policy).__name__} (a function, a helpers Policy or an SB3 model)")


class EpisodeStats(NamedTuple):
    """What :func:`run_episode` returns."""

    ret: float
    """Undiscounted return, sum_t r_t, added up step by step."""
    length: int
    """Steps taken."""
    terminated: bool
    """The episode ended in a failure (the pole fell, the cart left the track)."""
    truncated: bool
    """The episode hit the time limit (neither flag: stopped by ``max_steps``)."""


def run_episode(
    env: gym.Env,
    policy: Any,
    seed: int | None = None,
    *,
    options: dict[str, Any] | None = None,
    deterministic: bool = True,
    rng: np.random.Generator | None = None,
    max_steps: int | None = None,
    on_reset: Callable[[np.ndarray, dict[str, Any]], None] | None = None,
    on_step: StepFn | None = None,
) -> EpisodeStats:
    """One episode of ``policy`` in ``env`` from ``env.reset(seed=seed, options=options)``.

    ``seed=None`` lets the env's random stream run on. ``on_reset(obs, info)`` is
    called after the reset, ``on_step(obs, action, reward, next_obs, info)`` after
    every step. ``max_steps`` stops the episode early.
    """
    act = action_fn(policy, deterministic, rng)
    obs, info = env.reset(seed=seed, options=options)
    if on_reset is not None:
        on_reset(obs, info)
    total, length = 0.0, 0
    terminated = truncated = False
    while not (terminated or truncated):
        if max_steps is not None and length >= max_steps:
            break
        action = act(obs)
        next_obs, r, terminated, truncated, info = env.step(action)
        total += float(r)
        length += 1
        if on_step is not None:
            on_step(obs, action, float(r), next_obs, info)
        obs = next_obs
    return EpisodeStats(total, length, bool(terminated), bool(truncated))


def evaluate(env: gym.Env, policy: Any, episodes: int, seed: int, deterministic: bool = True) -> np.ndarray:
    """The course's test of run ``seed``: returns of ``episodes`` deterministic episodes.

    Episode i from ``reset(seed=helpers.seeds.test(seed, i))``, the test stream of the run seed. With
    ``deterministic=False`` the policy samples its actions, as it did in training, from a generator of its own
    (``numpy.random.default_rng(helpers.seeds.test(seed))``), on the same starts: the stochastic test.
    """
    rng = None if deterministic else np.random.default_rng(seeds.test(seed))
    return np.array([run_episode(env, policy, seed=s, deterministic=deterministic, rng=rng).ret
                     for s in seeds.first("test", seed, episodes)], dtype=np.float64)


def course_test(make_env: Callable[[], gym.Env], policy: Any, episodes: int, seed: int,
                deterministic: bool = True) -> np.ndarray:
    """``evaluate`` on a fresh env from ``make_env()``, closed afterwards: what a trainer does once its training ends
    (the course's test of the final policy, ``episodes`` deterministic episodes of run ``seed``; with
    ``deterministic=False``, the stochastic test on the same starts)."""
    env = make_env()
    try:
        return evaluate(env, policy, episodes, seed, deterministic)
    finally:
        env.close()


class EvalEpisodes:
    """Deterministic evaluation episodes on one env, seeded at its first reset only (then its stream runs on).

    ``EvalEpisodes(env, episodes, seed)(policy)`` is an array of ``episodes`` returns; the trainers
    pass ``seed=helpers.seeds.evaluation(run_seed)``.
    """

    def __init__(self, env: gym.Env, episodes: int, seed: int) -> None:
        self.env, self.episodes, self.seed = env, episodes, seed
        self._seeded = False

    def __call__(self, policy: Any) -> np.ndarray:
        out = np.empty(self.episodes)
        for i in range(self.episodes):
            out[i] = run_episode(self.env, policy, seed=None if self._seeded else self.seed).ret
            self._seeded = True
        return out


class Evaluator:
    """Evaluate a policy every ``every`` env steps; a training clock that pauses meanwhile.

    ``episodes(policy)`` returns the evaluation episodes' returns (an
    :class:`EvalEpisodes`, or SB3's ``evaluate_policy``). The curve (steps,
    training seconds, mean and std of the returns, the first step and second at
    which the mean reached ``target``) is written into ``evaluations``.
    """

    def __init__(self, episodes: Callable[[Any], np.ndarray], every: int, target: float = SOLVED_RETURN) -> None:
        self.episodes, self.every, self.target = episodes, every, target
        self.evaluations = Evaluations()
        self._next = 0
        self._t0 = time.perf_counter()
        self._paused = 0.0

    def start(self) -> None:
        """Start the training clock."""
        self._t0, self._paused = time.perf_counter(), 0.0

    def seconds(self) -> float:
        """Training seconds so far (time spent evaluating left out)."""
        return time.perf_counter() - self._t0 - self._paused

    @property
    def paused(self) -> float:
        """Seconds spent evaluating so far."""
        return self._paused

    @property
    def solved(self) -> bool:
        return self.evaluations.solved_step is not None

    def __call__(self, steps: int, policy: Any, force: bool = False) -> bool:
        """Evaluate if ``steps`` reached the next evaluation point (or ``force``); True once solved."""
        if steps >= self._next or force:
            seconds = self.seconds()
            t0 = time.perf_counter()
            ret = np.asarray(self.episodes(policy), dtype=np.float64)
            self._paused += time.perf_counter() - t0
            ev = self.evaluations
            ev.steps.append(int(steps))
            ev.seconds.append(float(seconds))
            ev.mean.append(float(ret.mean()))
            ev.std.append(float(ret.std()))
            if ev.solved_step is None and ret.mean() >= self.target:
                ev.solved_step, ev.solved_seconds = int(steps), float(seconds)
            while self._next <= steps:
                self._next += self.every
        return self.solved

    def finish(self, steps: int, policy: Any) -> None:
        """Evaluate once more unless the curve already ends at ``steps``: the curve ends where training ended."""
        if not self.evaluations.steps or self.evaluations.steps[-1] != steps:
            self(steps, policy, force=True)
