"""Notebook 04's checks accept right answers (numpy, torch) and reject the usual slips with the right hint."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from helpers.checks import evaluate
from helpers.checks.nb04 import (
    CATEGORICAL_CASES,
    LOG_SOFTMAX_CASES,
    check_against_policy,
    reference_categorical_log_prob,
    reference_log_softmax,
)


# ------------------------------------------------------------ log_softmax answers
def stable(h, temperature=1.0):
    x = np.asarray(h) / temperature
    x = x - x.max(axis=-1, keepdims=True)
    return x - np.log(np.exp(x).sum(axis=-1, keepdims=True))


def torch_answer(h, temperature=1.0):
    return torch.log_softmax(torch.as_tensor(h) / temperature, dim=-1)


def no_max(h, temperature=1.0):
    x = np.asarray(h) / temperature
    return x - np.log(np.exp(x).sum(axis=-1, keepdims=True))


def naive_log_of_softmax(h, temperature=1.0):
    x = np.asarray(h) / temperature
    e = np.exp(x - x.max(axis=-1, keepdims=True))
    with np.errstate(divide="ignore"):
        return np.log(e / e.sum(axis=-1, keepdims=True))


def wrong_axis(h, temperature=1.0):
    x = np.asarray(h) / temperature
    x = x - x.max(axis=0, keepdims=True)
    return x - np.log(np.exp(x).sum(axis=0, keepdims=True))


def no_keepdims(h, temperature=1.0):
    x = np.asarray(h) / temperature
    x = x - x.max(axis=-1)
    return x - np.log(np.exp(x).sum(axis=-1))


def no_temperature(h, temperature=1.0):
    return stable(h)


def times_temperature(h, temperature=1.0):
    return stable(np.asarray(h) * temperature)


def temperature_after(h, temperature=1.0):
    return stable(h) / temperature


def probabilities(h, temperature=1.0):
    return np.exp(stable(h, temperature))


def shift_only(h, temperature=1.0):
    x = np.asarray(h) / temperature
    return x - x.max(axis=-1, keepdims=True)


def global_max(h, temperature=1.0):
    x = np.asarray(h) / temperature
    x = x - x.max()
    return x - np.log(np.exp(x).sum(axis=-1, keepdims=True))


def column_max(h, temperature=1.0):
    x = np.asarray(h) / temperature
    x = x - x.max(axis=0, keepdims=True)
    return x - np.log(np.exp(x).sum(axis=-1, keepdims=True))


def sum_over_axis_0(h, temperature=1.0):
    x = np.asarray(h) / temperature
    x = x - x.max(axis=-1, keepdims=True)
    return x - np.log(np.exp(x).sum(axis=0, keepdims=True))


def sum_over_everything(h, temperature=1.0):
    x = np.asarray(h) / temperature
    x = x - x.max(axis=-1, keepdims=True)
    return x - np.log(np.exp(x).sum())


def axis_1(h, temperature=1.0):
    x = np.asarray(h) / temperature
    x = x - x.max(axis=1, keepdims=True)
    return x - np.log(np.exp(x).sum(axis=1, keepdims=True))


def in_place(h, temperature=1.0):
    h /= temperature
    h -= h.max(axis=-1, keepdims=True)
    return h - np.log(np.exp(h).sum(axis=-1, keepdims=True))


def as_list(h, temperature=1.0):
    return stable(h, temperature).tolist()


def log10(h, temperature=1.0):
    x = np.asarray(h) / temperature
    x = x - x.max(axis=-1, keepdims=True)
    return x - np.log10(np.exp(x).sum(axis=-1, keepdims=True))


def logaddexp_answer(h, temperature=1.0):
    x = np.asarray(h) / temperature
    return x - np.logaddexp.reduce(x, axis=-1, keepdims=True)


def max_after_temperature(h, temperature=1.0):  # max(h) / T = max(h / T) for T > 0: right
    h = np.asarray(h)
    x = (h - h.max(axis=-1, keepdims=True)) / temperature
    return x - np.log(np.exp(x).sum(axis=-1, keepdims=True))


def float32_answer(h, temperature=1.0):
    return stable(h, temperature).astype(np.float32)


def ls_hint(fn) -> str:
    verdict = evaluate("log_softmax", fn, LOG_SOFTMAX_CASES)
    assert not verdict.passed, "the check accepted a wrong answer"
    return verdict.message


@pytest.mark.parametrize("fn", [reference_log_softmax, stable, torch_answer, logaddexp_answer, max_after_temperature,
                                float32_answer],
                         ids=["reference", "numpy", "torch", "logaddexp", "max-before-T", "float32"])
def test_log_softmax_right_answers_pass(fn):
    assert evaluate("log_softmax", fn, LOG_SOFTMAX_CASES).passed


@pytest.mark.parametrize(
    "wrong, expected",
    [
        (no_max, "subtract the max"),
        (naive_log_of_softmax, "log of a softmax"),
        (wrong_axis, "axis 0"),
        (no_keepdims, "keepdims=True"),
        (no_temperature, "temperature is missing"),
        (times_temperature, "multiplied by the temperature"),
        (temperature_after, "after normalising"),
        (probabilities, "probabilities pi, not their log"),
        (shift_only, "not normalised"),
        (lambda h, temperature=1.0: None, "forget to return"),
        (lambda h, temperature=1.0: stable(h, temperature)[..., :1], "shape"),
        (global_max, "the max of each row"),
        (column_max, "max of each column"),
        (sum_over_axis_0, "sum in log sum exp runs over axis 0"),
        (sum_over_everything, "runs over the whole array"),
        (axis_1, "use axis=-1"),
        (in_place, "changed the h it was given"),
        (as_list, "returned a list"),
        (log10, "np.log10"),
        (lambda h, temperature=1.0: -stable(h, temperature), "sign is flipped"),
    ],
    ids=["no-max", "log-of-softmax", "wrong-axis", "no-keepdims", "no-T", "times-T", "T-after", "probs", "shift-only",
         "none", "shape", "global-max", "column-max", "sum-axis-0", "sum-all", "axis-1", "in-place", "list", "log10",
         "sign"],
)
def test_log_softmax_wrong_answers_get_the_right_hint(wrong, expected):
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        msg = ls_hint(wrong)
    assert expected in msg, msg


def test_a_max_over_the_whole_batch_is_not_called_no_max():
    msg = ls_hint(global_max)
    assert "of each row" in msg and "whole batch" in msg, msg


def test_log_softmax_unfinished_says_not_done_yet():
    def todo(h, temperature=1.0):
        raise NotImplementedError()

    assert "not attempted yet" in ls_hint(todo)


# ------------------------------------------------------------ categorical_log_prob answers
def cat(h, actions, temperature=1.0, *, shift=0, index="rows", log=True, normalise=True, t_mode="divide"):
    h = np.asarray(h, dtype=np.float64)
    t = {"divide": temperature, "missing": 1.0, "times": 1.0 / temperature}[t_mode]
    lp = stable(h, t) if normalise else h / t
    a = (np.asarray(actions) + shift) % h.shape[1]
    out = {"rows": lambda: lp[np.arange(len(a)), a], "fancy": lambda: lp[a], "columns": lambda: lp[:, a]}[index]()
    return out if log else np.exp(out)


def cat_hint(fn) -> str:
    verdict = evaluate("categorical_log_prob", fn, CATEGORICAL_CASES)
    assert not verdict.passed, "the check accepted a wrong answer"
    return verdict.message


def torch_cat(h, actions, temperature=1.0):
    lp = torch.log_softmax(torch.as_tensor(h) / temperature, -1)
    return lp.gather(-1, torch.as_tensor(actions)[:, None]).squeeze(-1)


def take_along(h, actions, temperature=1.0):
    return np.take_along_axis(stable(h, temperature), np.asarray(actions)[:, None], axis=1)[:, 0]


def one_hot(h, actions, temperature=1.0):
    lp = stable(h, temperature)
    return (np.eye(lp.shape[1])[actions] * lp).sum(-1)


@pytest.mark.parametrize("fn", [reference_categorical_log_prob, cat, torch_cat, take_along, one_hot],
                         ids=["reference", "numpy", "torch", "take_along_axis", "one-hot"])
def test_categorical_right_answers_pass(fn):
    assert evaluate("categorical_log_prob", fn, CATEGORICAL_CASES).passed


@pytest.mark.parametrize(
    "kw, expected",
    [
        ({"shift": 1}, "off by one"),
        ({"shift": -1}, "off by one"),
        ({"index": "fancy"}, "index row i with actions[i]"),
        ({"index": "columns"}, "index row i with actions[i]"),
        ({"log": False}, "not log pi(a|s)"),
        ({"normalise": False}, "not a log-probability"),
        ({"t_mode": "missing"}, "temperature is missing"),
        ({"t_mode": "times"}, "multiplied by the temperature"),
    ],
    ids=["plus-one", "minus-one", "lp[actions]", "lp[:, actions]", "prob", "unnormalised", "no-T", "times-T"],
)
def test_categorical_wrong_answers_get_the_right_hint(kw, expected):
    assert expected in cat_hint(lambda h, a, temperature=1.0: cat(h, a, temperature, **kw))


def categorical_in_place(h, actions, temperature=1.0):
    h /= temperature
    return stable(h)[np.arange(len(actions)), actions]


@pytest.mark.parametrize(
    "wrong, expected",
    [
        (lambda h, a, t=1.0: -cat(h, a, t), "sign is flipped"),
        (lambda h, a, t=1.0: stable(h, t).max(-1), "most likely action"),
        (lambda h, a, t=1.0: np.take_along_axis(stable(h, t), np.asarray(a)[:, None], axis=1), "drop the last axis"),
        (lambda h, a, t=1.0: cat(h, a, t).sum(), "do not sum"),
        (categorical_in_place, "changed the h it was given"),
        (lambda h, a, t=1.0: None, "forget to return"),
    ],
    ids=["sign", "greedy", "take-along-axis-2d", "summed", "in-place", "none"],
)
def test_more_categorical_slips_get_their_hint(wrong, expected):
    msg = cat_hint(wrong)
    assert expected in msg, msg


def test_categorical_unstable_answer_gets_the_stability_hint():
    def unstable(h, actions, temperature=1.0):
        x = np.asarray(h) / temperature
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            lp = x - np.log(np.exp(x).sum(-1, keepdims=True))
        return lp[np.arange(len(actions)), actions]

    assert "stable" in cat_hint(unstable)


def test_student_maths_equals_the_trainers_policy():
    assert check_against_policy(reference_categorical_log_prob) < 1e-5
    assert check_against_policy(lambda h, a, t: cat(h, a, t, shift=1)) > 1e-2


def test_square_batch_without_keepdims_gets_the_row_sum_hint():
    """On a square batch the missing keepdims broadcasts silently; the hint says the rows do not sum to 1."""
    square = [c for c in LOG_SOFTMAX_CASES if "square" in (c.__doc__ or "")]
    verdict = evaluate("log_softmax", no_keepdims, square)
    assert not verdict.passed and "does not sum to 1" in verdict.message and "keepdims" in verdict.message
