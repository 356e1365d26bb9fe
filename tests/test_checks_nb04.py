"""Notebook 04's checks accept right answers (numpy, torch, scipy) and reject the usual slips with the right hint."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hint_levels import code_free

from helpers.checks import evaluate
from helpers.checks.nb04 import (
    CATEGORICAL_CASES,
    ENTROPY_CASES,
    LOG_SOFTMAX_CASES,
    check_against_policy,
    reference_categorical_log_prob,
    reference_log_softmax,
    reference_softmax_entropy,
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
        (lambda h, temperature=1.0: None, "no return statement"),
        (lambda h, temperature=1.0: stable(h, temperature)[..., :1], "shape"),
        (global_max, "the max of each row"),
        (column_max, "max of each column"),
        (sum_over_axis_0, "sum in log sum exp runs over axis 0"),
        (sum_over_everything, "runs over the whole array"),
        (axis_1, "use axis=-1"),
        (in_place, "changes the h it was given"),
        (as_list, "returned a list"),
        (log10, "np.log10"),
        (lambda h, temperature=1.0: -stable(h, temperature), "sign is flipped"),
        (lambda h, temperature=1.0: float(stable(h, temperature).sum()), "gives back one number"),
    ],
    ids=["no-max", "log-of-softmax", "wrong-axis", "no-keepdims", "no-T", "times-T", "T-after", "probs", "shift-only",
         "none", "shape", "global-max", "column-max", "sum-axis-0", "sum-all", "axis-1", "in-place", "list", "log10",
         "sign", "one-number"],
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


def actions_in_place(h, actions, temperature=1.0):
    out = stable(h, temperature)[np.arange(len(actions)), actions]
    actions[:] = 0
    return out


@pytest.mark.parametrize(
    "wrong, expected",
    [
        (lambda h, a, t=1.0: -cat(h, a, t), "sign is flipped"),
        (lambda h, a, t=1.0: stable(h, t).max(-1), "most likely action"),
        (lambda h, a, t=1.0: np.take_along_axis(stable(h, t), np.asarray(a)[:, None], axis=1), "drop the last axis"),
        (lambda h, a, t=1.0: cat(h, a, t).sum(), "do not sum"),
        (categorical_in_place, "changes the h it was given"),
        (lambda h, a, t=1.0: None, "no return statement"),
        (actions_in_place, "changes the actions it was given"),
        (lambda h, a, t=1.0: str(cat(h, a, t)), "gives back text"),
    ],
    ids=["sign", "greedy", "take-along-axis-2d", "summed", "in-place", "none", "actions-in-place", "text"],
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


# ------------------------------------------------------------ softmax_entropy answers
def ent(h, temperature=1.0):
    lp = stable(h, temperature)
    return -(np.exp(lp) * lp).sum(axis=-1)


def ent_torch(h, temperature=1.0):
    return torch.distributions.Categorical(logits=torch.as_tensor(h) / temperature).entropy()


def ent_where(h, temperature=1.0):
    x = np.asarray(h) / temperature
    e = np.exp(x - x.max(axis=-1, keepdims=True))
    p = e / e.sum(axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        return -np.where(p > 0, p * np.log(p), 0.0).sum(axis=-1)


def ent_scipy(h, temperature=1.0):
    from scipy.special import softmax
    from scipy.stats import entropy

    return entropy(softmax(np.asarray(h) / temperature, axis=-1), axis=-1)


def ent_logsumexp(h, temperature=1.0):  # H = logsumexp(x) - sum pi x
    x = np.asarray(h) / temperature
    m = x.max(axis=-1, keepdims=True)
    lse = m[..., 0] + np.log(np.exp(x - m).sum(axis=-1))
    p = np.exp(x - m) / np.exp(x - m).sum(axis=-1, keepdims=True)
    return lse - (p * np.where(p > 0, x, 0.0)).sum(axis=-1)


def ent_float32(h, temperature=1.0):
    return ent(np.asarray(h, dtype=np.float32), temperature).astype(np.float32)


def ent_list(h, temperature=1.0):
    out = ent(h, temperature)
    return out.tolist() if out.ndim else float(out)


def ent_hint(fn) -> str:
    verdict = evaluate("softmax_entropy", fn, ENTROPY_CASES)
    assert not verdict.passed, "the check accepted a wrong answer"
    return verdict.message


@pytest.mark.parametrize("fn", [reference_softmax_entropy, ent, ent_torch, ent_where, ent_scipy, ent_logsumexp,
                                ent_float32, ent_list],
                         ids=["reference", "numpy", "torch Categorical", "np.where", "scipy", "logsumexp", "float32",
                              "list or float"])
def test_softmax_entropy_right_answers_pass(fn):
    verdict = evaluate("softmax_entropy", fn, ENTROPY_CASES)
    assert verdict.passed, verdict.message


def naive_probs(h, temperature=1.0):
    x = np.asarray(h) / temperature
    return np.exp(x) / np.exp(x).sum(axis=-1, keepdims=True)


def stable_probs(h, temperature=1.0):
    return np.exp(stable(h, temperature))


def zero_log_zero(h, temperature=1.0):
    p = stable_probs(h, temperature)
    return -(p * np.log(p)).sum(axis=-1)


def naive(h, temperature=1.0):
    p = naive_probs(h, temperature)
    return -(p * np.log(p)).sum(axis=-1)


def naive_nansum(h, temperature=1.0):
    p = naive_probs(h, temperature)
    return -np.nansum(p * np.log(p), axis=-1)


def naive_logsumexp(h, temperature=1.0):
    x = np.asarray(h) / temperature
    lp = x - np.log(np.exp(x).sum(axis=-1, keepdims=True))
    return -(np.exp(lp) * lp).sum(axis=-1)


def batch_max_nansum(h, temperature=1.0):
    x = np.asarray(h) / temperature
    e = np.exp(x - x.max())
    p = e / e.sum(axis=-1, keepdims=True)
    return -np.nansum(p * np.log(p), axis=-1)


def batch_max(h, temperature=1.0):
    x = np.asarray(h) / temperature
    e = np.exp(x - x.max())
    p = e / e.sum(axis=-1, keepdims=True)
    return -np.where(p > 0, p * np.log(np.where(p > 0, p, 1.0)), 0.0).sum(axis=-1)


def log2(h, temperature=1.0):
    p = stable_probs(h, temperature)
    return -np.where(p > 0, p * np.log2(np.where(p > 0, p, 1.0)), 0.0).sum(axis=-1)


def log10_entropy(h, temperature=1.0):
    lp = stable(h, temperature)
    return -(np.exp(lp) * lp / np.log(10)).sum(axis=-1)


def per_action(h, temperature=1.0):
    lp = stable(h, temperature)
    return -np.exp(lp) * lp


def summed_axis_0(h, temperature=1.0):
    lp = stable(h, temperature)
    return -(np.exp(lp) * lp).sum(axis=0)


def summed_everything(h, temperature=1.0):
    lp = stable(h, temperature)
    return -(np.exp(lp) * lp).sum()


def normalised_axis_0(h, temperature=1.0):
    x = np.asarray(h) / temperature
    x = x - x.max(axis=0, keepdims=True)
    lp = x - np.log(np.exp(x).sum(axis=0, keepdims=True))
    return -(np.exp(lp) * lp).sum(axis=-1)


def axis_1(h, temperature=1.0):
    lp = stable(h, temperature)
    return -(np.exp(lp) * lp).sum(axis=1)


def keepdims(h, temperature=1.0):
    lp = stable(h, temperature)
    return -(np.exp(lp) * lp).sum(axis=-1, keepdims=True)


def no_keepdims_softmax(h, temperature=1.0):
    x = np.asarray(h) / temperature
    e = np.exp(x - x.max(axis=-1))
    p = e / e.sum(axis=-1)
    return -(p * np.log(p)).sum(axis=-1)


def mean_over_actions(h, temperature=1.0):
    lp = stable(h, temperature)
    return -(np.exp(lp) * lp).mean(axis=-1)


def log_pi_is_h_over_t(h, temperature=1.0):
    x = np.asarray(h) / temperature
    return -(stable_probs(h, temperature) * x).sum(axis=-1)


def log_pi_is_shifted_h(h, temperature=1.0):
    x = np.asarray(h) / temperature
    return -(stable_probs(h, temperature) * (x - x.max(axis=-1, keepdims=True))).sum(axis=-1)


def unnormalised(h, temperature=1.0):
    x = np.asarray(h) / temperature
    z = x - x.max(axis=-1, keepdims=True)
    return -(np.exp(z) * z).sum(axis=-1)


def ent_in_place(h, temperature=1.0):
    h /= temperature
    return ent(h)


@pytest.mark.parametrize(
    "wrong, expected",
    [
        (log2, "np.log2 gives bits"),
        (log10_entropy, "np.log10"),
        (lambda h, temperature=1.0: -ent(h, temperature), "sign is flipped"),
        (summed_axis_0, "summed over axis 0"),
        (summed_everything, "not over the whole array"),
        (lambda h, temperature=1.0: ent(h), "temperature is missing"),
        (lambda h, temperature=1.0: ent(np.asarray(h) * temperature), "multiplied by the temperature"),
        (zero_log_zero, "0 log 0 = 0"),
        (naive, "0 log 0 = 0"),
        (naive_nansum, "H came out 0 where exp(h / T) overflowed"),
        (lambda h, temperature=1.0: np.nan_to_num(naive(h, temperature)), "H came out 0 where exp(h / T) overflowed"),
        (naive_logsumexp, "exp overflowed"),
        (per_action, "for each action"),
        (stable_probs, "you returned the probabilities pi"),
        (stable, "you returned log pi"),
        (normalised_axis_0, "normalised over axis 0"),
        (batch_max, "one max for the whole batch"),
        (batch_max_nansum, "one max for the whole batch"),
        (axis_1, "use axis=-1"),
        (keepdims, "drop keepdims=True"),
        (no_keepdims_softmax, "keepdims=True"),
        (mean_over_actions, "averaged over the actions"),
        (log_pi_is_h_over_t, "log pi is not h / T:"),
        (log_pi_is_shifted_h, "shifted but not normalised"),
        (unnormalised, "probabilities are not normalised"),
        (ent_in_place, "changes the h it was given"),
        (lambda h, temperature=1.0: None, "no return statement"),
        (lambda h, temperature=1.0: print(ent(h, temperature)), "no return statement"),
        (lambda h, temperature=1.0: np.asarray(ent(h, temperature)).astype(int), "rounds its results"),
    ],
    ids=["log2", "log10", "sign", "sum-axis-0", "sum-all", "no-T", "times-T", "0log0", "naive", "naive-nansum",
         "naive-nan_to_num", "naive-logsumexp", "per-action", "probs", "log-probs", "softmax-axis-0", "batch-max",
         "batch-max-nansum", "axis-1", "keepdims", "softmax-no-keepdims", "mean", "log-pi-h/T", "log-pi-shifted",
         "unnormalised", "in-place", "none", "printed", "integers"],
)
def test_softmax_entropy_wrong_answers_get_the_right_hint(wrong, expected):
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        msg = ent_hint(wrong)
    assert expected in msg, msg


def test_the_naive_entropy_is_named_twice_as_it_is_fixed():
    """Naive: 0 log 0 first; with the zero terms left out by np.where, the overflow that np.where hides."""

    def guarded(h, temperature=1.0):
        p = naive_probs(h, temperature)
        return -np.where(p > 0, p * np.log(p), 0.0).sum(axis=-1)

    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        assert "0 log 0 = 0" in ent_hint(naive)
        assert "H came out 0 where exp(h / T) overflowed" in ent_hint(guarded)


def test_softmax_entropy_unfinished_says_not_done_yet():
    def todo(h, temperature=1.0):
        raise NotImplementedError()

    assert "not attempted yet" in ent_hint(todo)


def test_softmax_entropy_every_slip_has_its_own_hint():
    """Each row of the wrong answers above gets a hint; the hints are not one generic message."""
    hints = set()
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for fn in (log2, log10_entropy, summed_axis_0, summed_everything, zero_log_zero, naive_nansum,
                   naive_logsumexp, per_action, normalised_axis_0, batch_max, keepdims, mean_over_actions,
                   log_pi_is_h_over_t, unnormalised):
            hints.add(ent_hint(fn))
    assert len(hints) == 14


# ------------------------------------------------------------ softmax_entropy: a special case for T = inf
def special_inf(value):
    """An entropy that special-cases T = inf with ``value(h)`` and is right elsewhere."""

    def fn(h, temperature=1.0):
        if np.isinf(temperature):
            return value(np.asarray(h))
        return ent(h, temperature)

    return fn


@pytest.mark.parametrize(
    "wrong, expected",
    [
        (special_inf(lambda h: np.log(h.shape[-1])), "one number for the whole batch"),
        (special_inf(lambda h: np.log(len(h))), "counts the states"),
        (special_inf(lambda h: np.full(h.shape[:-1], np.log(h.shape[0]))), "counts the states"),
        (special_inf(lambda h: np.full(h.shape[:-1], np.log(2))), "assumes two actions"),
        (special_inf(lambda h: np.zeros(h.shape[:-1])), "entropy of a greedy policy"),
    ],
    ids=["scalar-log-A", "log-len-h", "log-B-per-state", "log-2", "zero"],
)
def test_a_special_case_for_infinite_temperature_gets_its_own_hint(wrong, expected):
    msg = ent_hint(wrong)
    assert expected in msg, msg


def test_a_right_special_case_for_infinite_temperature_passes():
    right = special_inf(lambda h: np.full(h.shape[:-1], np.log(h.shape[-1])))
    assert evaluate("softmax_entropy", right, ENTROPY_CASES).passed


# ------------------------------------------------------------ hints in three steps
@pytest.mark.parametrize("text, free", [
    ("the answer holds the probabilities themselves, not their logarithms", True),
    ("log_softmax changed the preferences it was given", True),
    ("use np.log", False), ("x = h / T", False), ("pick `lp`", False), ("lp[rows, actions]", False),
    ("sum(s**2)", False), ("torch.log_softmax", False), ("a list [1, 2]", False),
])
def test_the_code_free_predicate_can_fail(text, free):
    assert code_free(text) is free


def _wrong_answers(test_fn) -> list:
    """The ``(wrong function, words of its hint)`` rows of a parametrized test above."""
    return list(test_fn.pytestmark[0].args[1])


def _categorical_wrong() -> list:
    rows = [(lambda h, a, temperature=1.0, kw=kw: cat(h, a, temperature, **kw), words)
            for kw, words in _wrong_answers(test_categorical_wrong_answers_get_the_right_hint)]
    return rows + _wrong_answers(test_more_categorical_slips_get_their_hint)


ALL_WRONG = (
    [("log_softmax", LOG_SOFTMAX_CASES, fn, words)
     for fn, words in _wrong_answers(test_log_softmax_wrong_answers_get_the_right_hint)]
    + [("categorical_log_prob", CATEGORICAL_CASES, fn, words) for fn, words in _categorical_wrong()]
    + [("softmax_entropy", ENTROPY_CASES, fn, words)
       for fn, words in _wrong_answers(test_softmax_entropy_wrong_answers_get_the_right_hint)
       + _wrong_answers(test_a_special_case_for_infinite_temperature_gets_its_own_hint)]
)


@pytest.mark.parametrize("name, cases, wrong, words", ALL_WRONG,
                         ids=[f"{name}-{i}-{words}" for i, (name, _, _, words) in enumerate(ALL_WRONG)])
def test_every_hint_has_three_steps_and_a_first_step_in_words(name, cases, wrong, words):
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        verdict = evaluate(name, wrong, cases)
    assert not verdict.passed
    assert len(verdict.levels) == 3, verdict.levels
    symptom, where, fix = verdict.levels
    assert code_free(symptom), f"the first step holds code or a formula: {symptom!r}"
    assert all(step.strip() for step in verdict.levels)
    assert words in verdict.message, verdict.message  # the hint still names the mistake, in one of its steps


@pytest.mark.parametrize("name, cases", [("log_softmax", LOG_SOFTMAX_CASES),
                                         ("categorical_log_prob", CATEGORICAL_CASES),
                                         ("softmax_entropy", ENTROPY_CASES)])
def test_different_mistakes_get_different_first_steps(name, cases):
    """One first step per distinct mistake: where the words that name it (the rows' expected words) differ, so do the
    symptoms (rows that name the same mistake, such as both off-by-one shifts, share one)."""
    by_words: dict[str, set[str]] = {}
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for n, cs, wrong, words in ALL_WRONG:
            if n == name:
                by_words.setdefault(words, set()).add(evaluate(n, wrong, cs).levels[0])
    assert all(len(s) == 1 for s in by_words.values()), by_words  # one mistake, one first step
    symptoms = [next(iter(s)) for s in by_words.values()]
    assert len(set(symptoms)) == len(symptoms), sorted(symptoms)


def test_a_failing_check_shows_one_more_step_each_run(monkeypatch, capsys):
    """exercise(): the symptom at the first failed run, then where, then the fix (the steps of this module's hints)."""
    from helpers.checks import _FAILED_RUNS, exercise

    monkeypatch.delenv("PG_STRICT", raising=False)
    monkeypatch.delenv("NBGRADER_EXECUTION", raising=False)
    _FAILED_RUNS.clear()
    levels = evaluate("log_softmax", probabilities, LOG_SOFTMAX_CASES).levels
    shown = []
    for _ in range(3):
        exercise("log_softmax", probabilities)
        shown.append(capsys.readouterr().err)
    assert levels[0] in shown[0] and levels[1] not in shown[0]
    assert levels[1] in shown[1] and levels[2] not in shown[1]
    assert levels[2] in shown[2]
