"""The checks of notebook 03's exercises accept right answers and reject the usual slips, with the right hint.

Every hint has three steps (``helpers.checks.Hint``), and the first, the symptom, holds no code and no formula.
"""

from __future__ import annotations

import contextlib
import io
import math

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from hint_levels import code_free, fix_in_where

import helpers.checks as checks
from helpers.checks import evaluate
from helpers.checks.nb03 import (
    PENALTY_CASES,
    SQUASH_CASES,
    reference_penalised_reward,
    reference_squashed_log_prob,
)

LOG2 = math.log(2.0)


@pytest.mark.parametrize("text, free", [
    ("the penalty raises the reward: a cost must lower it", True),
    ("charges its square, as eq. (3.3) says", True),
    ("use `math.log`", False), ("r = 1 - c F", False), ("np.log of it", False), ("torch.tanh rounds", False),
    ("info['force']", False), ("x[0] is wrong", False), ("F ** 2", False), ("tanh(u)^2", False),
])
def test_the_code_free_predicate_can_fail(text, free):
    assert code_free(text) is free


def hint(fn, cases, name="fn") -> str:
    """The whole hint of a wrong answer; checks first that it comes in three steps, the first free of code."""
    verdict = evaluate(name, fn, cases)
    assert not verdict.passed, "the check accepted a wrong answer"
    if "not attempted" not in verdict.message:
        assert len(verdict.levels) == 3, f"not a hint in three steps: {verdict.message}"
        assert all(level.strip() for level in verdict.levels)
        assert code_free(verdict.levels[0]), f"the first step holds code or a formula: {verdict.levels[0]}"
        assert verdict.levels[0] not in verdict.levels[1:], "two steps say the same"
        assert fix_in_where(verdict.levels[1]) == [], f"the second step gives the fix: {verdict.levels[1]}"
    return verdict.message


# ------------------------------------------------------------ squashed_log_prob
def stable(u, lp, bound):
    return lp - math.log(bound) - 2.0 * (LOG2 - u - F.softplus(-2.0 * u))


def stable_abs(u, lp, bound):  # the same, written with |u| (symmetric): also right
    return lp - math.log(bound) - 2.0 * (LOG2 - u.abs() - F.softplus(-2.0 * u.abs()))


def via_torch_transforms(u, lp, bound):  # torch's own TanhTransform: right and stable
    t = torch.distributions.transforms
    tr = t.ComposeTransform([t.TanhTransform(), t.AffineTransform(0.0, bound)])
    return lp - tr.log_abs_det_jacobian(u, tr(u))


def stable_mirrored(u, lp, bound):  # log(1 - tanh^2) = 2 (log 2 + u - softplus(2u)): also stable
    return lp - math.log(bound) - 2.0 * (LOG2 + u - F.softplus(2.0 * u))


def log_cosh(u, lp, bound):  # 1 - tanh^2 = 1 / cosh^2: finite while cosh(u) is (|u| < 89 in float32)
    return lp - math.log(bound) + 2.0 * torch.log(torch.cosh(u))


def float32_result(u, lp, bound):
    return stable(u, lp, bound).float()


def with_numpy_log_of_bound(u, lp, bound):  # np.log of a plain float is a plain number: fine
    return lp - np.log(bound) - 2.0 * (LOG2 - u - F.softplus(-2.0 * u))


@pytest.mark.parametrize("fn", [reference_squashed_log_prob, stable, stable_abs, via_torch_transforms,
                                stable_mirrored, log_cosh, float32_result, with_numpy_log_of_bound])
def test_squash_accepts_right_answers(fn):
    assert evaluate("squashed_log_prob", fn, SQUASH_CASES).passed


@pytest.mark.parametrize(
    "wrong, expected",
    [
        (lambda u, lp, b: lp, "leaves it as it was"),
        (lambda u, lp, b: lp + math.log(b) + 2.0 * (LOG2 - u - F.softplus(-2.0 * u)), "goes the wrong way"),
        (lambda u, lp, b: lp - 2.0 * (LOG2 - u - F.softplus(-2.0 * u)), "the log B term is missing"),
        (lambda u, lp, b: lp + math.log(b) - 2.0 * (LOG2 - u - F.softplus(-2.0 * u)), "enters with the wrong sign"),
        (lambda u, lp, b: lp - math.log(b) - torch.log(1 - torch.tanh(u)), "squared"),
        (lambda u, lp, b: lp - torch.log(b * (1 - torch.tanh(u) ** 2)), "rounds to exactly 1"),
        (lambda u, lp, b: lp - torch.log1p(-torch.tanh(u) ** 2) - math.log(b), "rounds to exactly 1"),
        (lambda u, lp, b: lp - torch.log(b * (1 - torch.tanh(u) ** 2) + 1e-6), "epsilon"),
        (lambda u, lp, b: lp - torch.log(b * (1 - torch.tanh(u) ** 2)).clamp(min=-20.0), "epsilon"),
        (lambda u, lp, b: (lp - math.log(b) - 2.0 * (LOG2 - u - F.softplus(-2.0 * u))).sum(), "nothing sums them"),
        (lambda u, lp, b: torch.as_tensor(stable(u, lp, b).detach().numpy()), "no gradient flows back"),
        (lambda u, lp, b: stable(u, lp.detach(), b), "no gradient flows back"),
        (lambda u, lp, b: None, "gives back nothing"),
        (lambda u, lp, b: lp - math.log(b) - torch.log(4 * torch.exp(-2 * u) / (1 + torch.exp(-2 * u)) ** 2),
         "as it stands: for u < -22 the square"),
        (lambda u, lp, b: lp - math.log(b) - torch.log(4 * torch.exp(2 * u) / (1 + torch.exp(2 * u)) ** 2),
         "as it stands: for u > 22 the square"),
        (lambda u, lp, b: lp - math.log(b) - (math.log(4) - 2 * u - 2 * torch.log(1 + torch.exp(-2 * u))),
         "log(1 + exp(-2u)) overflows"),
        (lambda u, lp, b: lp - math.log(b) - (math.log(4) - 2 * u - 2 * torch.log1p(torch.exp(-2 * u))),
         "log(1 + exp(-2u)) overflows"),
        (lambda u, lp, b: lp - math.log(b) - 2.0 * (LOG2 - u - F.softplus(2.0 * u)), "gives softplus(-2u)"),
        (lambda u, lp, b: lp - math.log(b) - (LOG2 - u - F.softplus(-2.0 * u)), "missing from all three terms"),
        (lambda u, lp, b: lp - math.log(b) - (2.0 * (LOG2 - u) - F.softplus(-2.0 * u)), "but not softplus(-2u)"),
        (lambda u, lp, b: lp - math.log(b) - torch.log(1 - (b * torch.tanh(u)) ** 2), "not bound * tanh(u)"),
        (lambda u, lp, b: lp - math.log(b) - torch.log(1 - torch.tanh(u) ** 2 + 1e-6), "epsilon"),
        (lambda u, lp, b: lp - math.log(b) - 2.0 * (LOG2 - u - F.softplus(-2.0 * u)) + 0.1, "squashed action"),
        (lambda u, lp, b: lp - math.log(b) - 2.0 * (LOG2 - u - F.softplus(-2.0 * u)) + math.log(b)
         - math.log(2 * b), "log(2B)"),
        (lambda u, lp, b: lp - b * (1 - torch.tanh(u) ** 2), "not its log"),
        (lambda u, lp, b: lp - torch.log(b) - 2.0 * (LOG2 - u - F.softplus(-2.0 * u)), "math.log(bound)"),
        (lambda u, lp, b: lp - math.log(b) - 2.0 * torch.log(1 - torch.tanh(u) ** 2) / 2, "rounds to exactly 1"),
    ],
    ids=["missing", "sign", "no-logB", "logB-sign", "one-minus-tanh", "unstable-log", "unstable-log1p", "epsilon",
         "clamp", "summed", "numpy", "detached", "none", "literal-identity", "literal-mirrored", "log-1-plus-exp",
         "log1p-exp", "softplus-sign", "no-factor-2", "half-factor-2", "tanh-of-action", "epsilon-in-stable-log",
         "offset", "log-2B", "jacobian-without-log", "torch-log-of-float", "tanh-rounds"],
)
def test_squash_rejects_slips_with_the_right_hint(wrong, expected):
    assert expected in hint(wrong, SQUASH_CASES)


def test_squash_not_done_yet():
    def todo(u, lp, b):
        raise NotImplementedError()

    assert "not attempted yet" in hint(todo, SQUASH_CASES)


def test_reference_matches_transformed_distribution():
    """log pi(a) by torch's TransformedDistribution(Normal, [Tanh, Affine(0, B)]) on u of moderate size."""
    t = torch.distributions
    base = t.Normal(torch.tensor(0.3, dtype=torch.float64), torch.tensor(1.7, dtype=torch.float64))
    for bound in (0.5, 1.0, 10.0):
        dist = t.TransformedDistribution(base, [t.transforms.TanhTransform(), t.transforms.AffineTransform(0.0, bound)])
        u = torch.linspace(-4, 4, 41, dtype=torch.float64)
        a = bound * torch.tanh(u)
        torch.testing.assert_close(reference_squashed_log_prob(u, base.log_prob(u), bound), dist.log_prob(a))


# ------------------------------------------------------------- penalised_reward
def right(reward, info, coef):
    return reward - coef * info["force"] ** 2


def right_numpy(reward, info, coef):
    return np.float64(reward) - coef * np.square(info["force"])


def right_0d_array(reward, info, coef):
    return np.asarray(reward - coef * info["force"] ** 2)


def right_0d_tensor(reward, info, coef):
    return torch.tensor(reward) - coef * torch.tensor(info["force"]) ** 2


def right_float32(reward, info, coef):
    return np.float32(reward - coef * info["force"] * info["force"])


@pytest.mark.parametrize("fn", [reference_penalised_reward, right, right_numpy, right_0d_array, right_0d_tensor,
                                right_float32])
def test_penalty_accepts_right_answers(fn):
    assert evaluate("penalised_reward", fn, PENALTY_CASES).passed


@pytest.mark.parametrize(
    "wrong, expected",
    [
        (lambda r, i, c: r + c * i["force"] ** 2, "the penalty raises the reward"),
        (lambda r, i, c: r - c * abs(i["force"]), "in proportion to the force"),
        (lambda r, i, c: r - c * i["requested_force"] ** 2, "asked for, not the force the actuator applied"),
        (lambda r, i, c: r - c * i["force"], "changes sign with the force"),
        (lambda r, i, c: r - (c * i["force"]) ** 2, "coefficient is squared"),
        (lambda r, i, c: -c * i["force"] ** 2, "penalty alone"),
        (lambda r, i, c: c * i["force"] ** 2, "the survival reward is missing"),
        (lambda r, i, c: r, "the penalty is missing"),
        (lambda r, i, c: i.pop("force") and r, "changes the info it was given"),
        (lambda r, i, c: [r - c * i["force"] ** 2] * 2, "one number"),
        (lambda r, i, c: None, "gives back nothing"),
        (lambda r, i, c: np.array([r - c * i["force"] ** 2]), "has shape (1,), expected ()"),
        (lambda r, i, c: [r - c * i["force"] ** 2], "gives back a Python list"),
        (lambda r, i, c: torch.tensor([r - c * i["force"] ** 2]), "has shape (1,), expected ()"),
        (lambda r, i, c: r - c * np.atleast_1d(i["force"]) ** 2, "has shape (1,), expected ()"),
        (lambda r, i, c: c * i["force"] ** 2 - r, "swapped signs"),
        (lambda r, i, c: r * (1 - c * i["force"] ** 2), "scales the reward"),
        (lambda r, i, c: 1 - c * i["force"] ** 2, "right only when the survival reward is one"),
        (lambda r, i, c: 1.0 * (1 - c * i["force"] ** 2), "right only when the survival reward is one"),
        (lambda r, i, c: r - c * i["force"] * 2, "doubled, not squared"),
        (lambda r, i, c: r - i["force"] ** 2 / c, "divides the square"),
        (lambda r, i, c: r - c * i["force"] ** 2 - 0.01, "not the one of eq. (3.3)"),
        (lambda r, i, c: r - c * i["action"] ** 2, "no key 'action'"),
        (lambda r, i, c: r - c * i["force"] ^ 2, "bitwise XOR"),
        (lambda r, i, c: r - c * i["force"] ** 2 > 0, "returned a bool"),
        (lambda r, i, c: f"{r - c * i['force'] ** 2:.3f}", "gives back text"),
    ],
    ids=["added", "abs", "requested", "linear", "coef-squared", "alone", "alone-plus", "no-penalty", "mutates",
         "list", "none", "one-element-array", "one-element-list", "one-element-tensor", "atleast_1d", "flipped",
         "multiplied", "reward-taken-as-1", "reward-taken-as-1.0", "times-two", "divided", "offset", "wrong-key",
         "xor", "bool", "string"],
)
def test_penalty_rejects_slips_with_the_right_hint(wrong, expected):
    assert expected in hint(wrong, PENALTY_CASES)


def test_penalty_two_slips_at_once_are_rejected():
    # requested force AND |F|: the first case that catches it names |F|; fixing that leaves the requested force
    assert "in proportion to the force" in hint(lambda r, i, c: r - c * abs(i["requested_force"]), PENALTY_CASES)


def test_the_reward_taken_as_one_and_the_multiplied_penalty_get_different_hints():
    """Where 1 - c F^2 = 0 the two slips coincide; another case tells them apart, each with its own hint."""
    as_one = hint(lambda r, i, c: 1.0 - c * i["force"] ** 2, PENALTY_CASES)
    multiplied = hint(lambda r, i, c: r * (1.0 - c * i["force"] ** 2), PENALTY_CASES)
    assert "survival reward is one" in as_one and "scales the reward" not in as_one
    assert "scales the reward" in multiplied and "survival reward is one" not in multiplied


@pytest.mark.parametrize("name, wrong", [
    ("squashed_log_prob", lambda u, lp, b: lp),
    ("penalised_reward", lambda r, i, c: r + c * i["force"] ** 2),
])
def test_a_failing_check_shows_one_more_step_at_each_run(name, wrong, monkeypatch):
    """First run: the symptom alone; second: and where; third: and the fix. Under nbgrader: all three at once."""
    monkeypatch.delenv("PG_STRICT", raising=False)
    monkeypatch.delenv("NBGRADER_EXECUTION", raising=False)
    monkeypatch.setattr(checks, "_FAILED_RUNS", {})
    levels = evaluate(name, wrong, checks.lookup(name)[1]).levels

    def shown() -> str:
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            checks.exercise(name, wrong)
        return err.getvalue()

    runs = [shown() for _ in range(3)]
    for k, text in enumerate(runs):
        for i, level in enumerate(levels):
            assert (level in text) is (i <= k), f"run {k + 1}, step {i + 1}"
    monkeypatch.setenv("NBGRADER_EXECUTION", "autograde")
    assert all(level in shown() for level in levels)
