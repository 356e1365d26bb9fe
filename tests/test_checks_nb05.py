"""The checks of notebook 05 accept right answers and reject the usual slips, each with its hint."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
import torch
from hint_levels import code_free, fix_in_where
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import Logger

from helpers.checks import ExerciseFailed, Verdict, evaluate, exercise
from helpers.checks.nb05 import (
    CALLBACK_CASES,
    TD_ADVANTAGE_CASES,
    ReferenceStopAtMeanReturn,
    drive,
    reference_td_advantage,
)
from helpers.envs import make


# ================================================================== hint levels
@pytest.mark.parametrize("text", ["use `x`", "delta = r", "np.mean of it", "torch.stack them", "values[t + 1]",
                                  "x ** 2"])
def test_code_free_flags_code(text):
    assert not code_free(text)


def test_code_free_passes_words():
    assert code_free("the sign is flipped: the advantage is the target minus the value, positive when it went well")


def three_levels(verdict: Verdict) -> tuple[str, str, str]:
    """The verdict's three steps, the first of them in words; fails if the hint is one line or holds code first."""
    assert not verdict.passed, "the check accepted a wrong answer"
    assert len(verdict.levels) == 3, f"a one-line hint, not three steps: {verdict.message}"
    symptom, where, fix = verdict.levels
    assert code_free(symptom), f"the first step holds code: {symptom}"
    assert fix_in_where(where) == [], f"the second step gives the fix: {where}"
    assert len({symptom, where, fix}) == 3, verdict.levels
    return symptom, where, fix


# ================================================================== td_advantage
def td(r, v, vn, term, trunc, gamma, *, use_term=True, done_is_either=False, trunc_overrides=False, sign=1.0,
       gamma_on_bootstrap=True, gamma_on_reward=False, target_only=False, shifted=False, zero_all=False):
    """The TD advantage written out by hand, with switches for the usual slips."""
    r, v, vn = (np.asarray(x, dtype=np.float64) for x in (r, v, vn))
    term, trunc = np.asarray(term, dtype=bool), np.asarray(trunc, dtype=bool)
    stop = term | trunc if done_is_either else (term & ~trunc if trunc_overrides else term)
    if not use_term:
        stop = np.zeros_like(term)
    nxt = np.concatenate([v[1:], vn[-1:]]) if shifted else vn
    g = gamma if gamma_on_bootstrap else 1.0
    boot = g * nxt * np.where(stop, 0.0, 1.0)
    if zero_all:
        return (r + g * nxt - v) * np.where(stop, 0.0, 1.0)
    target = gamma * (r + nxt * np.where(stop, 0.0, 1.0)) if gamma_on_reward else r + boot
    return target if target_only else sign * (target - v)


def td_with_if(r, v, vn, term, trunc, gamma):
    return r + (0.0 if term else gamma * vn) - v


def td_hint(fn) -> str:
    verdict = evaluate("td_advantage", fn, TD_ADVANTAGE_CASES)
    three_levels(verdict)
    return verdict.message


def test_reference_td_passes():
    assert evaluate("td_advantage", reference_td_advantage, TD_ADVANTAGE_CASES).passed


def test_hand_written_td_passes():
    assert evaluate("td_advantage", td, TD_ADVANTAGE_CASES).passed


def test_torch_and_list_answers_pass():
    assert evaluate("td_advantage", lambda *a: torch.as_tensor(td(*a)), TD_ADVANTAGE_CASES).passed
    assert evaluate("td_advantage", lambda *a: list(td(*a)), TD_ADVANTAGE_CASES).passed


def test_float32_answer_passes():
    assert evaluate("td_advantage", lambda *a: td(*a).astype(np.float32), TD_ADVANTAGE_CASES).passed


TD_WRONG = [
    (lambda *a: td(*a, use_term=False), "bootstraps through a fall"),
    (lambda *a: td(*a, done_is_either=True), "no bootstrap at the time limit"),
    (lambda *a: td(*a, trunc_overrides=True), "terminated alone decides"),
    (lambda *a: td(*a, sign=-1.0), "sign is flipped"),
    (lambda *a: td(*a, gamma_on_bootstrap=False), "gamma is missing"),
    (lambda *a: td(*a, gamma_on_reward=True), "not the reward"),
    (lambda *a: td(*a, target_only=True), "TD target"),
    (lambda *a: td(*a, shifted=True), "values[t + 1]"),
    (lambda *a: td(*a, zero_all=True), "zeroes only the bootstrap"),
    (lambda *a: td(*a)[:-1], "shape"),
    (lambda *a: None, "gives back nothing"),
    (lambda r, v, vn, te, tr, g: td(r, v, vn, tr, te, g), "other way round"),
    (lambda r, v, vn, te, tr, g: td(r, v, vn, np.asarray(te) & np.asarray(tr), tr, g), "not only where both"),
    (lambda r, v, vn, te, tr, g: r + g * vn * te - v, "not by terminated"),
    (lambda r, v, vn, te, tr, g: td(r, vn, v, te, tr, g), "swapped"),
    (td_with_if, "an if, not, and or or"),
    (lambda *a: td(*a).sum(), "gives back one number"),
    (lambda *a: td(*a)[:, None], "shape"),
]
TD_IDS = ["through-fall", "done-either", "trunc-overrides", "sign", "no-gamma", "gamma-on-reward", "target",
          "values-shifted", "zero-all", "short", "none", "flags-swapped", "both-flags", "times-terminated",
          "values-swapped", "if-on-array", "summed", "column"]


@pytest.mark.parametrize("wrong, expected", TD_WRONG, ids=TD_IDS)
def test_td_slips_are_named(wrong, expected):
    msg = td_hint(wrong)
    assert expected in msg, msg


def own_hints(wrongs, name, cases):
    """{words each wrong answer's hint must hold: the set of first steps those answers got}."""
    out: dict[str, set[str]] = {}
    for wrong, expected in wrongs:
        out.setdefault(expected, set()).add(evaluate(name, wrong, cases).levels[0])
    return out


def test_each_td_slip_has_its_own_hint():
    """Two different slips never share a first step (the shape slips share one: they are the same mistake)."""
    got = own_hints(TD_WRONG, "td_advantage", TD_ADVANTAGE_CASES)
    firsts = [s for group in got.values() for s in group]
    assert all(len(group) == 1 for group in got.values()), got
    assert len(set(firsts)) == len(firsts), got


def test_in_place_change_is_named():
    def in_place(r, v, vn, term, trunc, g):
        v -= r + g * vn * np.where(term, 0.0, 1.0)
        v *= -1
        return v

    assert "in-place operation on values" in td_hint(in_place)


def test_not_done_yet():
    def todo(*a):
        raise NotImplementedError()

    verdict = evaluate("td_advantage", todo, TD_ADVANTAGE_CASES)
    assert not verdict.passed and "not attempted yet" in verdict.message


def test_strict_mode_raises_and_fallback_returns_reference(monkeypatch, capsys):
    wrong = lambda *a: td(*a, sign=-1.0)  # noqa: E731
    monkeypatch.delenv("PG_STRICT", raising=False)
    assert exercise("td_advantage", wrong) is reference_td_advantage
    assert "sign is flipped" in capsys.readouterr().err
    monkeypatch.setenv("PG_STRICT", "1")
    with pytest.raises(ExerciseFailed):
        exercise("td_advantage", wrong)


# ============================================================== the SB3 callback
def mean_reaches(recent, threshold, ge):
    """Is the mean of ``recent`` (-inf if empty) >= ``threshold`` (> if not ``ge``)?"""
    m = float(np.mean(recent)) if recent else -np.inf
    return m >= threshold if ge else m > threshold


def step_flag(reached, *, swapped, return_none):
    """What ``_on_step`` returns: False once ``reached`` (True with ``swapped``; None for "go on" with
    ``return_none``), else True."""
    if return_none:
        return None if not reached else False
    return reached if swapped else not reached


def make_callback(*, all_infos=True, use_n_calls=False, key="r", window_mean=True, full_window=True, ge=True,
                  swapped=False, return_none=False, wait_gt=False, sum_over_window=False, last=0, late=False,
                  exit_in_loop=False, log=False, container=list):
    """A StopAtMeanReturn written out by hand, with switches for the usual slips."""

    class CB(BaseCallback):
        def __init__(self, threshold, window=10):
            super().__init__()
            self.threshold, self.window = threshold, window
            self.steps, self.returns = container(), container()

        def _reached(self):
            k = self.window + last
            recent = list(self.returns)[-k:] if window_mean else list(self.returns)
            if wait_gt:
                full = len(self.returns) > self.window
            elif sum_over_window:
                return len(recent) > 0 and sum(recent) / self.window >= self.threshold
            else:
                full = len(self.returns) >= self.window if full_window else len(recent) > 0
            return full and mean_reaches(recent, self.threshold, ge)

        def _on_step(self):
            before = self._reached()
            infos = self.locals["infos"] if all_infos else self.locals["infos"][:1]
            for info in infos:
                if "episode" in info:
                    self.steps.append(self.n_calls if use_n_calls else self.num_timesteps)
                    self.returns.append(float(info["episode"][key]))
                    if exit_in_loop and self._reached():
                        return False
            reached = before if late else self._reached()
            if log and self.returns:
                self.logger.record("rollout/mean_last_returns", float(np.mean(list(self.returns)[-self.window:])))
            return step_flag(reached, swapped=swapped, return_none=return_none)

    return CB


def resetting(*names):
    """The hand-written callback that empties ``names`` (its records) at the start of every call: the slip."""

    class Reset(make_callback()):
        def _on_step(self):
            for name in names:
                setattr(self, name, [])
            return super()._on_step()

    return Reset


class ByRewards(BaseCallback):
    """Sums the rewards itself (self.locals['rewards'], 'dones'): right, a different way."""

    def __init__(self, threshold, window=10):
        super().__init__()
        self.threshold, self.window = threshold, window
        self.steps, self.returns = [], []
        self.running = None

    def _on_step(self):
        rewards, dones = self.locals["rewards"], self.locals["dones"]
        if self.running is None:
            self.running = np.zeros(len(rewards))
        self.running += rewards
        for i in np.flatnonzero(dones):
            self.steps.append(self.num_timesteps)
            self.returns.append(float(self.running[i]))
            self.running[i] = 0.0
        recent = self.returns[-self.window:]
        return not (len(recent) == self.window and np.mean(recent) >= self.threshold)


class ByNumpyAppend(BaseCallback):
    """np.append into arrays: the notebook can slice and plot them too, so it is accepted."""

    def __init__(self, threshold, window=10):
        super().__init__()
        self.threshold, self.window = threshold, window
        self.steps, self.returns = [], []

    def _on_step(self):
        for info in self.locals["infos"]:
            if "episode" in info:
                self.steps = np.append(self.steps, self.num_timesteps)
                self.returns = np.append(self.returns, info["episode"]["r"])
        return not (len(self.returns) >= self.window and self.returns[-self.window:].mean() >= self.threshold)


class ReadsModelBuffer(BaseCallback):
    """Reads an attribute of the SB3 model that the check does not simulate."""

    def __init__(self, threshold, window=10):
        super().__init__()
        self.threshold, self.window = threshold, window
        self.steps, self.returns = [], []

    def _on_step(self):
        self.model.rollout_buffer.reset()
        return True


class ReadsLocals(BaseCallback):
    def __init__(self, threshold, window=10):
        super().__init__()
        self.threshold, self.window = threshold, window
        self.steps, self.returns = [], []

    def _on_step(self):
        return self.locals["log_probs"] is not None


class ReadsTrainingEnv(BaseCallback):
    def __init__(self, threshold, window=10):
        super().__init__()
        self.threshold, self.window = threshold, window
        self.steps, self.returns = [], []

    def _on_step(self):
        return bool(self.training_env.envs)


def cb_hint(cls) -> str:
    verdict = evaluate("StopAtMeanReturn", cls, CALLBACK_CASES)
    three_levels(verdict)
    return verdict.message


def test_reference_callback_passes():
    assert evaluate("StopAtMeanReturn", ReferenceStopAtMeanReturn, CALLBACK_CASES).passed


@pytest.mark.parametrize(
    "cls",
    [make_callback(), make_callback(log=True), ByRewards, ByNumpyAppend],
    ids=["hand-written", "with-logger-record", "sums-rewards", "np.append"],
)
def test_other_right_callbacks_pass(cls):
    verdict = evaluate("StopAtMeanReturn", cls, CALLBACK_CASES)
    assert verdict.passed, verdict.message


CB_WRONG = [
    (make_callback(return_none=True), "returned None"),
    (make_callback(swapped=True), "swapped"),
    (make_callback(all_infos=False), "one dict per env"),
    (make_callback(use_n_calls=True), "n_calls"),
    (make_callback(key="l"), "episode lengths"),
    (make_callback(window_mean=False), "last `window` episodes only"),
    (make_callback(full_window=False), "before `window` episodes had finished"),
    (make_callback(ge=False), "strict (you used >)"),
    (ReferenceStopAtMeanReturn.__init__, "derived from"),
    (make_callback(wait_gt=True), "one episode more than `window`"),
    (make_callback(sum_over_window=True), "total of the last returns over window"),
    (make_callback(last=-1), "window - 1 returns"),
    (make_callback(last=1), "window + 1 returns"),
    (make_callback(late=True), "one step late"),
    (make_callback(exit_in_loop=True), "record every episode that ended on this step"),
    (make_callback(container=deque), "self.steps is a deque"),
    (ReadsModelBuffer, "reads self.model.rollout_buffer"),
    (ReadsLocals, "reads self.locals['log_probs']"),
    (ReadsTrainingEnv, "reads self.training_env.envs"),
    (resetting("steps", "returns"), "emptied inside _on_step"),
    (resetting("returns"), "emptied inside _on_step"),
]
CB_IDS = ["none", "swapped", "infos-0", "n_calls", "lengths", "mean-all", "no-wait", "gt", "self", "wait-one-more",
          "sum-over-window", "window-minus-one", "window-plus-one", "late", "exit-in-loop", "deque", "model-attr",
          "locals-key", "env-attr", "reset-both", "reset-returns"]


@pytest.mark.parametrize("wrong, expected", CB_WRONG, ids=CB_IDS)
def test_callback_slips_are_named(wrong, expected):
    msg = cb_hint(wrong)
    assert expected in msg, msg
    assert "Fake" not in msg and "SimpleNamespace" not in msg and "_Locals" not in msg, msg


def test_each_callback_slip_has_its_own_hint():
    """Two different slips never share a first step; the three unsimulated reads are one mistake, as are the resets."""
    got = own_hints([(w, "reads" if "reads " in e else e) for w, e in CB_WRONG], "StopAtMeanReturn", CALLBACK_CASES)
    firsts = [s for group in got.values() for s in group]
    assert all(len(group) == 1 for group in got.values()), got
    assert len(set(firsts)) == len(firsts), got


def test_a_failing_check_shows_one_more_step_per_run(monkeypatch, capsys):
    """Run 1: the symptom alone; run 2: and where; run 3: and the fix. Under nbgrader: all three at once."""
    monkeypatch.delenv("PG_STRICT", raising=False)
    monkeypatch.delenv("NBGRADER_EXECUTION", raising=False)
    wrong = lambda *a: td(*a, done_is_either=True)  # noqa: E731
    symptom, where, fix = three_levels(evaluate("td_advantage", wrong, TD_ADVANTAGE_CASES))
    shown = []
    for _ in range(3):
        exercise("td_advantage", wrong)
        shown.append(capsys.readouterr().err)
    assert symptom in shown[0] and where not in shown[0] and fix not in shown[0]
    assert where in shown[1] and fix not in shown[1]
    assert where in shown[2] and fix in shown[2]
    monkeypatch.setenv("NBGRADER_EXECUTION", "autograde")
    slip = make_callback(ge=False)
    cb_symptom, cb_where, cb_fix = three_levels(evaluate("StopAtMeanReturn", slip, CALLBACK_CASES))
    exercise("StopAtMeanReturn", slip)
    err = capsys.readouterr().err
    assert cb_symptom in err and cb_where in err and cb_fix in err


def test_fake_driver_matches_sb3_on_a_real_run():
    """The fake model drives callbacks as SB3 does: a real PPO run, 2 envs, records the same and stops."""
    torch.set_num_threads(1)
    env = make_vec_env(make, n_envs=2, seed=0)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.set_logger(Logger(folder=None, output_formats=[]))  # SB3's own would leave a folder in the temp dir
    cb = ReferenceStopAtMeanReturn(threshold=15.0, window=3)
    model.learn(total_timesteps=4096, callback=cb)
    assert len(cb.returns) >= 3 and np.mean(cb.returns[-3:]) >= 15.0
    assert model.num_timesteps < 4096  # it stopped training early
    assert cb.steps == sorted(cb.steps) and all(s % 2 == 0 for s in cb.steps)  # num_timesteps counts both envs
    assert len(cb.returns) == len(cb.steps)
    env.close()


def test_driver_returns_the_flags_until_the_stop():
    script = [[None], [5.0], [None], [7.0], [None]]
    out = drive(ReferenceStopAtMeanReturn, script, threshold=6.0, window=2)
    assert out == {"steps": [2, 4], "returns": [5.0, 7.0], "flags": [True, True, True, False],
                   "containers": (list, list)}


def test_driver_rewards_sum_to_each_episodes_return():
    seen = []

    class Spy(ReferenceStopAtMeanReturn):
        def _on_step(self):
            seen.append((self.locals["rewards"].copy(), self.locals["dones"].copy()))
            return super()._on_step()

    drive(Spy, [[None, 3.5], [None, None], [4.0, None], [None, 9.5]], threshold=1e9, window=2)
    rewards, dones = np.array([r for r, _ in seen]), np.array([d for _, d in seen])
    assert dones.tolist() == [[False, True], [False, False], [True, False], [False, True]]
    assert rewards[:3, 0].sum() == 4.0 and rewards[0, 1] == 3.5 and rewards[1:, 1].sum() == 9.5


def test_each_stop_slip_is_told_apart_on_the_scripts():
    """No two slips of the stopping rule stop at the same calls on every script, so each gets its own hint."""
    from helpers.checks.nb05 import _STOP_SCRIPTS, _STOP_SLIPS, _flags

    runs = [tuple(tuple(_flags(v, *sc[:3]) or ()) for sc in _STOP_SCRIPTS) for v, _ in _STOP_SLIPS]
    reference = tuple(tuple(_flags(ReferenceStopAtMeanReturn, *sc[:3]) or ()) for sc in _STOP_SCRIPTS)
    assert len(set(runs)) == len(runs) and reference not in runs


def test_a_window_that_first_fills_at_the_threshold_stops_there():
    """The script where the mean of the first `window` returns is exactly the threshold."""
    from helpers.checks.nb05 import _STOP_SCRIPTS

    script, threshold, window, _ = next(sc for sc in _STOP_SCRIPTS if "first fills" in sc[3])
    out = drive(ReferenceStopAtMeanReturn, script, threshold, window)
    assert len(out["returns"]) == window and np.mean(out["returns"]) == threshold
