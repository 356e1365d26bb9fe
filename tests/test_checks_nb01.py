"""The checks of notebook 01 accept the right answers and name the usual wrong ones."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from hint_levels import code_in, fix_in_where, three_levels

from helpers.checks import ExerciseFailed, evaluate, exercise, nb01, whose

LOG_2PI = math.log(2 * math.pi)


def not_done(*args):
    raise NotImplementedError()


# ------------------------------------------------------------------ log-density
def log_prob_right_other_form(a, mu, sigma):
    return -0.5 * torch.log(2 * math.pi * sigma**2) - (a - mu) ** 2 / (2 * sigma**2)


def log_prob_by_torch(a, mu, sigma):
    return torch.distributions.Normal(mu, sigma).log_prob(a)


def log_prob_sqrt_form(a, mu, sigma):
    return -((a - mu) ** 2) / (2 * sigma**2) - torch.log(sigma * math.sqrt(2 * math.pi))


def log_prob_float32(a, mu, sigma):
    return (-0.5 * ((a - mu) / sigma) ** 2 - torch.log(sigma) - 0.5 * math.log(2 * math.pi)).float()


def log_prob_with_np_pi(a, mu, sigma):  # numpy constants are plain numbers: fine
    return -0.5 * ((a - mu) / sigma) ** 2 - torch.log(sigma) - 0.5 * np.log(2 * np.pi)


def log_prob_np_log(a, mu, sigma):  # np.log on the tensor sigma: no gradient
    return -0.5 * ((a - mu) / sigma) ** 2 - np.log(sigma) - 0.5 * np.log(2 * np.pi)


def log_prob_math_log(a, mu, sigma):  # math.log on the tensor sigma
    return -0.5 * ((a - mu) / sigma) ** 2 - math.log(sigma) - 0.5 * math.log(2 * math.pi)


def log_prob_item(a, mu, sigma):  # a loop of .item(): works on the values, not for autograd
    return torch.tensor([[-0.5 * ((x - m) / s) ** 2 - math.log(s) - 0.5 * LOG_2PI
                          for m, s in zip(mu.reshape(-1).tolist(), sigma.reshape(-1).tolist(), strict=True)]
                         for x in a.reshape(-1).tolist()]).reshape(torch.broadcast_shapes(a.shape, mu.shape))


WRONG_LOG_PROBS = {
    "missing 0.5 log(2 pi)": (lambda a, mu, s: -0.5 * ((a - mu) / s) ** 2 - torch.log(s), "0.5*log(2*pi)"),
    "sigma for sigma^2": (
        lambda a, mu, s: -0.5 * (a - mu) ** 2 / s - torch.log(s) - 0.5 * LOG_2PI,
        "divided by sigma, the standard deviation",
    ),
    "sigma used as the variance": (
        lambda a, mu, s: -0.5 * (a - mu) ** 2 / s - 0.5 * torch.log(s) - 0.5 * LOG_2PI,
        "used it as the variance",
    ),
    "sign error in the quadratic": (
        lambda a, mu, s: 0.5 * ((a - mu) / s) ** 2 - torch.log(s) - 0.5 * LOG_2PI,
        "sign error",
    ),
    "whole sign flipped": (
        lambda a, mu, s: 0.5 * ((a - mu) / s) ** 2 + torch.log(s) + 0.5 * LOG_2PI,
        "wrong sign",
    ),
    "the density": (
        lambda a, mu, s: torch.exp(-0.5 * ((a - mu) / s) ** 2) / (s * math.sqrt(2 * math.pi)),
        "not its logarithm",
    ),
    "no 1/2 on the quadratic": (
        lambda a, mu, s: -(((a - mu) / s) ** 2) - torch.log(s) - 0.5 * LOG_2PI,
        "factor 1/2",
    ),
    "missing -log sigma": (lambda a, mu, s: -0.5 * ((a - mu) / s) ** 2 - 0.5 * LOG_2PI, "-log(sigma) term"),
    "log sigma^2": (
        lambda a, mu, s: -0.5 * ((a - mu) / s) ** 2 - torch.log(s**2) - 0.5 * LOG_2PI,
        "subtracts log(sigma**2), twice log(sigma)",
    ),
    "no broadcasting (sum over the batch)": (
        lambda a, mu, s: nb01.reference_log_prob(a, mu, s).sum(),
        "no sum, no mean",
    ),
    "log(2 pi) without the 1/2": (
        lambda a, mu, s: -0.5 * ((a - mu) / s) ** 2 - torch.log(s) - LOG_2PI,
        "its 1/2 is missing",
    ),
    "0.5 log(2 pi sigma)": (
        lambda a, mu, s: -0.5 * ((a - mu) / s) ** 2 - 0.5 * torch.log(2 * math.pi * s),
        "with sigma inside the log as it is",
    ),
    "log(2 pi sigma^2) without the 1/2": (
        lambda a, mu, s: -0.5 * ((a - mu) / s) ** 2 - torch.log(2 * math.pi * s**2),
        "its 1/2 is missing",
    ),
    "distance not squared": (
        lambda a, mu, s: -0.5 * (a - mu) / s**2 - torch.log(s) - 0.5 * LOG_2PI,
        "a - mu is not squared",
    ),
    "brackets around 2 sigma^2": (
        lambda a, mu, s: -((a - mu) ** 2) / 2 * s**2 - torch.log(s) - 0.5 * LOG_2PI,
        "brackets",
    ),
    "divided by sigma^4": (
        lambda a, mu, s: -0.5 * ((a - mu) / s**2) ** 2 - torch.log(s) - 0.5 * LOG_2PI,
        "sigma**4",
    ),
    "a + mu": (
        lambda a, mu, s: -0.5 * ((a + mu) / s) ** 2 - torch.log(s) - 0.5 * LOG_2PI,
        "you squared a + mu",
    ),
    "log(pi) for log(2 pi)": (
        lambda a, mu, s: -0.5 * ((a - mu) / s) ** 2 - torch.log(s) - 0.5 * math.log(math.pi),
        "off by the same amount",
    ),
    "averaged over the batch": (
        lambda a, mu, s: nb01.reference_log_prob(a, mu, s).mean(),
        "no sum, no mean",
    ),
    "None": (lambda a, mu, s: None, "gives back nothing"),
    "np.log on sigma": (log_prob_np_log, "use the torch functions"),
    "math.log on sigma": (log_prob_math_log, "math.log"),
    ".item() in a loop": (log_prob_item, "autograd cannot differentiate"),
    "numpy breaks autograd": (
        lambda a, mu, s: torch.as_tensor(
            -0.5 * ((a.detach().numpy() - mu.detach().numpy()) / s.detach().numpy()) ** 2
            - np.log(s.detach().numpy())
            - 0.5 * LOG_2PI
        ),
        "autograd cannot differentiate",
    ),
}


@pytest.mark.parametrize("fn", [nb01.reference_log_prob, log_prob_right_other_form, log_prob_by_torch,
                                log_prob_sqrt_form, log_prob_float32, log_prob_with_np_pi])
def test_log_prob_accepts_right_answers(fn):
    verdict = evaluate("gaussian_log_prob", fn, nb01.LOG_PROB_CASES)
    assert verdict.passed, verdict.message


@pytest.mark.parametrize("name", list(WRONG_LOG_PROBS))
def test_log_prob_rejects_wrong_answers_with_the_right_hint(name):
    fn, hint = WRONG_LOG_PROBS[name]
    verdict = evaluate("gaussian_log_prob", fn, nb01.LOG_PROB_CASES)
    assert not verdict.passed
    assert hint in verdict.message, verdict.message
    assert "tensor.detach().numpy()" not in verdict.message and "_tensor.py" not in verdict.message, verdict.message


def test_log_prob_returning_none_is_told_it_returned_nothing():
    """None is no number: the hint must not say "you returned one number"."""
    verdict = evaluate("gaussian_log_prob", lambda a, mu, s: None, nb01.LOG_PROB_CASES)
    assert "gives back nothing" in verdict.levels[0] and "one number" not in verdict.message, verdict.message


def test_log_prob_reference_matches_torch_on_a_grid():
    a = torch.linspace(-5, 5, 41, dtype=torch.float64)[:, None]
    mu = torch.tensor([-1.0, 0.0, 2.0], dtype=torch.float64)
    sigma = torch.tensor([0.3, 1.0, 4.0], dtype=torch.float64)
    want = torch.distributions.Normal(mu, sigma).log_prob(a)
    torch.testing.assert_close(nb01.reference_log_prob(a, mu, sigma), want)


# ------------------------------------------------------------------ the score
def score_by_autograd(a, mu, sigma):
    mu = mu.detach().expand(torch.broadcast_shapes(a.shape, mu.shape, sigma.shape)).clone().requires_grad_(True)
    (g,) = torch.autograd.grad(nb01.reference_log_prob(a, mu, sigma).sum(), mu)
    return g


WRONG_SCORES = {
    "missing 1/sigma^2": (lambda a, mu, s: a - mu, "1/sigma**2 factor is missing"),
    "sign flipped": (lambda a, mu, s: (mu - a) / s**2, "sign flipped"),
    "divided by sigma": (lambda a, mu, s: (a - mu) / s, "divided by sigma, the standard deviation"),
    "the log-density": (nb01.reference_log_prob, "log-density itself"),
    "the log-sigma score": (lambda a, mu, s: ((a - mu) / s) ** 2 - 1, "d/d(log sigma)"),
    "a stray 1/2": (lambda a, mu, s: 0.5 * (a - mu) / s**2, "cancels the 1/2"),
    "a string, not numbers": (lambda a, mu, s: "(a - mu) / sigma**2", "gives back text"),
    "a numpy array": (lambda a, mu, s: ((a - mu) / s**2).numpy(), "it returned a numpy array: the next cell stacks it"),
    "a list": (lambda a, mu, s: ((a - mu) / s**2).tolist(), "return a torch tensor"),
    "None": (lambda a, mu, s: None, "gives back nothing"),
    "twice the score": (lambda a, mu, s: 2 * (a - mu) / s**2, "not 2 (a - mu)"),
    "divided by sigma^3": (lambda a, mu, s: (a - mu) / s**3, "you divided by sigma**3"),
    "multiplied by sigma^2": (lambda a, mu, s: (a - mu) * s**2, "you multiplied by sigma**2"),
    "kept the square": (lambda a, mu, s: (a - mu) ** 2 / s**2, "you kept the square"),
    "the quadratic term": (lambda a, mu, s: -((a - mu) ** 2) / (2 * s**2), "quadratic term"),
    "summed over the batch": (lambda a, mu, s: ((a - mu) / s**2).sum(), "has shape ()"),
}


def score_float32(a, mu, sigma):
    return ((a - mu) / sigma**2).float()


@pytest.mark.parametrize("fn", [nb01.reference_score_mu, score_by_autograd, score_float32])
def test_score_accepts_right_answers(fn):
    verdict = evaluate("gaussian_score_mu", fn, nb01.SCORE_CASES)
    assert verdict.passed, verdict.message


@pytest.mark.parametrize("name", list(WRONG_SCORES))
def test_score_rejects_wrong_answers_with_the_right_hint(name):
    fn, hint = WRONG_SCORES[name]
    verdict = evaluate("gaussian_score_mu", fn, nb01.SCORE_CASES)
    assert not verdict.passed
    assert hint in verdict.message, verdict.message


# ------------------------------------------------------------ optimal baseline
def baseline_means(s, r):
    return (s**2 * r).mean() / (s**2).mean()


def baseline_float32(s, r):
    w = s.float() ** 2
    return (w * r.float()).sum() / w.sum()


def baseline_torch_functions(s, r):
    return torch.sum(torch.square(s) * r) / torch.sum(torch.square(s))


WRONG_BASELINES = {
    "E[r]": (lambda s, r: r.mean(), "plain average reward"),
    "unsquared scores": (lambda s, r: (s * r).sum() / s.sum(), "you used the scores themselves"),
    "no denominator (mean)": (lambda s, r: (s**2 * r).mean(), "you returned E[s**2 r]"),
    "no denominator (sum)": (lambda s, r: (s**2 * r).sum(), "you returned sum(s**2 * r)"),
    "absolute scores": (lambda s, r: (s.abs() * r).sum() / s.abs().sum(), "you used their sizes |s|"),
    "swapped fraction": (lambda s, r: (s**2).sum() / (s**2 * r).sum(), "swapped"),
    "one per sample": (lambda s, r: s**2 * r / s**2, "the same baseline for every sample"),
    "a Python float": (lambda s, r: float((s**2 * r).sum() / (s**2).sum()), "it returned a float: the notebook"),
    "a number by .item()": (lambda s, r: ((s**2 * r).sum() / (s**2).sum()).item(), "no .item()"),
    "a numpy number": (lambda s, r: np.average(r.numpy(), weights=s.numpy() ** 2), "it returned a float64"),
    "a tensor of shape (1,)": (lambda s, r: (s**2 * r).sum(0, keepdim=True) / (s**2).sum(), "shape (1,)"),
    "a tensor of shape (1, 1)": (lambda s, r: ((s**2 * r).sum() / (s**2).sum()).reshape(1, 1), "shape (1, 1)"),
    "None": (lambda s, r: None, "gives back nothing"),
    "(s r)^2": (lambda s, r: ((s * r) ** 2).sum() / (s**2).sum(), "you squared the product"),
    "E[s]^2 below": (lambda s, r: (s**2 * r).mean() / s.mean() ** 2, "you used E[s]**2"),
    "mean over sum": (lambda s, r: (s**2 * r).mean() / (s**2).sum(), "you divided a mean, mean(s**2 * r), by a sum"),
}


@pytest.mark.parametrize("fn", [nb01.reference_optimal_baseline, baseline_means, baseline_float32,
                                baseline_torch_functions])
def test_baseline_accepts_right_answers(fn):
    verdict = evaluate("optimal_baseline", fn, nb01.BASELINE_CASES)
    assert verdict.passed, verdict.message


@pytest.mark.parametrize("name", list(WRONG_BASELINES))
def test_baseline_rejects_wrong_answers_with_the_right_hint(name):
    fn, hint = WRONG_BASELINES[name]
    verdict = evaluate("optimal_baseline", fn, nb01.BASELINE_CASES)
    assert not verdict.passed
    assert hint in verdict.message, verdict.message


def test_baseline_cases_tell_b_star_from_mean_reward():
    """The hidden inputs must make b* and E[r] clearly different, or the first slip could pass."""
    for seed, n in [(20, 50), (21, 400)]:
        s, r = nb01._baseline_inputs(seed, n)
        assert abs(float(nb01.reference_optimal_baseline(s, r)) - float(r.mean())) > 0.1


# ------------------------------------------------------------------ hints in three steps
WRONG_ALL = [("gaussian_log_prob", nb01.LOG_PROB_CASES, k, fn) for k, (fn, _) in WRONG_LOG_PROBS.items()] + [
    ("gaussian_score_mu", nb01.SCORE_CASES, k, fn) for k, (fn, _) in WRONG_SCORES.items()] + [
    ("optimal_baseline", nb01.BASELINE_CASES, k, fn) for k, (fn, _) in WRONG_BASELINES.items()]


@pytest.mark.parametrize("name, cases, wrong, fn", WRONG_ALL, ids=[f"{n}: {w}" for n, _, w, _ in WRONG_ALL])
def test_every_wrong_answer_gets_a_hint_in_three_steps_whose_first_holds_no_code(name, cases, wrong, fn):
    """Symptom in words first (no code, no formula), then where, then the fix."""
    verdict = evaluate(name, fn, cases)
    assert not verdict.passed and three_levels(verdict), verdict.levels
    assert code_in(verdict.levels[0], allowed={name}) == [], verdict.levels[0]
    assert fix_in_where(verdict.levels[1]) == [], verdict.levels[1]


# ------------------------------------------------------------------ the machinery
@pytest.mark.parametrize(
    "cases", [nb01.LOG_PROB_CASES, nb01.SCORE_CASES, nb01.BASELINE_CASES], ids=["log_prob", "score", "baseline"]
)
def test_unfinished_exercises_say_not_attempted_and_fall_back(cases, monkeypatch, capsys):
    monkeypatch.delenv("PG_STRICT", raising=False)
    assert "not attempted yet" in evaluate("x", not_done, cases).message


@pytest.mark.parametrize("name", ["gaussian_log_prob", "gaussian_score_mu", "optimal_baseline"])
def test_a_failed_check_falls_back_on_stderr_and_says_whose(name, monkeypatch, capsys):
    """The fallback is announced on stderr (nbgrader: no points) and ``whose`` labels it in later cells."""
    monkeypatch.delenv("PG_STRICT", raising=False)
    got = exercise(name, not_done)
    reference = getattr(nb01, dict(gaussian_log_prob="reference_log_prob", gaussian_score_mu="reference_score_mu",
                                   optimal_baseline="reference_optimal_baseline")[name])
    assert got is reference and whose(got) == "reference" and whose(not_done) == "yours"
    out = capsys.readouterr()
    assert "uses the reference" in out.err and "not attempted" in out.err and out.out == ""


def test_an_unknown_exercise_is_named_with_the_known_ones():
    with pytest.raises(KeyError, match="no exercise named 'gausian_log_prob'.*gaussian_log_prob"):
        exercise("gausian_log_prob", not_done)


def test_strict_mode_raises_on_a_wrong_answer(monkeypatch):
    monkeypatch.setenv("PG_STRICT", "1")
    with pytest.raises(ExerciseFailed, match="plain average reward"):
        exercise("optimal_baseline", lambda s, r: r.mean())


def test_hidden_sigmas_are_never_one():
    """sigma == 1 would hide sigma-for-sigma**2 slips."""
    for seed, shape_a, shape_p in [(0, (8,), ()), (1, (5, 1), (3,)), (3, (6,), ()), (10, (8,), ()), (11, (4, 1), (3,))]:
        _, _, sigma = nb01._inputs(seed, shape_a, shape_p)
        assert torch.all((sigma - 1).abs() > 0.05)
