"""The checks of notebook 05 accept right answers and reject the usual slips, each with its hint."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env

from helpers.checks import ExerciseFailed, evaluate, exercise
from helpers.checks.nb05 import (
    CALLBACK_CASES,
    TD_ADVANTAGE_CASES,
    ReferenceStopAtMeanReturn,
    drive,
    reference_td_advantage,
)
from helpers.envs import make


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


def td_hint(fn) -> str:
    verdict = evaluate("td_advantage", fn, TD_ADVANTAGE_CASES)
    assert not verdict.passed, "the check accepted a wrong answer"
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


@pytest.mark.parametrize(
    "wrong, expected",
    [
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
        (lambda *a: None, "returned None"),
    ],
)
def test_td_slips_are_named(wrong, expected):
    assert expected in td_hint(wrong)


def test_in_place_change_is_named():
    def in_place(r, v, vn, term, trunc, g):
        v -= r + g * vn * np.where(term, 0.0, 1.0)
        v *= -1
        return v

    assert "in place" in td_hint(in_place)


def test_not_done_yet():
    def todo(*a):
        raise NotImplementedError()

    assert "not attempted yet" in td_hint(todo)


def test_strict_mode_raises_and_fallback_returns_reference(monkeypatch, capsys):
    wrong = lambda *a: td(*a, sign=-1.0)  # noqa: E731
    monkeypatch.delenv("PG_STRICT", raising=False)
    assert exercise("td_advantage", wrong) is reference_td_advantage
    assert "sign is flipped" in capsys.readouterr().err
    monkeypatch.setenv("PG_STRICT", "1")
    with pytest.raises(ExerciseFailed):
        exercise("td_advantage", wrong)


# ============================================================== the SB3 callback
def make_callback(*, all_infos=True, use_n_calls=False, key="r", window_mean=True, full_window=True, ge=True,
                  swapped=False, return_none=False):
    """A StopAtMeanReturn written out by hand, with switches for the usual slips."""

    class CB(BaseCallback):
        def __init__(self, threshold, window=10):
            super().__init__()
            self.threshold, self.window = threshold, window
            self.steps, self.returns = [], []

        def _on_step(self):
            infos = self.locals["infos"] if all_infos else self.locals["infos"][:1]
            for info in infos:
                if "episode" in info:
                    self.steps.append(self.n_calls if use_n_calls else self.num_timesteps)
                    self.returns.append(float(info["episode"][key]))
            recent = self.returns[-self.window:] if window_mean else self.returns
            full = len(self.returns) >= self.window if full_window else len(recent) > 0
            m = float(np.mean(recent)) if recent else -np.inf
            reached = full and (m >= self.threshold if ge else m > self.threshold)
            if return_none:
                return None if not reached else False
            return reached if swapped else not reached

    return CB


def cb_hint(cls) -> str:
    verdict = evaluate("StopAtMeanReturn", cls, CALLBACK_CASES)
    assert not verdict.passed, "the check accepted a wrong answer"
    return verdict.message


def test_reference_callback_passes():
    assert evaluate("StopAtMeanReturn", ReferenceStopAtMeanReturn, CALLBACK_CASES).passed


def test_hand_written_callback_passes():
    assert evaluate("StopAtMeanReturn", make_callback(), CALLBACK_CASES).passed


@pytest.mark.parametrize(
    "wrong, expected",
    [
        (make_callback(return_none=True), "returned None"),
        (make_callback(swapped=True), "swapped"),
        (make_callback(all_infos=False), "one dict per env"),
        (make_callback(use_n_calls=True), "n_calls"),
        (make_callback(key="l"), "episode lengths"),
        (make_callback(window_mean=False), "last `window` episodes only"),
        (make_callback(full_window=False), "before `window` episodes had finished"),
        (make_callback(ge=False), ">= threshold (you used >)"),
        (ReferenceStopAtMeanReturn.__init__, "derived from"),
    ],
)
def test_callback_slips_are_named(wrong, expected):
    assert expected in cb_hint(wrong)


def test_fake_driver_matches_sb3_on_a_real_run():
    """The fake model drives callbacks as SB3 does: a real PPO run, 2 envs, records the same and stops."""
    torch.set_num_threads(1)
    env = make_vec_env(make, n_envs=2, seed=0)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    cb = ReferenceStopAtMeanReturn(threshold=15.0, window=3)
    model.learn(total_timesteps=4096, callback=cb)
    assert len(cb.returns) >= 3 and np.mean(cb.returns[-3:]) >= 15.0
    assert model.num_timesteps < 4096  # it stopped training early
    assert cb.steps == sorted(cb.steps) and all(s % 2 == 0 for s in cb.steps)  # num_timesteps counts both envs
    assert len(cb.returns) == len(cb.steps)
    env.close()


def test_driver_returns_the_flags_until_the_stop():
    script = [[None], [(5.0, 5)], [None], [(7.0, 7)], [None]]
    out = drive(ReferenceStopAtMeanReturn, script, threshold=6.0, window=2)
    assert out == {"steps": [2, 4], "returns": [5.0, 7.0], "flags": [True, True, True, False]}
