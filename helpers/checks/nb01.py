"""Hidden cases of notebook 01 (policy-gradient theory).

Three exercises, each with a reference and a list of cases:

* ``gaussian_log_prob(a, mu, sigma)``: ``log N(a; mu, sigma^2)``, checked
  against ``torch.distributions.Normal(mu, sigma).log_prob(a)``;
* ``gaussian_score_mu(a, mu, sigma)``: ``d/dmu log N = (a - mu) / sigma^2``;
* ``optimal_baseline(scores, rewards)``: ``b* = E[s^2 r] / E[s^2]``.

When an answer is wrong, the case recognises the usual slips (a missing
``0.5*log(2*pi)``, ``sigma`` for ``sigma^2``, a sign, the density for its log,
``E[r]`` for ``b*``...) by recomputing them, and names the slip in one line.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import torch

from helpers.checks import Case, compare
from helpers.checks import as_array as _array

HALF_LOG_2PI = 0.5 * math.log(2 * math.pi)


# ------------------------------------------------------------------ references
def reference_log_prob(a: torch.Tensor, mu: torch.Tensor, sigma: torch.Tensor) -> torch.Tensor:
    """``log N(a; mu, sigma^2) = -(a - mu)^2 / (2 sigma^2) - log sigma - 0.5 log(2 pi)``, broadcast."""
    a, mu, sigma = (torch.as_tensor(x, dtype=torch.float64) if not torch.is_tensor(x) else x for x in (a, mu, sigma))
    return -0.5 * ((a - mu) / sigma) ** 2 - torch.log(sigma) - HALF_LOG_2PI


def reference_score_mu(a: torch.Tensor, mu: torch.Tensor, sigma: torch.Tensor) -> torch.Tensor:
    """``d/dmu log N(a; mu, sigma^2) = (a - mu) / sigma^2``, broadcast."""
    return (a - mu) / sigma**2


def reference_optimal_baseline(scores: torch.Tensor, rewards: torch.Tensor) -> torch.Tensor:
    """The variance-minimising constant baseline from samples, ``sum(s^2 r) / sum(s^2)`` (a 0-d tensor)."""
    w = scores**2
    return (w * rewards).sum() / w.sum()


# ------------------------------------------------------------------ utilities
def _diagnose(got: object, want: np.ndarray, slips: dict[str, np.ndarray], what: str) -> str | None:
    """``None`` if ``got`` equals ``want``; else the hint of the slip it equals, else a generic hint."""
    hint = compare(got, want, what)
    if hint is None:
        return None
    arr = _array(got)
    if arr is not None and arr.shape == want.shape and np.all(np.isfinite(arr)):
        for slip, value in slips.items():
            if np.allclose(arr, value, atol=1e-6, rtol=1e-5):
                return slip
    return hint


def _inputs(seed: int, shape_a: tuple[int, ...], shape_p: tuple[int, ...]) -> tuple[torch.Tensor, ...]:
    g = torch.Generator().manual_seed(seed)
    a = 3.0 * torch.randn(shape_a, generator=g, dtype=torch.float64)
    mu = torch.randn(shape_p, generator=g, dtype=torch.float64)
    sigma = 0.4 + 2.5 * torch.rand(shape_p, generator=g, dtype=torch.float64)  # never 1: sigma != sigma^2
    return a, mu, sigma


# ------------------------------------------------------------ 1. log-density
def _log_prob_slips(a: torch.Tensor, mu: torch.Tensor, sigma: torch.Tensor) -> dict[str, np.ndarray]:
    ref = reference_log_prob(a, mu, sigma)
    quad = 0.5 * ((a - mu) / sigma) ** 2
    slips = {
        "the normalising constant is missing: subtract 0.5*log(2*pi) = 0.919": ref + HALF_LOG_2PI,
        "sign error in the quadratic term: it is -(a - mu)**2 / (2 sigma**2), the log-density falls away "
        "from mu": ref + 2 * quad,
        "the whole expression has the wrong sign: log N = -(a - mu)**2/(2 sigma**2) - log(sigma) - "
        "0.5*log(2*pi)": -ref,
        "this is the density N(a; mu, sigma), not its logarithm: return the log-density": torch.exp(ref),
        "divide the squared distance by sigma**2 (the variance), not by sigma": ref + quad - quad * sigma,
        "sigma is the standard deviation, but you used it as the variance: (a - mu)**2 / sigma and "
        "0.5*log(sigma)": ref + quad - quad * sigma + 0.5 * torch.log(sigma),
        "the quadratic term needs its factor 1/2: -(a - mu)**2 / (2 sigma**2)": ref - quad,
        "the -log(sigma) term of the normaliser is missing": ref + torch.log(sigma),
        "the normaliser is -log(sigma) (= -0.5*log(sigma**2)), not -log(sigma**2)": ref - torch.log(sigma),
        "the -log(sigma) term has the wrong sign": ref + 2 * torch.log(sigma),
    }
    return {k: v.detach().numpy() for k, v in slips.items()}


def _log_prob_against_normal(seed: int, shape_a: tuple[int, ...], shape_p: tuple[int, ...], what: str) -> Case:
    def case(fn: Callable[..., torch.Tensor]) -> str | None:
        a, mu, sigma = _inputs(seed, shape_a, shape_p)
        want = torch.distributions.Normal(mu, sigma).log_prob(a).numpy()
        got = fn(a.clone(), mu.clone(), sigma.clone())
        return _diagnose(got, want, _log_prob_slips(a, mu, sigma), what)

    return case


def _log_prob_is_differentiable(fn: Callable[..., torch.Tensor]) -> str | None:
    a, mu, sigma = _inputs(3, (6,), ())
    mu.requires_grad_(True)
    sigma.requires_grad_(True)
    out = fn(a, mu, sigma)
    if not isinstance(out, torch.Tensor) or not out.requires_grad:
        return (
            "autograd cannot differentiate your result with respect to mu and sigma: use torch operations "
            "(torch.log, **, /), not numpy or math.log on tensors, and do not call .item() or .detach()"
        )
    g_mu, g_sigma = torch.autograd.grad(out.sum(), (mu, sigma), allow_unused=True)
    if g_mu is None or g_sigma is None:
        return "your result does not depend on both mu and sigma"
    mu2, sigma2 = mu.detach().clone().requires_grad_(True), sigma.detach().clone().requires_grad_(True)
    r_mu, r_sigma = torch.autograd.grad(reference_log_prob(a, mu2, sigma2).sum(), (mu2, sigma2))
    return compare(g_mu, r_mu.numpy(), "the gradient of your log-density with respect to mu") or compare(
        g_sigma, r_sigma.numpy(), "the gradient of your log-density with respect to sigma"
    )


LOG_PROB_CASES: list[Case] = [
    _log_prob_against_normal(0, (8,), (), "log N(a; mu, sigma) for a batch of a and scalar mu, sigma"),
    _log_prob_against_normal(1, (5, 1), (3,), "log N(a; mu, sigma) with a of shape (5, 1) and mu, sigma of "
                             "shape (3,) (the result should broadcast to (5, 3))"),
    _log_prob_is_differentiable,
]


# --------------------------------------------------------------- 2. the score
def _score_slips(a: torch.Tensor, mu: torch.Tensor, sigma: torch.Tensor) -> dict[str, np.ndarray]:
    d = a - mu
    slips = {
        "the 1/sigma**2 factor is missing: d/dmu log N = (a - mu) / sigma**2": d,
        "sign flipped: the score points from mu towards a, (a - mu) / sigma**2": -d / sigma**2,
        "divide by sigma**2 (the variance), not by sigma": d / sigma,
        "divide by sigma**2, not by sigma, and the sign is flipped: (a - mu) / sigma**2": -d / sigma,
        "that is the log-density itself; the score is its derivative with respect to mu": reference_log_prob(
            a, mu, sigma
        ),
        "that is d/d(log sigma) log N = ((a - mu)/sigma)**2 - 1; this exercise asks for d/dmu": (d / sigma) ** 2
        - 1,
        "the factor 2 of d/dmu (a - mu)**2 cancels the 1/2: the score is (a - mu) / sigma**2": 0.5 * d / sigma**2,
    }
    return {k: v.detach().numpy() for k, v in slips.items()}


def _score_case(seed: int, shape_a: tuple[int, ...], shape_p: tuple[int, ...], what: str) -> Case:
    def case(fn: Callable[..., torch.Tensor]) -> str | None:
        a, mu, sigma = _inputs(seed, shape_a, shape_p)
        want = reference_score_mu(a, mu, sigma).numpy()
        got = fn(a.clone(), mu.clone(), sigma.clone())
        return _diagnose(got, want, _score_slips(a, mu, sigma), what)

    return case


SCORE_CASES: list[Case] = [
    _score_case(10, (8,), (), "d/dmu log N(a; mu, sigma) for a batch of a and scalar mu, sigma"),
    _score_case(11, (4, 1), (3,), "d/dmu log N(a; mu, sigma) with a of shape (4, 1) and mu, sigma of shape (3,) "
                "(the result should broadcast to (4, 3))"),
]


# ----------------------------------------------------- 3. the optimal baseline
def _baseline_inputs(seed: int, n: int) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    z = torch.randn(n, generator=g, dtype=torch.float64)
    scores = z / 0.7
    rewards = 12.0 - (0.7 * z - 0.8) ** 2 + 0.3 * torch.randn(n, generator=g, dtype=torch.float64)
    return scores, rewards


def _baseline_slips(s: torch.Tensor, r: torch.Tensor) -> dict[str, np.ndarray]:
    w = s**2
    slips = {
        "that is E[r], the plain average reward: b* weights each reward by its squared score, "
        "sum(s**2 * r) / sum(s**2)": r.mean(),
        "square the scores: b* = sum(s**2 * r) / sum(s**2), not sum(s * r) / sum(s)": (s * r).sum() / s.sum(),
        "normalise by the sum (or mean) of s**2: b* = E[s**2 r] / E[s**2]": (w * r).mean(),
        "normalise by the sum of s**2: b* = sum(s**2 * r) / sum(s**2)": (w * r).sum(),
        "the weights are the squared scores s**2, not |s|": (s.abs() * r).sum() / s.abs().sum(),
        "numerator and denominator are swapped: b* = sum(s**2 * r) / sum(s**2)": w.sum() / (w * r).sum(),
        "the weights are s**2: b* = sum(s**2 * r) / sum(s**2), not sum(s**2 * r**2) / sum(s**2 * r)": (
            w * r * r
        ).sum() / (w * r).sum(),
    }
    return {k: v.detach().numpy() for k, v in slips.items()}


def _baseline_case(seed: int, n: int) -> Case:
    def case(fn: Callable[..., torch.Tensor]) -> str | None:
        s, r = _baseline_inputs(seed, n)
        want = reference_optimal_baseline(s, r).numpy()
        got = fn(s.clone(), r.clone())
        arr = _array(got)
        if arr is not None and arr.shape == (n,):
            return "return one number (a 0-d tensor or a float), the same baseline for every sample, not one per sample"
        if arr is not None and arr.shape == (1,):
            arr = arr.reshape(())
            got = arr
        return _diagnose(got, want, _baseline_slips(s, r), f"b* for {n} samples")

    return case


BASELINE_CASES: list[Case] = [_baseline_case(20, 50), _baseline_case(21, 400)]
