"""Hidden cases of notebook 05 (actor-critic methods).

Two exercises:

* ``td_advantage(rewards, values, next_values, terminated, truncated, gamma)``:
  the one-step TD advantage ``delta_t = r_t + gamma V(s_{t+1}) (1 - terminated_t) - V(s_t)``,
  which bootstraps at the time limit (``truncated``) and only stops at a fall
  (``terminated``). The reference is ``helpers.actor_critic.td_advantage``,
  the function the trainer uses. Slips recognised: bootstrapping through a
  fall, treating the time limit as a fall (``done = terminated or truncated``),
  letting ``truncated`` override a fall on the same step, the sign, a missing
  or misplaced gamma, the TD target instead of the advantage, ``values[t + 1]``
  instead of ``next_values[t]``, the fall zeroing ``r_t - V(s_t)`` too.
* ``StopAtMeanReturn``: a Stable-Baselines3 callback (``BaseCallback``) whose
  ``_on_step`` records every finished training episode (``info["episode"]``
  from SB3's ``Monitor``: env steps done and return) and stops training
  (returns ``False``) once the mean return of the last ``window`` episodes
  reaches ``threshold``. The cases drive the student's class with a fake model
  (what ``BaseCallback`` reads: ``num_timesteps``, ``get_env()``, ``logger``)
  and scripted ``infos``, as SB3's collection loop does; the tests also check
  the reference against a real PPO run. Slips recognised: returning ``None``
  (SB3 reads it as "stop"), True/False swapped, reading only ``infos[0]``,
  ``n_calls`` for env steps, lengths for returns, the mean over all episodes,
  stopping before ``window`` episodes, ``>`` for ``>=``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from helpers.actor_critic import td_advantage as reference_td_advantage
from helpers.checks import Case, compare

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
           gamma: float) -> list[tuple[np.ndarray, str]]:
    """The usual wrong answers on these inputs, each with its hint (most specific first)."""
    t, tr = term.astype(float), trunc.astype(float)
    shifted = np.concatenate([v[1:], vn[-1:]])
    return [
        (r + gamma * vn * (1 - np.maximum(t, tr)) - v,
         "no bootstrap at the time limit: truncated is not a fall, the state after it is worth gamma V(s_{t+1}) "
         "like any balanced state; only terminated stops the bootstrap (do not use done = terminated or truncated)"),
        (r + gamma * vn - v,
         "the target bootstraps through a fall: where terminated is True there is no next state, so drop "
         "gamma V(s_{t+1}) there (multiply it by 1 - terminated)"),
        (r + gamma * vn * (1 - t * (1 - tr)) - v,
         "a fall on the last allowed step (terminated AND truncated) is still a fall: terminated alone decides, "
         "truncated never restores the bootstrap"),
        (-(r + gamma * vn * (1 - t) - v),
         "the sign is flipped: delta_t = (r_t + gamma V(s_{t+1}) (1 - terminated_t)) - V(s_t), target minus value"),
        (r + vn * (1 - t) - v, "gamma is missing: the bootstrap is gamma V(s_{t+1}), not V(s_{t+1})"),
        (gamma * (r + vn * (1 - t)) - v, "gamma multiplies only V(s_{t+1}), not the reward r_t"),
        (r + gamma * vn * (1 - t),
         "that is the TD target r_t + gamma V(s_{t+1}) (1 - terminated_t); the advantage subtracts V(s_t)"),
        (r + gamma * shifted * (1 - t) - v,
         "you used values[t + 1] as V(s_{t+1}): use next_values[t], the value of the observation step t "
         "returned (at an episode's end values[t + 1] belongs to the next episode)"),
        ((r + gamma * vn - v) * (1 - t),
         "a fall zeroes only the bootstrap gamma V(s_{t+1}); r_t - V(s_t) stays: delta_t = r_t - V(s_t) there"),
    ]


def _diagnose_td(fn: Callable[..., Any], r: Sequence[float], v: Sequence[float], vn: Sequence[float],
                 term: Sequence[bool], trunc: Sequence[bool], gamma: float, where: str) -> str | None:
    args = [np.array(r, dtype=np.float64), np.array(v, dtype=np.float64), np.array(vn, dtype=np.float64),
            np.array(term, dtype=bool), np.array(trunc, dtype=bool)]
    copies = [a.copy() for a in args]
    try:
        got = fn(*copies, gamma)
    except TypeError as exc:
        if "boolean subtract" in str(exc):
            return ("terminated is a boolean array and 1 - terminated fails on booleans: use "
                    "1.0 - terminated.astype(float) (or np.where(terminated, 0.0, ...))")
        raise
    if got is None:
        return "td_advantage returned None: return the array delta of shape (N,)"
    for a, c in zip(args, copies, strict=True):
        if not np.array_equal(a, c):
            return "td_advantage changed one of its inputs in place: compute a new array and leave the inputs as given"
    want = reference_td_advantage(*args, gamma)
    hint = compare(got, want, f"delta {where}")
    if hint is None:
        return None
    if hint.startswith(("delta " + where + " has shape", "delta " + where + " should be")):
        return hint
    arr = np.asarray(got.detach().numpy() if hasattr(got, "detach") else got, dtype=np.float64)
    for variant, slip in _slips(*args, gamma):
        if not np.allclose(variant, want) and np.allclose(arr, variant, atol=1e-6, rtol=1e-5):
            return slip
    return hint


def case_no_flags(fn: Callable[..., Any]) -> str | None:
    """Inside one episode: delta_t = r_t + gamma V(s_{t+1}) - V(s_t)."""
    return _diagnose_td(fn, [1.0, 1.0, 1.0, 1.0], [10.0, 12.0, 15.0, 9.0], [12.0, 15.0, 9.0, 11.0],
                        [False] * 4, [False] * 4, 0.9, "inside one episode (no flags set)")


def case_rewards_and_values_vary(fn: Callable[..., Any]) -> str | None:
    rng = np.random.default_rng(5)
    r, v, vn = rng.normal(size=6), rng.normal(size=6) * 3, rng.normal(size=6) * 3
    return _diagnose_td(fn, r, v, vn, [False] * 6, [False] * 6, 0.97, "with varied rewards and values")


def case_fall(fn: Callable[..., Any]) -> str | None:
    """A fall at t = 2: no bootstrap there."""
    return _diagnose_td(fn, [1.0, 1.0, 1.0, 1.0], [20.0, 18.0, 5.0, 30.0], [18.0, 5.0, 40.0, 31.0],
                        [False, False, True, False], [False] * 4, 0.99, "with a fall at t = 2")


def case_time_limit(fn: Callable[..., Any]) -> str | None:
    """The 500-step limit cuts the episode at t = 1: the target still bootstraps."""
    return _diagnose_td(fn, [1.0, 1.0, 1.0], [99.0, 98.0, 97.0], [98.5, 99.5, 96.0],
                        [False, False, False], [False, True, False], 0.99, "with the time limit at t = 1")


def case_fall_on_last_step(fn: Callable[..., Any]) -> str | None:
    """A fall, both flags on one step (a fall on step 500) and a plain time limit in one batch."""
    return _diagnose_td(fn, [1.0, 1.0, 1.0, 1.0], [50.0, 60.0, 70.0, 80.0], [55.0, 65.0, 75.0, 85.0],
                        [True, True, False, False], [False, True, False, True], 0.95,
                        "with a fall at t = 0, a fall on the last allowed step (t = 1) and a time limit at t = 3")


def case_gamma_one_and_zero(fn: Callable[..., Any]) -> str | None:
    for gamma in (1.0, 0.0):
        hint = _diagnose_td(fn, [0.5, 2.0], [1.0, 3.0], [4.0, 6.0], [False, True], [False, False], gamma,
                            f"with gamma = {gamma:g}")
        if hint:
            return hint
    return None


def case_long_random_batch(fn: Callable[..., Any]) -> str | None:
    rng = np.random.default_rng(2024)
    n = 64
    term = rng.random(n) < 0.1
    trunc = rng.random(n) < 0.1
    return _diagnose_td(fn, rng.normal(1.0, 0.2, n), rng.normal(50, 20, n), rng.normal(50, 20, n), term, trunc,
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


class FakeModel:
    """What ``BaseCallback`` reads from an SB3 model: ``num_timesteps``, ``get_env()``, ``logger``."""

    def __init__(self, n_envs: int) -> None:
        self.num_timesteps = 0
        self.logger = None
        self._env = SimpleNamespace(num_envs=n_envs)

    def get_env(self) -> SimpleNamespace:
        return self._env


Script = list[list[tuple[float, int] | None]]
"""Per call of ``on_step``, per env: ``(return, length)`` if that env's episode ended on this step, else None."""


def drive(cls: Callable[..., Any], script: Script, threshold: float, window: int) -> dict[str, Any]:
    """Run a callback class through ``script`` as SB3's collection loop would; stop when it says so.

    Returns ``{"steps", "returns", "flags"}``: what the callback recorded and
    what each ``on_step`` returned (the loop stops at the first falsy value).
    """
    n_envs = len(script[0])
    cb = cls(threshold=threshold, window=window)
    model = FakeModel(n_envs)
    cb.init_callback(model)  # type: ignore[arg-type]
    local_vars: dict[str, Any] = {"infos": [{} for _ in range(n_envs)], "dones": np.zeros(n_envs, dtype=bool)}
    cb.on_training_start(local_vars, {})
    flags: list[Any] = []
    for call in script:
        model.num_timesteps += n_envs
        infos, dones = [], []
        for ended in call:
            if ended is None:
                infos.append({})
                dones.append(False)
            else:
                r, length = ended
                infos.append({"episode": {"r": r, "l": length, "t": 0.0}, "terminal_observation": np.zeros(4)})
                dones.append(True)
        cb.update_locals({"infos": infos, "dones": np.array(dones)})
        flag = cb.on_step()
        flags.append(flag)
        if not flag:
            break
    return {"steps": list(getattr(cb, "steps", [])), "returns": list(getattr(cb, "returns", [])), "flags": flags}


def _script(n_envs: int, calls: int, ends: dict[tuple[int, int], tuple[float, int]]) -> Script:
    """``ends[(call, env)] = (return, length)``; every other entry None."""
    return [[ends.get((c, e)) for e in range(n_envs)] for c in range(calls)]


def _diagnose_cb(cls: Callable[..., Any], script: Script, threshold: float, window: int, where: str) -> str | None:
    """None if ``cls`` records and stops as the reference does on ``script``; else the most specific hint."""
    if not (isinstance(cls, type) and issubclass(cls, BaseCallback)):
        return "StopAtMeanReturn should be a class derived from stable_baselines3.common.callbacks.BaseCallback"
    got = drive(cls, script, threshold, window)
    want = drive(ReferenceStopAtMeanReturn, script, threshold, window)
    if any(f is None for f in got["flags"]):
        return ("_on_step returned None, which SB3 reads as 'stop training' (it tests `if not callback.on_step()`): "
                "return True to go on, False to stop")
    if len(got["flags"]) == 1 and len(want["flags"]) > 1 and not any(e is not None for e in script[0]):
        return ("training stopped at the first step, before any episode ended: _on_step returns True to keep "
                "training and False to stop (are they swapped?)")

    # --- what was recorded, up to where both were still running
    calls = min(len(got["flags"]), len(want["flags"]))
    n = sum(e is not None for c in script[:calls] for e in c)
    ended = [(i, e) for i, c in enumerate(script[:calls]) for e in c if e is not None]
    if len(got["returns"]) != len(got["steps"]):
        return "self.steps and self.returns should grow together: one entry of each per finished episode"
    if got["returns"][:n] != want["returns"][:n]:
        lengths = [float(e[1]) for _, e in ended]
        first_env = [c[0][0] for c in script[:calls] if c[0] is not None]
        if got["returns"][:n] == lengths and n:
            return "you recorded the episode lengths info['episode']['l']; the return is info['episode']['r']"
        if len(script[0]) > 1 and got["returns"][: len(first_env)] == first_env and len(got["returns"]) < n:
            return ("episodes of some envs are missing: self.locals['infos'] is a list with one dict per env; "
                    "look at every one of them")
        return (f"self.returns {where} is {got['returns'][:8]}, expected {want['returns'][:8]}: append "
                "info['episode']['r'] for every info that has an 'episode' key")
    if got["steps"][:n] != want["steps"][:n]:
        if got["steps"][:n] == [i + 1 for i, _ in ended]:
            return ("self.steps holds n_calls (calls of on_step); with several envs each call is n_envs env steps: "
                    "record self.num_timesteps")
        return f"self.steps {where} is {got['steps'][:8]}, expected {want['steps'][:8]} (self.num_timesteps)"

    # --- when it stopped: compare with the usual slips, run on the same script
    flags = [bool(x) for x in got["flags"]]
    if flags == [bool(x) for x in want["flags"]]:
        return None
    for variant, hint in _STOP_SLIPS:
        if flags == [bool(x) for x in drive(variant, script, threshold, window)["flags"]]:
            return hint
    stopped = len(flags) if not flags[-1] else None
    return (f"training {'stopped at call ' + str(stopped) if stopped else 'did not stop'} {where}; it should stop "
            f"at call {len(want['flags'])}, the first time the mean of the last {window} returns is >= {threshold:g}")


def _stop_variant(*, window_mean: bool = True, full_window: bool = True, ge: bool = True,
                  swapped: bool = False) -> type[BaseCallback]:
    """The reference with one slip in its stopping rule (it records the same)."""

    class Variant(ReferenceStopAtMeanReturn):
        def _on_step(self) -> bool:
            ReferenceStopAtMeanReturn._on_step(self)
            recent = self.returns[-self.window:] if window_mean else self.returns
            full = len(self.returns) >= self.window if full_window else len(recent) > 0
            mean = float(np.mean(recent)) if recent else -np.inf
            reached = full and (mean >= self.threshold if ge else mean > self.threshold)
            return reached if swapped else not reached

    return Variant


_STOP_SLIPS: list[tuple[type[BaseCallback], str]] = [
    (_stop_variant(swapped=True), "_on_step returns True to keep training and False to stop (are they swapped?)"),
    (_stop_variant(full_window=False), "it stopped before `window` episodes had finished: wait until the last "
                                       "`window` returns exist (len(self.returns) >= self.window)"),
    (_stop_variant(window_mean=False), "the mean should be over the last `window` episodes only "
                                       "(self.returns[-self.window:]), not over every episode so far"),
    (_stop_variant(ge=False), "reaching the threshold counts: stop when the mean is >= threshold (you used >)"),
]


def case_records_episodes(cls: Callable[..., Any]) -> str | None:
    """One env, three episodes, never reaching the threshold: what is recorded."""
    ends = {(3, 0): (20.5, 21), (7, 0): (31.0, 30), (11, 0): (44.5, 45)}
    return _diagnose_cb(cls, _script(1, 14, ends), threshold=1000.0, window=2, where="with one env")


def case_keeps_going_below_threshold(cls: Callable[..., Any]) -> str | None:
    """No episode ends in the first steps: training must go on."""
    ends = {(5, 0): (12.0, 12)}
    return _diagnose_cb(cls, _script(1, 8, ends), threshold=100.0, window=1, where="before any episode ended")


def case_several_envs(cls: Callable[..., Any]) -> str | None:
    """Three envs; episodes end in env 1 and 2, twice on the same step."""
    ends = {(2, 1): (15.5, 16), (4, 0): (22.0, 22), (4, 2): (18.5, 19), (6, 2): (30.5, 31), (9, 1): (40.0, 40)}
    return _diagnose_cb(cls, _script(3, 11, ends), threshold=1000.0, window=3, where="with 3 envs")


def case_waits_for_a_full_window(cls: Callable[..., Any]) -> str | None:
    """The first episode alone is above the threshold; the window is 3."""
    ends = {(1, 0): (150.0, 150), (3, 0): (20.0, 20), (5, 0): (30.0, 30), (7, 0): (25.0, 25)}
    return _diagnose_cb(cls, _script(1, 9, ends), threshold=100.0, window=3, where="with window = 3")


def case_stops_exactly_at_threshold(cls: Callable[..., Any]) -> str | None:
    """Returns 10, 20, 90, 100, 110: the last three average exactly 100 = threshold, at the fifth episode."""
    ends = {(1, 0): (10.0, 10), (3, 0): (20.0, 20), (5, 0): (90.0, 90), (7, 0): (100.0, 100), (9, 0): (110.0, 110),
            (11, 0): (120.0, 120)}
    return _diagnose_cb(cls, _script(1, 13, ends), threshold=100.0, window=3, where="at the fifth episode")


def case_stops_with_several_envs(cls: Callable[..., Any]) -> str | None:
    """Two envs improving; the window of 4 reaches 60 when the sixth episode ends."""
    ends = {(1, 0): (10.0, 10), (2, 1): (20.0, 20), (4, 0): (40.0, 40), (5, 1): (50.0, 50), (7, 0): (70.0, 70),
            (7, 1): (80.0, 80), (9, 0): (90.0, 90)}
    return _diagnose_cb(cls, _script(2, 11, ends), threshold=60.0, window=4, where="with 2 envs and window = 4")


CALLBACK_CASES: list[Case] = [
    case_records_episodes,
    case_keeps_going_below_threshold,
    case_several_envs,
    case_waits_for_a_full_window,
    case_stops_exactly_at_threshold,
    case_stops_with_several_envs,
]
