"""The checks of notebook 03's exercises accept right answers and reject the usual slips, with the right hint."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from helpers.checks import evaluate
from helpers.checks.nb03 import (
    PENALTY_CASES,
    SQUASH_CASES,
    reference_penalised_reward,
    reference_squashed_log_prob,
)

LOG2 = math.log(2.0)


def hint(fn, cases, name="fn") -> str:
    verdict = evaluate(name, fn, cases)
    assert not verdict.passed, "the check accepted a wrong answer"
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
        (lambda u, lp, b: lp, "correction is missing"),
        (lambda u, lp, b: lp + math.log(b) + 2.0 * (LOG2 - u - F.softplus(-2.0 * u)), "wrong sign"),
        (lambda u, lp, b: lp - 2.0 * (LOG2 - u - F.softplus(-2.0 * u)), "subtract log B as well"),
        (lambda u, lp, b: lp + math.log(b) - 2.0 * (LOG2 - u - F.softplus(-2.0 * u)), "log B has the wrong sign"),
        (lambda u, lp, b: lp - math.log(b) - torch.log(1 - torch.tanh(u)), "squared"),
        (lambda u, lp, b: lp - torch.log(b * (1 - torch.tanh(u) ** 2)), "stable form"),
        (lambda u, lp, b: lp - torch.log1p(-torch.tanh(u) ** 2) - math.log(b), "stable form"),
        (lambda u, lp, b: lp - torch.log(b * (1 - torch.tanh(u) ** 2) + 1e-6), "epsilon"),
        (lambda u, lp, b: lp - torch.log(b * (1 - torch.tanh(u) ** 2)).clamp(min=-20.0), "epsilon"),
        (lambda u, lp, b: (lp - math.log(b) - 2.0 * (LOG2 - u - F.softplus(-2.0 * u))).sum(), "elementwise"),
        (lambda u, lp, b: torch.as_tensor(stable(u, lp, b).detach().numpy()), "gradient is lost"),
        (lambda u, lp, b: stable(u, lp.detach(), b), "gradient is lost"),
        (lambda u, lp, b: None, "returned None"),
        (lambda u, lp, b: lp - math.log(b) - torch.log(4 * torch.exp(-2 * u) / (1 + torch.exp(-2 * u)) ** 2),
         "as it stands: for u < -22 the square"),
        (lambda u, lp, b: lp - math.log(b) - torch.log(4 * torch.exp(2 * u) / (1 + torch.exp(2 * u)) ** 2),
         "as it stands: for u > 22 the square"),
        (lambda u, lp, b: lp - math.log(b) - (math.log(4) - 2 * u - 2 * torch.log(1 + torch.exp(-2 * u))),
         "log(1 + exp(-2u)) overflows"),
        (lambda u, lp, b: lp - math.log(b) - (math.log(4) - 2 * u - 2 * torch.log1p(torch.exp(-2 * u))),
         "log(1 + exp(-2u)) overflows"),
        (lambda u, lp, b: lp - math.log(b) - 2.0 * (LOG2 - u - F.softplus(2.0 * u)), "with the minus"),
        (lambda u, lp, b: lp - math.log(b) - (LOG2 - u - F.softplus(-2.0 * u)), "multiplies all three terms"),
        (lambda u, lp, b: lp - math.log(b) - (2.0 * (LOG2 - u) - F.softplus(-2.0 * u)), "softplus(-2u) too"),
        (lambda u, lp, b: lp - math.log(b) - torch.log(1 - (b * torch.tanh(u)) ** 2), "not the action"),
        (lambda u, lp, b: lp - torch.log(b) - 2.0 * (LOG2 - u - F.softplus(-2.0 * u)), "math.log(bound)"),
        (lambda u, lp, b: lp - math.log(b) - 2.0 * torch.log(1 - torch.tanh(u) ** 2) / 2, "rounds to exactly 1"),
    ],
    ids=["missing", "sign", "no-logB", "logB-sign", "one-minus-tanh", "unstable-log", "unstable-log1p", "epsilon",
         "clamp", "summed", "numpy", "detached", "none", "literal-identity", "literal-mirrored", "log-1-plus-exp",
         "log1p-exp", "softplus-sign", "no-factor-2", "half-factor-2", "tanh-of-action", "torch-log-of-float",
         "tanh-rounds"],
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
        (lambda r, i, c: r + c * i["force"] ** 2, "penalty was added"),
        (lambda r, i, c: r - c * abs(i["force"]), "you used |F|"),
        (lambda r, i, c: r - c * i["requested_force"] ** 2, "requested_force"),
        (lambda r, i, c: r - c * i["force"], "not squared"),
        (lambda r, i, c: r - (c * i["force"]) ** 2, "coefficient is squared"),
        (lambda r, i, c: -c * i["force"] ** 2, "penalty alone"),
        (lambda r, i, c: r, "missing its penalty"),
        (lambda r, i, c: i.pop("force") and r, "changed the info"),
        (lambda r, i, c: [r - c * i["force"] ** 2] * 2, "one number"),
        (lambda r, i, c: None, "returned None"),
        (lambda r, i, c: np.array([r - c * i["force"] ** 2]), "an array of shape (1,): return one number"),
        (lambda r, i, c: [r - c * i["force"] ** 2], "a list of shape (1,): return one number"),
        (lambda r, i, c: torch.tensor([r - c * i["force"] ** 2]), "a tensor of shape (1,)"),
        (lambda r, i, c: r - c * np.atleast_1d(i["force"]) ** 2, "an array of shape (1,)"),
        (lambda r, i, c: c * i["force"] ** 2 - r, "not c F^2 - r"),
        (lambda r, i, c: r * (1 - c * i["force"] ** 2), "not multiplied"),
        (lambda r, i, c: r - c * i["force"] * 2, "F * 2 doubles"),
        (lambda r, i, c: r - i["force"] ** 2 / c, "does not divide"),
        (lambda r, i, c: r - c * i["action"] ** 2, "no key 'action'"),
        (lambda r, i, c: r - c * i["force"] ^ 2, "bitwise XOR"),
        (lambda r, i, c: r - c * i["force"] ** 2 > 0, "returned a bool"),
        (lambda r, i, c: f"{r - c * i['force'] ** 2:.3f}", "one number, got str"),
    ],
    ids=["added", "abs", "requested", "linear", "coef-squared", "alone", "no-penalty", "mutates", "list", "none",
         "one-element-array", "one-element-list", "one-element-tensor", "atleast_1d", "flipped", "multiplied",
         "times-two", "divided", "wrong-key", "xor", "bool", "string"],
)
def test_penalty_rejects_slips_with_the_right_hint(wrong, expected):
    assert expected in hint(wrong, PENALTY_CASES)


def test_penalty_two_slips_at_once_are_rejected():
    # requested force AND |F|: the first case that catches it names |F|; fixing that leaves the requested force
    assert "you used |F|" in hint(lambda r, i, c: r - c * abs(i["requested_force"]), PENALTY_CASES)
