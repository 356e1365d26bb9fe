"""Hidden cases of notebook 05 (actor-critic methods).

Every wrong answer gets a ``helpers.checks.Hint`` in three steps: the symptom
and the idea to revisit in words, then where in the answer the mistake is (with
the values the case computed), then the fix. Two exercises:

* ``td_advantage(rewards, values, next_values, terminated, truncated, gamma)``:
  the one-step TD advantage ``delta_t = r_t + gamma V(s_{t+1}) (1 - terminated_t) - V(s_t)``,
  which bootstraps at the time limit (``truncated``) and only stops at a fall
  (``terminated``). The reference is ``helpers.actor_critic.td_advantage``,
  the function the trainer uses. Slips recognised: bootstrapping through a
  fall, treating the time limit as a fall (``done = terminated or truncated``),
  letting ``truncated`` override a fall on the same step, the sign, a missing
  or misplaced gamma, the TD target instead of the advantage, ``values[t + 1]``
  instead of ``next_values[t]``, the fall zeroing ``r_t - V(s_t)`` too
  (``helpers.checks.diagnose``; a slip is named only if it also explains the
  answer on two probes).
* ``StopAtMeanReturn``: a Stable-Baselines3 callback (``BaseCallback``) whose
  ``_on_step`` records every finished training episode (``info["episode"]``
  from SB3's ``Monitor``: env steps done and return) and stops training
  (returns ``False``) once the mean return of the last ``window`` episodes
  reaches ``threshold``. The cases drive the student's class with a stand-in
  model (``num_timesteps``, ``get_env()``, SB3's own ``Logger`` so that
  ``self.logger.record(...)`` works, ``ep_info_buffer``) and scripted
  ``infos``, ``dones`` and ``rewards``, as SB3's collection loop does; the tests
  also check the reference against a real PPO run. Anything else a callback
  reads is named as the student wrote it (``self.model.foo``), never by the
  stand-in's class. Slips recognised: returning ``None`` (SB3 reads it as
  "stop"), True/False swapped, reading only ``infos[0]``, ``n_calls`` for env
  steps, lengths for returns, stopping in the middle of a step's episodes, the
  mean over all episodes or over ``window - 1`` or ``window + 1``, stopping
  before ``window`` episodes (a mean of fewer, or a sum divided by ``window``),
  waiting for ``window + 1``, ``>`` for ``>=``, testing before recording (one
  step late), emptying ``self.returns`` (or ``self.steps``) at every call.
  The stopping scripts reach the threshold exactly when the window
  first fills, and a slip is named only if it stops as the answer does on all
  of them.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator, Sequence
from functools import cache
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger

from helpers.actor_critic import td_advantage as reference_td_advantage
from helpers.checks import Case, Hint
from helpers.checks.diagnose import Form, diagnose, diagnose_behaviour

__all__ = [
    "CALLBACK_CASES",
    "TD_ADVANTAGE_CASES",
    "FakeModel",
    "ReferenceStopAtMeanReturn",
    "drive",
    "reference_td_advantage",
]


# =========================================================== exercise 1: td_advantage
def _slips(r: np.ndarray, v: np.ndarray, vn: np.ndarray, term: np.ndarray, trunc: np.ndarray,
           gamma: float) -> list[tuple[Hint, np.ndarray]]:
    """The usual wrong answers on these inputs, each with its hint in three steps (most specific first)."""
    t, tr = term.astype(float), trunc.astype(float)
    shifted = np.concatenate([v[1:], vn[-1:]])
    only_fall = "multiply gamma * next_values by 1.0 - terminated, and by nothing that involves truncated"
    return [
        (Hint("no bootstrap at the time limit: a time limit is not a fall, the state after it is as good as any "
              "balanced state, so its future still counts (section 1)",
              "the factor on the bootstrap is zero where truncated is True: you stop on terminated or truncated",
              only_fall + " (do not use done = terminated or truncated)"),
         r + gamma * vn * (1 - np.maximum(t, tr)) - v),
        (Hint("the target bootstraps through a fall: after a fall there is no next state and no future reward",
              "the bootstrap term on the steps where terminated is True: it should be zero there",
              "multiply gamma * next_values by 1.0 - terminated"),
         r + gamma * vn - v),
        (Hint("a fall on the last allowed step is taken for a time limit, but a step that is both a fall and the "
              "end of the time limit is still a fall: terminated alone decides",
              "the steps where terminated and truncated are both True keep their bootstrap in your answer",
              "let the fall alone decide: " + only_fall),
         r + gamma * vn * (1 - t * (1 - tr)) - v),
        (Hint("the sign is flipped: the advantage is the target minus the critic's value, positive when a step went "
              "better than expected",
              "the order of the subtraction: you return the value minus the target",
              "delta_t = (r_t + gamma V(s_{t+1}) (1 - terminated_t)) - V(s_t), target minus value"),
         -(r + gamma * vn * (1 - t) - v)),
        (Hint("gamma is missing: the future is not discounted, though the bootstrap is the discounted value of the "
              "next state",
              "the bootstrap term: gamma is missing in front of next_values",
              "the bootstrap is gamma * next_values * (1.0 - terminated), not next_values * (1.0 - terminated)"),
         r + vn * (1 - t) - v),
        (Hint("the discount shrinks this step's reward too, though only the future is discounted",
              "gamma multiplies the reward r_t as well: gamma * (r + ...)",
              "gamma multiplies only V(s_{t+1}), not the reward r_t: r + gamma * next_values * (1.0 - terminated) "
              "- values"),
         gamma * (r + vn * (1 - t)) - v),
        (Hint("that is the TD target, what the critic aims at, not the advantage: the advantage says how much better "
              "than expected the step went, so the critic's own value of the state is taken away",
              "the end of the expression: V(s_t), the values array, is not subtracted",
              "subtract values from the TD target r_t + gamma V(s_{t+1}) (1 - terminated_t)"),
         r + gamma * vn * (1 - t)),
        (Hint("the value of the next state comes from the wrong place: at the end of an episode the next entry of "
              "the batch belongs to a new episode (section 1 says which observation to use)",
              "you used values[t + 1] as V(s_{t+1})",
              "use next_values[t], the value of the observation step t returned"),
         r + gamma * shifted * (1 - t) - v),
        (Hint("a fall wipes out the whole advantage in your answer, though only the future is gone: the step's "
              "reward and the critic's value of the state still count",
              "on the steps where terminated is True your delta is 0; it should be r_t - V(s_t) there",
              "a fall zeroes only the bootstrap gamma V(s_{t+1}): multiply only that term by 1.0 - terminated"),
         (r + gamma * vn - v) * (1 - t)),
        (Hint("the two flags have swapped roles: your bootstrap stops at the time limit and goes on through falls, "
              "which is the other way round",
              "the factor on the bootstrap uses truncated where it should use terminated",
              only_fall),
         r + gamma * vn * (1 - tr) - v),
        (Hint("the bootstrap stops only where a fall and the time limit coincide, yet every fall ends the future",
              "the factor on the bootstrap uses terminated and truncated together (terminated * truncated)",
              "the bootstrap stops at every fall (terminated), not only where both flags are set: " + only_fall),
         r + gamma * vn * (1 - t * tr) - v),
        (Hint("the bootstrap is kept only at falls and dropped everywhere else, the opposite of what a fall means",
              "the bootstrap is multiplied by terminated",
              "multiply it by 1.0 - terminated (kept while the pole is up), not by terminated"),
         r + gamma * vn * t - v),
        (Hint("the critic's values of this state and of the next state have swapped places",
              "values and next_values are swapped",
              "delta_t = r_t + gamma next_values[t] (1 - terminated_t) - values[t]"),
         r + gamma * v * (1 - t) - vn),
    ]


TD_FORM = Form(
    "td_advantage", ("array", "tensor", "list"), result="the TD advantages, one per transition",
    why="the update multiplies them with the log-probabilities of the batch, one per transition",
    shape="one advantage per transition of the batch, no sum and no extra axis",
    args=("rewards", "values", "next_values", "terminated", "truncated", "gamma"),
    unchanged=("rewards", "values", "next_values", "terminated", "truncated"),
    formula="delta = rewards + gamma * next_values * (1.0 - terminated) - values, elementwise, as a float array")
"""What td_advantage must return (any container of one float per transition: the update makes a tensor of it),
and that it leaves the batch as it was."""


_Batch = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""One batch of transitions: rewards, values, next values, terminated, truncated, shape (N,) each."""


def _call_td(fn: Callable[..., Any], args: _Batch, gamma: float) -> tuple[Any, tuple[str, ...], Hint | None]:
    """``TD_FORM.call`` of ``fn`` (its answer and the inputs it changed), or a hint when the boolean flags were used
    as one value or in ``-``."""
    try:
        return (*TD_FORM.call(fn, *args, gamma), None)
    except TypeError as exc:
        if "boolean subtract" in str(exc):
            return None, (), Hint("the flags are yes-or-no values, and the arithmetic on them fails as written",
                                  f"1 - terminated on a boolean array raises TypeError ({exc})",
                                  "use 1.0 - terminated.astype(float) (or np.where(terminated, 0.0, ...))")
        raise
    except ValueError as exc:
        if "truth value of an array" in str(exc):
            return None, (), Hint("the flags hold one value per transition, but the answer treats them as one "
                                  "yes-or-no for the whole batch",
                                  "an if, not, and or or on the terminated or truncated array: they need one value",
                                  "work elementwise, e.g. 1.0 - terminated.astype(float) or np.where(terminated, ...)")
        raise


def _check_td(fn: Callable[..., Any], r: Sequence[float] | np.ndarray, v: Sequence[float] | np.ndarray,
              vn: Sequence[float] | np.ndarray, term: Sequence[bool] | np.ndarray, trunc: Sequence[bool] | np.ndarray,
              gamma: float, where: str) -> str | Hint | None:
    args: _Batch = (np.array(r, dtype=np.float64), np.array(v, dtype=np.float64), np.array(vn, dtype=np.float64),
                    np.array(term, dtype=bool), np.array(trunc, dtype=bool))
    got, changed, hint = _call_td(fn, args, gamma)
    return hint or diagnose(got, reference_td_advantage(*args, gamma), _td_slips(fn, args, gamma), f"delta {where}",
                            form=TD_FORM, changed=changed)


def _td_slips(fn: Callable[..., Any], args: _Batch, gamma: float) -> Iterator[tuple[Hint, np.ndarray]]:
    """The slips on ``args``, each only if it also gives ``fn``'s answers on the probes (run when first needed)."""
    outputs = [_td_output(fn, p) for p in _TD_PROBES]
    on_probes = [_slips(*p) for p in _TD_PROBES]
    for i, (hint, variant) in enumerate(_slips(*args, gamma)):
        if all(out is not None and np.allclose(out, slips[i][1], atol=1e-6, rtol=1e-5)
               for out, slips in zip(outputs, on_probes, strict=True)):
            yield hint, variant


_TD_PROBES: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]] = [
    # every combination of the two flags, and a step inside an episode; then one step of each kind
    (np.array([1.0, 0.5, 2.0, 1.5]), np.array([50.0, 60.0, 70.0, 80.0]), np.array([55.0, 65.0, 72.0, 85.0]),
     np.array([True, True, False, False]), np.array([False, True, False, True]), 0.95),
    (np.array([0.3, 1.0, -0.5]), np.array([4.0, -2.0, 7.0]), np.array([3.0, 6.0, -1.0]),
     np.array([False, True, False]), np.array([False, False, True]), 0.8),
]
"""Inputs on which a slip must also explain the answer before the hint names it (slips that agree on
one case's flags differ here)."""


def _td_output(fn: Callable[..., Any], probe: tuple[Any, ...]) -> np.ndarray | None:
    """``fn`` on a probe (copies of its inputs) as a float array, or None if it fails there."""
    try:
        got = fn(*(a.copy() for a in probe[:5]), probe[5])
        arr = np.asarray(got.detach().numpy() if hasattr(got, "detach") else got, dtype=np.float64)
    except Exception:  # noqa: BLE001 - an answer that fails on a probe matches no slip
        return None
    return arr if arr.shape == probe[0].shape else None


def case_no_flags(fn: Callable[..., Any]) -> str | Hint | None:
    """Inside one episode: delta_t = r_t + gamma V(s_{t+1}) - V(s_t)."""
    return _check_td(fn, [1.0, 1.0, 1.0, 1.0], [10.0, 12.0, 15.0, 9.0], [12.0, 15.0, 9.0, 11.0],
                     [False] * 4, [False] * 4, 0.9, "inside one episode (no flags set)")


def case_rewards_and_values_vary(fn: Callable[..., Any]) -> str | Hint | None:
    rng = np.random.default_rng(5)
    r, v, vn = rng.normal(size=6), rng.normal(size=6) * 3, rng.normal(size=6) * 3
    return _check_td(fn, r, v, vn, [False] * 6, [False] * 6, 0.97, "with varied rewards and values")


def case_fall(fn: Callable[..., Any]) -> str | Hint | None:
    """A fall at t = 2: no bootstrap there."""
    return _check_td(fn, [1.0, 1.0, 1.0, 1.0], [20.0, 18.0, 5.0, 30.0], [18.0, 5.0, 40.0, 31.0],
                     [False, False, True, False], [False] * 4, 0.99, "with a fall at t = 2")


def case_time_limit(fn: Callable[..., Any]) -> str | Hint | None:
    """The 500-step limit cuts the episode at t = 1: the target still bootstraps."""
    return _check_td(fn, [1.0, 1.0, 1.0], [99.0, 98.0, 97.0], [98.5, 99.5, 96.0],
                     [False, False, False], [False, True, False], 0.99, "with the time limit at t = 1")


def case_fall_on_last_step(fn: Callable[..., Any]) -> str | Hint | None:
    """A fall, both flags on one step (a fall on step 500) and a plain time limit in one batch."""
    return _check_td(fn, [1.0, 1.0, 1.0, 1.0], [50.0, 60.0, 70.0, 80.0], [55.0, 65.0, 75.0, 85.0],
                     [True, True, False, False], [False, True, False, True], 0.95,
                     "with a fall at t = 0, a fall on the last allowed step (t = 1) and a time limit at t = 3")


def case_gamma_one_and_zero(fn: Callable[..., Any]) -> str | Hint | None:
    for gamma in (1.0, 0.0):
        hint = _check_td(fn, [0.5, 2.0], [1.0, 3.0], [4.0, 6.0], [False, True], [False, False], gamma,
                         f"with gamma = {gamma:g}")
        if hint:
            return hint
    return None


def case_long_random_batch(fn: Callable[..., Any]) -> str | Hint | None:
    rng = np.random.default_rng(2024)
    n = 64
    term = rng.random(n) < 0.1
    trunc = rng.random(n) < 0.1
    return _check_td(fn, rng.normal(1.0, 0.2, n), rng.normal(50, 20, n), rng.normal(50, 20, n), term, trunc,
                     0.99, "on a random batch of 64 transitions")


TD_ADVANTAGE_CASES: list[Case] = [
    case_no_flags,
    case_rewards_and_values_vary,
    case_fall,
    case_time_limit,
    case_fall_on_last_step,
    case_gamma_one_and_zero,
    case_long_random_batch,
]


# ===================================================== exercise 2: an SB3 callback
class ReferenceStopAtMeanReturn(BaseCallback):
    """Record each finished training episode; stop once the mean return of the last ``window`` reaches ``threshold``.

    ``steps[i]`` is ``num_timesteps`` (env steps over all envs) when episode i
    ended, ``returns[i]`` its return ``info["episode"]["r"]`` (SB3's ``Monitor``).
    """

    def __init__(self, threshold: float, window: int = 10, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.threshold = threshold
        self.window = window
        self.steps: list[int] = []
        self.returns: list[float] = []

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:  # one dict per env
            if "episode" in info:
                self.steps.append(self.num_timesteps)
                self.returns.append(float(info["episode"]["r"]))
        recent = self.returns[-self.window:]
        return not (len(recent) == self.window and float(np.mean(recent)) >= self.threshold)


class _Unsimulated(AttributeError):
    """An attribute a callback read that the check does not simulate (``what``, in the student's words)."""

    def __init__(self, what: str) -> None:
        super().__init__(what)
        self.what = what


class _UnsimulatedKey(KeyError):
    """A key of ``self.locals`` that the check does not simulate."""

    def __init__(self, what: str) -> None:
        super().__init__(what)
        self.what = what


class _StandIn:
    """An attribute a stand-in lacks is reported as what the student's code read, never by the stand-in's name."""

    _label = "self.model"

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        raise _Unsimulated(f"{self._label}.{name}")


class FakeVecEnv(_StandIn):
    """The training env as a callback sees it: ``num_envs``."""

    _label = "self.training_env"

    def __init__(self, n_envs: int) -> None:
        self.num_envs = n_envs


class FakeModel(_StandIn):
    """What a callback may read from an SB3 model: ``num_timesteps``, ``get_env()``, ``logger``, ``ep_info_buffer``.

    ``logger`` is SB3's own ``Logger`` writing nowhere, so ``self.logger.record(...)`` works as in training.
    """

    def __init__(self, n_envs: int) -> None:
        self.num_timesteps = 0
        self.n_envs = n_envs
        self.logger = Logger(folder=None, output_formats=[])
        self.ep_info_buffer: deque[dict[str, float]] = deque(maxlen=100)
        self.ep_success_buffer: deque[bool] = deque(maxlen=100)
        self._env = FakeVecEnv(n_envs)

    def get_env(self) -> FakeVecEnv:
        return self._env


class _Locals(dict):
    """``self.locals``: the keys SB3's collection loop has that a callback reads; others are reported."""

    def __missing__(self, key: object) -> Any:
        raise _UnsimulatedKey(f"self.locals[{key!r}]")


Script = list[list[float | None]]
"""Per call of ``on_step``, per env: the episode's return if that env's episode ended on this step, else None."""


def drive(cls: Callable[..., Any], script: Script, threshold: float, window: int) -> dict[str, Any]:
    """Run a callback class through ``script`` as SB3's collection loop would; stop when it says so.

    Each step gives every env a reward (1 per step, the last step of an episode whatever makes the
    episode's rewards sum to its return), ``dones`` and ``infos`` (with Monitor's ``info["episode"]``
    on the step that ended an episode); ``ep_info_buffer`` is updated after ``on_step``, as in SB3.
    Returns ``{"steps", "returns", "flags", "containers"}``: what the callback recorded, what each
    ``on_step`` returned (the loop stops at the first falsy value) and the types of ``steps``, ``returns``.
    """
    n_envs = len(script[0])
    cb = cls(threshold=threshold, window=window)
    model = FakeModel(n_envs)
    cb.init_callback(model)
    local_vars = _Locals(infos=[{} for _ in range(n_envs)], dones=np.zeros(n_envs, dtype=bool),
                         rewards=np.zeros(n_envs, dtype=np.float32), new_obs=np.zeros((n_envs, 4), dtype=np.float32))
    cb.on_training_start(local_vars, {})
    flags: list[Any] = []
    length, total = [0] * n_envs, [0.0] * n_envs
    for call in script:
        model.num_timesteps += n_envs
        infos: list[dict[str, Any]] = []
        dones, rewards = np.zeros(n_envs, dtype=bool), np.ones(n_envs, dtype=np.float32)
        for e, ended in enumerate(call):
            length[e] += 1
            if ended is None:
                infos.append({})
                total[e] += 1.0
                continue
            rewards[e] = ended - total[e]
            infos.append({"episode": {"r": ended, "l": length[e], "t": 0.0},
                          "terminal_observation": np.zeros(4, dtype=np.float32), "TimeLimit.truncated": False})
            dones[e] = True
            length[e], total[e] = 0, 0.0
        cb.update_locals({"infos": infos, "dones": dones, "rewards": rewards,
                          "new_obs": np.zeros((n_envs, 4), dtype=np.float32)})
        flag = cb.on_step()
        flags.append(flag)
        if not flag:
            break
        model.ep_info_buffer.extend(info["episode"] for info in infos if "episode" in info)
    return {"steps": list(getattr(cb, "steps", [])), "returns": list(getattr(cb, "returns", [])), "flags": flags,
            "containers": (type(getattr(cb, "steps", None)), type(getattr(cb, "returns", None)))}


def _script(n_envs: int, calls: int, ends: dict[tuple[int, int], float]) -> Script:
    """``ends[(call, env)] = return``; every other entry None."""
    return [[ends.get((c, e)) for e in range(n_envs)] for c in range(calls)]


def _unsimulated_hint(what: str) -> Hint:
    return Hint("the callback reads something of the training loop that this exercise does not need",
                f"your callback reads {what}, which this check does not simulate",
                "the exercise needs only self.locals['infos'] (info['episode']['r'] of each finished episode) and "
                "self.num_timesteps")


def _flags(cls: Callable[..., Any], script: Script, threshold: float, window: int) -> list[bool] | None:
    """What ``cls``'s ``on_step`` returned on ``script``, or None if it failed there."""
    try:
        return [bool(x) for x in drive(cls, script, threshold, window)["flags"]]
    except Exception:  # noqa: BLE001 - a callback that fails elsewhere matches no slip
        return None


def _check_callback(cls: Callable[..., Any], script: Script, threshold: float, window: int,
                    where: str) -> Hint | None:
    """None if ``cls`` records and stops as the reference does on ``script``; else the most specific hint."""
    if not (isinstance(cls, type) and issubclass(cls, BaseCallback)):
        return Hint("StopAtMeanReturn is not a callback class that SB3 can call during training",
                    "the name StopAtMeanReturn is bound to something that is not a class derived from BaseCallback",
                    "keep the cell's class StopAtMeanReturn(BaseCallback) and write only the body of _on_step")
    try:
        got = drive(cls, script, threshold, window)
    except (_Unsimulated, _UnsimulatedKey) as exc:
        return _unsimulated_hint(exc.what)
    want = drive(ReferenceStopAtMeanReturn, script, threshold, window)
    return (_protocol_hint(got, want, script) or _recorded_hint(got, want, script, where)
            or _stopping_hint(cls, got, want, script, threshold, window, where))


_FLAG_FIX = ("return True to go on, False to stop: after recording this step's episodes, "
             "return not (len(self.returns) >= self.window and np.mean(self.returns[-self.window:]) >= self.threshold)")


def _protocol_hint(got: dict[str, Any], want: dict[str, Any], script: Script) -> Hint | None:
    """The hint if ``_on_step``'s flags or the recorded containers are not what SB3 and the notebook need."""
    if any(f is None for f in got["flags"]):
        return Hint("the callback gives SB3 no answer to whether training goes on, and SB3 reads no answer as stop",
                    "_on_step returned None (a missing return, or a return on one path only); SB3 tests "
                    "`if not callback.on_step()`", _FLAG_FIX)
    if len(got["flags"]) == 1 and len(want["flags"]) > 1 and not any(e is not None for e in script[0]):
        return Hint("training stopped at the first step, before any episode ended: the callback's answer means the "
                    "opposite of what SB3 reads", "_on_step's return value: True and False are swapped", _FLAG_FIX)
    for container, name in zip(got["containers"], ("steps", "returns"), strict=True):
        if container is type(None):
            return Hint("the callback loses the record of the episodes that the notebook plots",
                        f"self.{name} is missing (deleted or set to None)",
                        f"keep the list __init__ creates and append to it: self.{name}.append(...)")
        if not issubclass(container, list | np.ndarray):
            return Hint("the record of the episodes is kept in a container the notebook cannot slice and plot",
                        f"self.{name} is a {container.__name__}",
                        f"keep it a list (append to it); the notebook slices it, self.{name}[-10:], and plots it")
    return None


def _reset_each_call(got: dict[str, Any], script: Script, calls: int) -> bool:
    """True if a record holds only the episodes of the last call run (the list emptied at every call)."""
    last = [e for e in script[calls - 1] if e is not None]
    total = sum(e is not None for c in script[:calls] for e in c)
    now = calls * len(script[0])  # num_timesteps at the last call
    return total > len(last) and (got["returns"] == last or got["steps"] == [now] * len(last))


def _recorded_hint(got: dict[str, Any], want: dict[str, Any], script: Script, where: str) -> Hint | None:
    """The hint if what was recorded differs from the reference's, up to where both were still running."""
    calls = min(len(got["flags"]), len(want["flags"]))
    n = sum(e is not None for c in script[:calls] for e in c)
    if _reset_each_call(got, script, calls):
        return Hint("the callback forgets the episodes of earlier steps: its record starts afresh at every call, so "
                    "the mean over the last episodes never sees them",
                    f"self.returns (or self.steps) is emptied inside _on_step: {where} it ends with "
                    f"{got['returns'][:8]}, expected {want['returns'][:8]}",
                    "create the lists once, in __init__ (as the cell does), and only append to them in _on_step")
    if len(got["returns"]) != len(got["steps"]):
        return Hint("the two records, env steps and returns, no longer pair up episode by episode",
                    f"self.steps has {len(got['steps'])} entries and self.returns {len(got['returns'])}",
                    "append to both in the same place, once per finished episode")
    if got["returns"][:n] != want["returns"][:n]:
        return _returns_hint(got, want, script[:calls], n, where)
    if got["steps"][:n] != want["steps"][:n]:
        ended_calls = [i + 1 for i, c in enumerate(script[:calls]) for e in c if e is not None]
        if got["steps"][:n] == ended_calls:
            return Hint("the env steps recorded count calls of the callback, not env steps: with several envs each "
                        "call is several env steps", "self.steps holds n_calls (calls of on_step)",
                        "record self.num_timesteps (env steps over all envs)")
        return Hint("the env steps recorded for the episodes are not the training loop's count of env steps",
                    f"self.steps {where} is {got['steps'][:8]}, expected {want['steps'][:8]}",
                    "append self.num_timesteps when an episode ends")
    return None


def _returns_hint(got: dict[str, Any], want: dict[str, Any], script: Script, n: int, where: str) -> Hint:
    """Why the first ``n`` returns recorded on ``script`` (the calls both ran) are not the reference's."""
    mine = got["returns"]
    if len(mine) < n and mine == want["returns"][: len(mine)] and len(got["flags"]) == len(want["flags"]):
        return Hint("when several episodes end on one step, the callback stops before it has recorded all of them",
                    "the stopping test sits inside the loop over the infos",
                    "record every episode that ended on this step before you stop: with several envs several "
                    "episodes can end on one step, and the test of the mean comes after the loop over the infos")
    if mine[:n] == _lengths(script) and n:
        return Hint("the callback records how long the episodes lasted, not what they earned",
                    "you recorded the episode lengths info['episode']['l']",
                    "the return is info['episode']['r']: append float(info['episode']['r'])")
    first_env = [c[0] for c in script if c[0] is not None]
    if len(script[0]) > 1 and mine[: len(first_env)] == first_env and len(mine) < n:
        return Hint("episodes of some envs are missing: with several envs, each env reports its own episodes",
                    "you read only the first env's info: self.locals['infos'] is a list with one dict per env",
                    "loop over every dict of self.locals['infos'] (for info in self.locals['infos']: ...)")
    return Hint("the returns recorded are not those of the episodes that ended",
                f"self.returns {where} is {mine[:8]}, expected {want['returns'][:8]}",
                "append info['episode']['r'] for every info that has an 'episode' key")


def _stopping_hint(cls: Callable[..., Any], got: dict[str, Any], want: dict[str, Any], script: Script,
                   threshold: float, window: int, where: str) -> Hint | None:
    """None if ``cls`` stopped when the reference did; else the slip of the stopping rule it made, or when."""
    flags, right = [bool(x) for x in got["flags"]], [bool(x) for x in want["flags"]]
    stopped = len(flags) if not flags[-1] else None
    otherwise = Hint("training stops at another moment than the criterion says, in a way none of the usual slips "
                     "explains: reread when the callback should stop",
                     f"training {'stopped at call ' + str(stopped) if stopped else 'did not stop'} {where}; it should "
                     f"stop at call {len(right)}, the first time the mean of the last {window} returns is >= "
                     f"{threshold:g}", _FLAG_FIX)
    result = diagnose_behaviour(flags, right, _stop_slips(cls, script, threshold, window), otherwise)
    return result if result is None or isinstance(result, Hint) else otherwise


def _stop_slips(cls: Callable[..., Any], script: Script, threshold: float,
                window: int) -> Iterator[tuple[Hint, list[bool] | None]]:
    """Each slip of ``_STOP_SLIPS`` that stops as ``cls`` does on every stopping script, with its flags on ``script``.

    Run when first needed, after the answer is found to stop at the wrong call.
    """
    yours = tuple(_flags(cls, *other[:3]) for other in _STOP_SCRIPTS)
    for k, (variant, hint) in enumerate(_STOP_SLIPS):
        if _slip_runs(k) == yours:
            yield hint, _flags(variant, script, threshold, window)


@cache
def _slip_runs(k: int) -> tuple[list[bool] | None, ...]:
    """What ``on_step`` returned, slip ``k`` of ``_STOP_SLIPS`` on each stopping script."""
    return tuple(_flags(_STOP_SLIPS[k][0], *other[:3]) for other in _STOP_SCRIPTS)


def _lengths(script: Script) -> list[float]:
    """The lengths of the episodes that end in ``script``, in the order they are recorded."""
    since = [0] * len(script[0])
    out: list[float] = []
    for call in script:
        for e, ended in enumerate(call):
            since[e] += 1
            if ended is not None:
                out.append(float(since[e]))
                since[e] = 0
    return out


def _stop_variant(*, window_mean: bool = True, full_window: str = ">=", ge: bool = True, swapped: bool = False,
                  divide_by_window: bool = False, last: int = 0, late: bool = False) -> type[BaseCallback]:
    """The reference with one slip in its stopping rule (it records the same).

    ``full_window``: ``">="`` (right), ``">"`` (one episode too many) or ``"none"`` (no wait);
    ``last``: the mean is over the last ``window + last`` returns; ``late``: decide before recording.
    """

    class Variant(ReferenceStopAtMeanReturn):
        def _decide(self) -> bool:
            k = self.window + last
            recent = self.returns[-k:] if window_mean else self.returns
            full = {">=": len(self.returns) >= self.window, ">": len(self.returns) > self.window,
                    "none": len(recent) > 0}[full_window]
            if divide_by_window:
                mean = float(np.sum(recent)) / self.window
                full = len(recent) > 0
            else:
                mean = float(np.mean(recent)) if recent else -np.inf
            reached = full and (mean >= self.threshold if ge else mean > self.threshold)
            return reached if swapped else not reached

        def _on_step(self) -> bool:
            if late:
                flag = self._decide()
                ReferenceStopAtMeanReturn._on_step(self)
                return flag
            ReferenceStopAtMeanReturn._on_step(self)
            return self._decide()

    return Variant


_STOP_SLIPS: list[tuple[type[BaseCallback], Hint]] = [
    (_stop_variant(swapped=True),
     Hint("the callback's answer to whether training goes on means the opposite of what SB3 reads",
          "True and False are swapped in _on_step's return",
          "_on_step returns True to keep training and False to stop (are they swapped?)")),
    (_stop_variant(full_window="none"),
     Hint("training stops before as many episodes as the window asks for have finished: a mean of fewer episodes is "
          "not yet the criterion",
          "it stopped before `window` episodes had finished: the mean is tested while len(self.returns) < self.window",
          "wait until the last `window` returns exist (len(self.returns) >= self.window)")),
    (_stop_variant(divide_by_window=True),
     Hint("before the window is full, the callback divides the few returns it has by the window size and stops on "
          "that number, which is not yet a mean over the window",
          "it stopped before `window` episodes had finished: its total of the last returns over window is not yet "
          "a mean of "
          "`window` returns",
          "wait until len(self.returns) >= self.window, then take np.mean(self.returns[-self.window:])")),
    (_stop_variant(full_window=">"),
     Hint("training stops one episode later than the criterion says: a full window is enough",
          "it waited for one episode more than `window` (len(self.returns) > self.window)",
          "stop as soon as `window` episodes have ended (len(self.returns) >= self.window, not >)")),
    (_stop_variant(window_mean=False),
     Hint("the stopping rule averages every episode so far, not the last few: the early, poor episodes hold it back",
          "the mean is over self.returns, all of it",
          "the mean should be over the last `window` episodes only (self.returns[-self.window:]), not over every "
          "episode so far")),
    (_stop_variant(last=-1),
     Hint("the stopping rule averages one episode fewer than the window holds",
          "the mean is over the last window - 1 returns",
          "self.returns[-self.window:] holds the last `window`")),
    (_stop_variant(last=1),
     Hint("the stopping rule averages one episode more than the window holds",
          "the mean is over the last window + 1 returns",
          "self.returns[-self.window:] holds the last `window`")),
    (_stop_variant(ge=False),
     Hint("a mean exactly at the threshold does not stop training, though reaching the threshold is the criterion",
          "the comparison of the mean with the threshold is strict (you used >)",
          "reaching the threshold counts: stop when the mean is >= threshold")),
    (_stop_variant(late=True),
     Hint("training stops one step late: the decision is taken before this step's episodes are recorded",
          "it stopped one step late: you tested the mean before the loop that records this step's episodes",
          "append them first, then test")),
]


# (script, threshold, window, where): the stopping scripts; each case runs one, slips are matched on all of them
_STOP_SCRIPTS: list[tuple[Script, float, int, str]] = [
    # the first episode alone is above the threshold; the window is 3
    (_script(1, 9, {(1, 0): 150.0, (3, 0): 20.0, (5, 0): 30.0, (7, 0): 25.0}), 100.0, 3, "with window = 3"),
    # 10, 20, 90, 100, 110: the last three average exactly 100 = threshold at the fifth episode
    (_script(1, 13, {(1, 0): 10.0, (3, 0): 20.0, (5, 0): 90.0, (7, 0): 100.0, (9, 0): 110.0, (11, 0): 120.0}),
     100.0, 3, "at the fifth episode"),
    # two envs improving; the window of 4 reaches 60 when the sixth episode ends
    (_script(2, 11, {(1, 0): 10.0, (2, 1): 20.0, (4, 0): 40.0, (5, 1): 50.0, (7, 0): 70.0, (7, 1): 80.0,
                     (9, 0): 90.0}), 60.0, 4, "with 2 envs and window = 4"),
    # 90, 100, 110: exactly the threshold when the window first fills; then 90 (mean 100 again), 120
    (_script(1, 11, {(1, 0): 90.0, (3, 0): 100.0, (5, 0): 110.0, (7, 0): 90.0, (9, 0): 120.0}), 100.0, 3,
     "when the window of 3 first fills (mean exactly 100)"),
    # 200, 150, then low: the first two alone are way above the threshold, the window is 3
    (_script(1, 9, {(1, 0): 200.0, (3, 0): 150.0, (5, 0): 10.0, (7, 0): 10.0}), 100.0, 3,
     "with 2 large returns before the window of 3 is full"),
    # two episodes end on one step; the first of them already brings the mean to the threshold
    (_script(2, 6, {(1, 0): 60.0, (3, 0): 40.0, (3, 1): 70.0}), 50.0, 2,
     "with 2 envs whose episodes end on the same step"),
]


def _stop_case(index: int) -> Case:
    script, threshold, window, where = _STOP_SCRIPTS[index]

    def case(cls: Callable[..., Any]) -> Hint | None:
        return _check_callback(cls, script, threshold, window, where)

    case.__doc__ = f"stopping {where}"
    case.__name__ = f"case_stops_{index}"
    return case


def case_records_episodes(cls: Callable[..., Any]) -> Hint | None:
    """One env, three episodes, never reaching the threshold: what is recorded."""
    ends = {(3, 0): 20.5, (7, 0): 31.0, (11, 0): 44.5}
    return _check_callback(cls, _script(1, 14, ends), threshold=1000.0, window=2, where="with one env")


def case_keeps_going_below_threshold(cls: Callable[..., Any]) -> Hint | None:
    """No episode ends in the first steps: training must go on."""
    ends = {(5, 0): 12.5}
    return _check_callback(cls, _script(1, 8, ends), threshold=100.0, window=1, where="before any episode ended")


def case_several_envs(cls: Callable[..., Any]) -> Hint | None:
    """Three envs; episodes end in env 1 and 2, twice on the same step."""
    ends = {(2, 1): 15.5, (4, 0): 22.0, (4, 2): 18.5, (6, 2): 30.5, (9, 1): 40.0}
    return _check_callback(cls, _script(3, 11, ends), threshold=1000.0, window=3, where="with 3 envs")


CALLBACK_CASES: list[Case] = [
    case_records_episodes,
    case_keeps_going_below_threshold,
    case_several_envs,
    *(_stop_case(i) for i in range(len(_STOP_SCRIPTS))),
]
