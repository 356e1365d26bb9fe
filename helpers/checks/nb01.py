"""Hidden cases of notebook 01 (policy-gradient theory).

Three exercises, each with a reference and a list of cases:

* ``gaussian_log_prob(a, mu, sigma)``: ``log N(a; mu, sigma^2)``, checked
  against ``torch.distributions.Normal(mu, sigma).log_prob(a)``;
* ``gaussian_score_mu(a, mu, sigma)``: ``d/dmu log N = (a - mu) / sigma^2``;
* ``optimal_baseline(scores, rewards)``: ``b* = E[s^2 r] / E[s^2]``.

When an answer is wrong, the case recognises the usual slips (a missing
``0.5*log(2*pi)`` or its 1/2, ``sigma`` for ``sigma^2``, a sign, brackets, the
density for its log, ``E[r]`` for ``b*``...) by recomputing them, and names the
slip (``helpers.checks.diagnose``) in a ``Hint`` of three steps: the symptom in words, where (which term,
with the case's numbers), then the fix (the formula). numpy or math functions on tensors are named as such
(not with torch's own advice, which would cut the gradient).

The types are the ones the notebook's later cells need: the log-density is
differentiated sample by sample with ``torch.func.vmap(grad(...))`` (one case
does the same), the score is ``torch.stack``-ed with autograd's (a tensor), and
the two components' ``b*`` are ``torch.stack``-ed and printed with ``:7.3f`` (a
0-d tensor).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from torch.func import grad, vmap

from helpers.checks import Case, Hint, compare
from helpers.checks.diagnose import Form, diagnose

HALF_LOG_2PI = 0.5 * math.log(2 * math.pi)
NUMPY_ON_GRAD = Hint(
    "a numpy function was given a tensor that carries a gradient: autograd can follow torch operations only, and "
    "the notebook differentiates this function",
    "a numpy function (np.log, np.exp, np.sqrt, ...) applied to a, mu or sigma",
    "use the torch functions (torch.log, torch.exp, ...) so that the gradient flows back to mu and sigma",
)
MATH_ON_TENSOR = Hint(
    "a function of the standard library's math module was given a tensor: those take one plain number",
    "math.log (or another math function) applied to sigma, a tensor",
    "use torch.log for sigma (math.log is fine for the constant 2*pi)",
)
def _as_hint(hint: str | Hint | None, symptom: str, fix: str) -> Hint | None:
    """A one-line hint (``compare``'s generic words) as the ``where`` of a hint in three steps."""
    if hint is None or isinstance(hint, Hint):
        return hint
    return Hint(symptom, hint, fix)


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
def _kind(x: object) -> str:
    """The type of ``x`` in a student's words."""
    if isinstance(x, np.ndarray):
        return "a numpy array"
    if isinstance(x, np.generic):
        return "a numpy number"
    return {"float": "a Python float", "int": "a Python int", "list": "a list", "tuple": "a tuple"}.get(
        type(x).__name__, f"a {type(x).__name__}")


def _call(fn: Callable[..., Any], *args: object) -> tuple[Any, Hint | None]:
    """``(fn(*args), None)``, or ``(None, hint)`` when numpy or math was used on a tensor."""
    try:
        with warnings.catch_warnings():  # torch's "Consider using tensor.detach() first" would cut the gradient
            warnings.simplefilter("ignore")
            return fn(*args), None
    except RuntimeError as exc:
        if "numpy()" in str(exc) and "requires grad" in str(exc):
            return None, NUMPY_ON_GRAD
        raise
    except (TypeError, ValueError) as exc:
        if "only one element tensors can be converted to Python scalars" in str(exc):
            return None, MATH_ON_TENSOR
        raise


def _inputs(seed: int, shape_a: tuple[int, ...], shape_p: tuple[int, ...]) -> tuple[torch.Tensor, ...]:
    g = torch.Generator().manual_seed(seed)
    a = 3.0 * torch.randn(shape_a, generator=g, dtype=torch.float64)
    mu = torch.randn(shape_p, generator=g, dtype=torch.float64)
    sigma = 0.4 + 2.5 * torch.rand(shape_p, generator=g, dtype=torch.float64)  # never 1: sigma != sigma^2
    return a, mu, sigma


# ------------------------------------------------------------ 1. log-density
_LOG_N = "log N = -(a - mu)**2 / (2 sigma**2) - log(sigma) - 0.5*log(2*pi)"
LOG_PROB_FORM = Form(
    "gaussian_log_prob", "tensor", result="the log-densities of the actions",
    why="the notebook differentiates it one sample at a time with torch.func (vmap of grad), which follows tensors",
    shape="one log-density per action, broadcast over a, mu and sigma: no sum, no mean", args=("a", "mu", "sigma"),
    unchanged=("a", "mu", "sigma"), formula=_LOG_N,
    revisit="compare each term with the density you took the log of")
_QUAD = "the quadratic term"
_NORM = "the normaliser (the terms without a)"


def _log_prob_slips(a: torch.Tensor, mu: torch.Tensor, sigma: torch.Tensor) -> list[tuple[Hint, np.ndarray]]:
    ref = reference_log_prob(a, mu, sigma)
    quad = 0.5 * ((a - mu) / sigma) ** 2
    log_s = torch.log(sigma)
    slips = [
        (Hint("the density is not normalised: its integral over every action must be one, and a constant term "
              "makes it so", f"{_NORM}: the normalising constant is missing", "subtract 0.5*log(2*pi) = 0.919"),
         ref + HALF_LOG_2PI),
        (Hint("the log-density grows away from the mean: a Gaussian is largest at its mean",
              f"{_QUAD}: sign error in the quadratic term", "it is -(a - mu)**2 / (2 sigma**2)"), ref + 2 * quad),
        (Hint("the whole log-density has the wrong sign: a density is at most a few units, its log falls away "
              "from the mean", "every term has the wrong sign", _LOG_N), -ref),
        (Hint("this is the density itself: the exercise asks for its logarithm",
              "the result is N(a; mu, sigma), not its logarithm", f"return the log-density, {_LOG_N}"),
         torch.exp(ref)),
        (Hint("the spread is used as the variance in the quadratic term: sigma is the standard deviation",
              f"{_QUAD}: the squared distance is divided by sigma, the standard deviation",
              "-(a - mu)**2 / (2 sigma**2)"), ref + quad - quad * sigma),
        (Hint("the spread is used as the variance throughout: sigma is the standard deviation, its square the "
              "variance", "sigma is the standard deviation, but you used it as the variance: (a - mu)**2 / sigma "
              "and 0.5*log(sigma)", _LOG_N), ref + quad - quad * sigma + 0.5 * log_s),
        (Hint("the quadratic term falls twice as fast as a Gaussian's: the exponent has a factor one half",
              f"{_QUAD}: the quadratic term needs its factor 1/2", "-(a - mu)**2 / (2 sigma**2)"), ref - quad),
        (Hint("the log-density does not change with the spread where it should: a wider Gaussian is lower "
              "everywhere, by the logarithm of its spread", f"{_NORM}: the -log(sigma) term of the normaliser is "
              "missing", _LOG_N), ref + log_s),
        (Hint("the normaliser counts the spread twice: the density divides by the standard deviation once",
              f"{_NORM}: yours subtracts log(sigma**2), twice log(sigma)", _LOG_N),
         ref - log_s),
        (Hint("a wider Gaussian comes out higher: the spread divides the density, it does not multiply it",
              f"{_NORM}: the -log(sigma) term has the wrong sign", _LOG_N), ref + 2 * log_s),
        (Hint("the constant term is twice what it should be: the square root in the density becomes a half in "
              "its log", f"{_NORM}: your constant is log(2*pi) = 1.838, twice 0.919: its 1/2 is "
              "missing", _LOG_N), ref - HALF_LOG_2PI),
        (Hint("the normaliser takes the square root of the spread, not of the variance",
              f"{_NORM}: you used 0.5*log(2*pi*sigma), with sigma inside the log as it "
              "is", _LOG_N), ref + 0.5 * log_s),
        (Hint("the normaliser is twice what it should be: the square root in the density becomes a half in its "
              "log", f"{_NORM}: the normaliser is -0.5*log(2*pi*sigma**2): its 1/2 is missing", _LOG_N),
         ref - log_s - HALF_LOG_2PI),
        (Hint("the log-density is not symmetric about the mean: the distance to the mean enters squared",
              f"{_QUAD}: the distance a - mu is not squared",
              "-(a - mu)**2 / (2 sigma**2), not -(a - mu) / (2 sigma**2)"),
         ref + quad - 0.5 * (a - mu) / sigma**2),
        (Hint("a wider Gaussian falls off faster in your answer: the variance divides the squared distance",
              f"{_QUAD}: brackets: (a - mu)**2 / 2 * sigma**2 MULTIPLIES by sigma**2",
              "write (a - mu)**2 / (2 * sigma**2)"), ref + quad - 0.5 * (a - mu) ** 2 * sigma**2),
        (Hint("the quadratic term divides by the spread four times: the variance divides the squared distance once",
              f"{_QUAD}: you divided by sigma**4", "((a - mu) / sigma)**2 / 2, not ((a - mu) / sigma**2)**2 / 2"),
         ref + quad - quad / sigma**2),
        (Hint("the log-density is largest away from the mean: the quadratic term measures the distance from the "
              "mean", f"{_QUAD}: you squared a + mu, the sum of the action and the mean",
              "-(a - mu)**2 / (2 sigma**2)"),
         ref + quad - 0.5 * ((a + mu) / sigma) ** 2),
    ]
    return [(hint, v.detach().numpy()) for hint, v in slips]


def _log_prob_against_normal(seed: int, shape_a: tuple[int, ...], shape_p: tuple[int, ...], what: str) -> Case:
    def case(fn: Callable[..., torch.Tensor]) -> str | Hint | None:
        a, mu, sigma = _inputs(seed, shape_a, shape_p)
        want = torch.distributions.Normal(mu, sigma).log_prob(a).numpy()
        called, hint = _call(LOG_PROB_FORM.call, fn, a, mu, sigma)
        if hint:
            return hint
        got, changed = called
        return diagnose(got, want, _log_prob_slips(a, mu, sigma), what, form=LOG_PROB_FORM, changed=changed,
                        otherwise=lambda arr: _constant_offset(arr - want, what))

    return case


def _constant_offset(off: np.ndarray, what: str) -> Hint | None:
    """The hint for a log-density off by the same amount ``off`` at every a (a constant term wrong), else None."""
    if np.ptp(off) < 1e-6 and abs(float(off.mean())) > 1e-6:
        return Hint("the log-density is shifted by the same amount at every action: a term that does not depend "
                    "on the action is wrong",
                    f"{what}: yours is off by the same amount, {float(off.mean()):+.4g}, at every a: check the "
                    "terms without a", "-log(sigma) - 0.5*log(2*pi)")
    return None


def _log_prob_is_differentiable(fn: Callable[..., torch.Tensor]) -> Hint | None:
    a, mu, sigma = _inputs(3, (6,), ())
    mu.requires_grad_(True)
    sigma.requires_grad_(True)
    out, hint = _call(fn, a, mu, sigma)
    if hint:
        return hint
    if not isinstance(out, torch.Tensor) or not out.requires_grad:
        return Hint("autograd cannot differentiate your result with respect to the mean and the spread: the "
                    "notebook needs the gradient of the log-density",
                    f"your function returned {_kind(out) if not isinstance(out, torch.Tensor) else 'a tensor'} "
                    "that carries no gradient (numpy, math.log on tensors, .item() or .detach() cut it)",
                    "use torch operations (torch.log, **, /) on a, mu and sigma, and return their result")
    g_mu, g_sigma = torch.autograd.grad(out.sum(), (mu, sigma), allow_unused=True)
    if g_mu is None or g_sigma is None:
        return Hint("your result does not depend on both the mean and the spread",
                    f"d/dmu is {'missing' if g_mu is None else 'there'}, d/dsigma is "
                    f"{'missing' if g_sigma is None else 'there'}", _LOG_N)
    mu2, sigma2 = mu.detach().clone().requires_grad_(True), sigma.detach().clone().requires_grad_(True)
    r_mu, r_sigma = torch.autograd.grad(reference_log_prob(a, mu2, sigma2).sum(), (mu2, sigma2))
    if np.isclose(float(g_sigma), float(r_sigma) + len(a) / float(sigma.detach()), atol=1e-6, rtol=1e-6):
        return Hint("the normaliser's spread term carries no gradient: it was computed on a plain number, so "
                    "autograd does not see it", "the -log(sigma) term: math.log or np.log turned sigma into a "
                    "plain number", "use torch.log(sigma)")
    symptom = "the gradient of your log-density differs from the Gaussian's: a term depends on the mean or the spread"
    return _as_hint(compare(g_mu, r_mu.numpy(), "the gradient of your log-density with respect to mu") or compare(
        g_sigma, r_sigma.numpy(), "the gradient of your log-density with respect to sigma"
    ), symptom, _LOG_N)


def _log_prob_under_torch_func(fn: Callable[..., torch.Tensor]) -> Hint | None:
    """The notebook's per-sample score: ``vmap(grad(log_pi))`` with ``log_pi = fn(a, mu, exp(log_sigma))``."""
    a, _, _ = _inputs(4, (7,), ())
    mu, log_sigma = torch.tensor(0.3, dtype=torch.float64), torch.tensor(0.2, dtype=torch.float64)

    def log_pi(a: torch.Tensor, mu: torch.Tensor, log_sigma: torch.Tensor) -> object:
        return fn(a, mu, torch.exp(log_sigma))

    try:
        g_mu, g_log_sigma = vmap(grad(log_pi, argnums=(1, 2)), in_dims=(0, None, None))(a, mu, log_sigma)
    except NotImplementedError:
        raise
    except Exception as exc:  # noqa: BLE001 - torch.func's refusal becomes the hint
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        return Hint("the notebook differentiates your function one sample at a time, and that fails: it must be "
                    "plain tensor arithmetic on its inputs",
                    f"under torch.func (vmap(grad(...))) it raised {type(exc).__name__}: {first[:160]}",
                    "write it with plain torch operations on a, mu and sigma (no .item(), numpy, in-place "
                    "changes or if on tensor values)")
    sigma = torch.exp(log_sigma)
    return _as_hint(
        compare(g_mu, ((a - mu) / sigma**2).numpy(), "d log pi / d mu by torch.func.grad of your function") or (
            compare(g_log_sigma, (((a - mu) / sigma) ** 2 - 1).numpy(),
                    "d log pi / d log sigma by torch.func.grad of your function")),
        "differentiated one sample at a time, your log-density gives another gradient than the Gaussian's", _LOG_N)


LOG_PROB_CASES: list[Case] = [
    _log_prob_against_normal(0, (8,), (), "log N(a; mu, sigma) for a batch of a and scalar mu, sigma"),
    _log_prob_against_normal(1, (5, 1), (3,), "log N(a; mu, sigma) with a of shape (5, 1) and mu, sigma of "
                             "shape (3,) (the result should broadcast to (5, 3))"),
    _log_prob_is_differentiable,
    _log_prob_under_torch_func,
]


# --------------------------------------------------------------- 2. the score
_SCORE = "the score is (a - mu) / sigma**2"
SCORE_FORM = Form(
    "gaussian_score_mu", "tensor", result="the scores of the mean, one per action",
    why="the next cell stacks it with autograd's scores, which are tensors (torch.stack)",
    kind_fix="return a torch tensor: torch operations on a, mu and sigma, no .numpy() or .tolist()",
    shape="one score per action, broadcast over a, mu and sigma", args=("a", "mu", "sigma"),
    unchanged=("a", "mu", "sigma"), formula=f"differentiate exercise 1's formula by mu: {_SCORE}",
    revisit="differentiate the log-density with respect to the mean")


def _score_slips(a: torch.Tensor, mu: torch.Tensor, sigma: torch.Tensor) -> list[tuple[Hint, np.ndarray]]:
    d = a - mu
    slips = [
        (Hint("the score does not grow as the Gaussian narrows: differentiating the quadratic term keeps its "
              "variance", "the 1/sigma**2 factor is missing", f"d/dmu log N: {_SCORE}"), d),
        (Hint("the score points away from the sampled action: raising the mean towards an action makes that "
              "action more likely", "sign flipped: the score points from mu towards a", _SCORE), -d / sigma**2),
        (Hint("the spread is used as the variance: sigma is the standard deviation", "you divided by sigma, the "
              "standard deviation", _SCORE), d / sigma),
        (Hint("the score points away from the sampled action, and the spread is used as the variance",
              "you divided by sigma, the standard deviation, and the sign is flipped", _SCORE), -d / sigma),
        (Hint("this is the log-density itself: the score is its rate of change as the mean moves",
              "that is the log-density itself; the score is its derivative with respect to mu", _SCORE),
         reference_log_prob(a, mu, sigma)),
        (Hint("this is the score of the spread: the exercise asks for the score of the mean",
              "that is d/d(log sigma) log N = ((a - mu)/sigma)**2 - 1; this exercise asks for d/dmu", _SCORE),
         (d / sigma) ** 2 - 1),
        (Hint("the score is half what it should be: the factor that differentiating a square brings cancels the "
              "one half", "the factor 2 of d/dmu (a - mu)**2 cancels the 1/2", _SCORE), 0.5 * d / sigma**2),
        (Hint("the score is twice what it should be: the factor that differentiating a square brings cancels the "
              "one half of the log-density", "the 2 of d/dmu (a - mu)**2 cancels the 1/2 of the log-density: not "
              "2 (a - mu) / sigma**2", _SCORE), 2 * d / sigma**2),
        (Hint("the score shrinks too fast with the spread: only the variance divides", "you divided by "
              "sigma**3", _SCORE), d / sigma**3),
        (Hint("the score grows with the spread: a narrower Gaussian reacts more strongly to a move of its mean",
              "you multiplied by sigma**2", _SCORE), d * sigma**2),
        (Hint("the score does not change sign at the mean: the derivative of a square is linear in the distance",
              "the score is linear in a: you kept the square", _SCORE), d**2 / sigma**2),
        (Hint("this is the quadratic term of the log-density, not yet differentiated",
              "that is the log-density's quadratic term -(a - mu)**2 / (2 sigma**2); differentiate it with respect "
              "to mu", _SCORE), -0.5 * d**2 / sigma**2),
    ]
    return [(hint, v.detach().numpy()) for hint, v in slips]


def _score_case(seed: int, shape_a: tuple[int, ...], shape_p: tuple[int, ...], what: str) -> Case:
    def case(fn: Callable[..., torch.Tensor]) -> str | Hint | None:
        a, mu, sigma = _inputs(seed, shape_a, shape_p)
        got, changed = SCORE_FORM.call(fn, a, mu, sigma)
        return diagnose(got, reference_score_mu(a, mu, sigma).numpy(), _score_slips(a, mu, sigma), what,
                        form=SCORE_FORM, changed=changed)

    return case


SCORE_CASES: list[Case] = [
    _score_case(10, (8,), (), "d/dmu log N(a; mu, sigma) for a batch of a and scalar mu, sigma"),
    _score_case(11, (4, 1), (3,), "d/dmu log N(a; mu, sigma) with a of shape (4, 1) and mu, sigma of shape (3,) "
                "(the result should broadcast to (4, 3))"),
]


# ----------------------------------------------------- 3. the optimal baseline
_B_STAR = "b* = sum(s**2 * r) / sum(s**2)"
BASELINE_FORM = Form(
    "optimal_baseline", "tensor", result="the baseline b*, one number", one_element=False,
    why="the notebook torch.stack-s the baselines of the two parameters, each a 0-d tensor, and prints each one",
    shape="one number, the same baseline for every sample (a 0-d tensor: no keepdim)", args=("scores", "rewards"),
    unchanged=("scores", "rewards"), formula=_B_STAR,
    revisit="set the derivative of the variance with respect to the baseline to zero")


def _baseline_inputs(seed: int, n: int) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    z = torch.randn(n, generator=g, dtype=torch.float64)
    scores = z / 0.7
    rewards = 12.0 - (0.7 * z - 0.8) ** 2 + 0.3 * torch.randn(n, generator=g, dtype=torch.float64)
    return scores, rewards


def _baseline_slips(s: torch.Tensor, r: torch.Tensor) -> list[tuple[Hint, np.ndarray]]:
    w = s**2
    slips = [
        (Hint("that is the plain average reward: the minimiser of the variance weighs each reward by how large its "
              "score is", "you returned E[r], the plain mean of the rewards", _B_STAR), r.mean()),
        (Hint("the weights are the scores themselves, which can be negative: the variance depends on the squared "
              "score", "the weights: you used the scores themselves, sum(s * r) / sum(s)", _B_STAR),
         (s * r).sum() / s.sum()),
        (Hint("the weighted rewards are not divided by the total weight: a weighted average divides by the sum "
              "of its weights", "the denominator is missing: you returned E[s**2 r]",
              "b* = E[s**2 r] / E[s**2]"), (w * r).mean()),
        (Hint("the weighted rewards are not divided by the total weight: a weighted average divides by the sum "
              "of its weights", "the denominator is missing: you returned sum(s**2 * r)", _B_STAR),
         (w * r).sum()),
        (Hint("the weights are the sizes of the scores: setting the derivative of the variance to zero gives "
              "their squares", "the weights: you used their sizes |s|", _B_STAR),
         (s.abs() * r).sum() / s.abs().sum()),
        (Hint("numerator and denominator are swapped: the baseline is an average of rewards, a number of the "
              "rewards' size", "numerator and denominator are swapped", _B_STAR), w.sum() / (w * r).sum()),
        (Hint("the rewards are squared too: the variance is quadratic in the baseline, and its minimiser is "
              "linear in the rewards", "you squared the rewards too: sum(s**2 * r**2) / sum(s**2 * r)", _B_STAR),
         (w * r * r).sum() / (w * r).sum()),
        (Hint("the rewards are squared with the scores: only the scores are squared in the minimiser",
              "you squared the product: sum((s * r)**2) / sum(s**2)", _B_STAR),
         ((s * r) ** 2).sum() / w.sum()),
        (Hint("the denominator is the square of the mean score, not the mean of the squared scores",
              "the denominator: you used E[s]**2, the square of the mean score", "b* = E[s**2 r] / E[s**2]"),
         (w * r).mean() / s.mean() ** 2),
        (Hint("the answer is many times too small: numerator and denominator are averaged differently",
              "you divided a mean, mean(s**2 * r), by a sum, sum(s**2): the result is n "
              "times too small", _B_STAR), (w * r).mean() / w.sum()),
    ]
    return [(hint, v.detach().numpy()) for hint, v in slips]


def _baseline_case(seed: int, n: int) -> Case:
    def case(fn: Callable[..., torch.Tensor]) -> str | Hint | None:
        s, r = _baseline_inputs(seed, n)
        got, changed = BASELINE_FORM.call(fn, s, r)
        return diagnose(got, reference_optimal_baseline(s, r).numpy(), _baseline_slips(s, r), f"b* for {n} samples",
                        form=BASELINE_FORM, changed=changed)

    return case


BASELINE_CASES: list[Case] = [_baseline_case(20, 50), _baseline_case(21, 400)]
