"""Hidden cases of notebook 01 (policy-gradient theory).

Three exercises, each with a reference and a list of cases:

* ``gaussian_log_prob(a, mu, sigma)``: ``log N(a; mu, sigma^2)``, checked
  against ``torch.distributions.Normal(mu, sigma).log_prob(a)``;
* ``gaussian_score_mu(a, mu, sigma)``: ``d/dmu log N = (a - mu) / sigma^2``;
* ``optimal_baseline(scores, rewards)``: ``b* = E[s^2 r] / E[s^2]``.

When an answer is wrong, the case recognises the usual slips (a missing
``0.5*log(2*pi)`` or its 1/2, ``sigma`` for ``sigma^2``, a sign, brackets, the
density for its log, ``E[r]`` for ``b*``...) by recomputing them, and names the
slip in one line (``helpers.checks.diagnose``). numpy or math functions on tensors are named as such (not
with torch's own advice, which would cut the gradient).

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

import numpy as np
import torch
from torch.func import grad, vmap

from helpers.checks import Case, compare
from helpers.checks import as_array as _array
from helpers.checks.diagnose import diagnose

HALF_LOG_2PI = 0.5 * math.log(2 * math.pi)
NUMPY_ON_GRAD = (
    "a numpy function (np.log, np.exp, np.sqrt, ...) was given a tensor that carries a gradient: use the torch "
    "functions (torch.log, torch.exp, ...) so that the gradient flows back to mu and sigma"
)
MATH_ON_TENSOR = (
    "math.log (and the other math functions) take one plain number, not a tensor: use torch.log for sigma "
    "(math.log is fine for the constant 2*pi)"
)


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


def _call(fn: Callable[..., object], *args: object) -> tuple[object, str | None]:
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
        "the constant is 0.5*log(2*pi) = 0.919, not log(2*pi) = 1.838: the 1/2 is missing": ref - HALF_LOG_2PI,
        "the normaliser is -0.5*log(2*pi*sigma**2): square sigma inside the log (you used 0.5*log(2*pi*sigma))":
            ref + 0.5 * torch.log(sigma),
        "the normaliser is -0.5*log(2*pi*sigma**2): its 1/2 is missing": ref - torch.log(sigma) - HALF_LOG_2PI,
        "square the distance: -(a - mu)**2 / (2 sigma**2), not -(a - mu) / (2 sigma**2)":
            ref + quad - 0.5 * (a - mu) / sigma**2,
        "brackets: (a - mu)**2 / 2 * sigma**2 MULTIPLIES by sigma**2; write (a - mu)**2 / (2 * sigma**2)":
            ref + quad - 0.5 * (a - mu) ** 2 * sigma**2,
        "you divided by sigma**4: it is ((a - mu) / sigma)**2 / 2, not ((a - mu) / sigma**2)**2 / 2":
            ref + quad - quad / sigma**2,
        "it is (a - mu)**2, not (a + mu)**2": ref + quad - 0.5 * ((a + mu) / sigma) ** 2,
    }
    return {k: v.detach().numpy() for k, v in slips.items()}


def _log_prob_against_normal(seed: int, shape_a: tuple[int, ...], shape_p: tuple[int, ...], what: str) -> Case:
    def case(fn: Callable[..., torch.Tensor]) -> str | None:
        a, mu, sigma = _inputs(seed, shape_a, shape_p)
        want = torch.distributions.Normal(mu, sigma).log_prob(a).numpy()
        got, hint = _call(fn, a.clone(), mu.clone(), sigma.clone())
        if hint:
            return hint
        arr = _array(got)
        if arr is not None and arr.shape == () and want.shape != ():
            return (f"{what}: you returned one number; return one log-density per element, shape {want.shape} "
                    "(do not sum or average)")
        return diagnose(got, want, _log_prob_slips(a, mu, sigma).items(), what,
                        otherwise=lambda arr: _constant_offset(arr - want, what))

    return case


def _constant_offset(off: np.ndarray, what: str) -> str | None:
    """The hint for a log-density off by the same amount ``off`` at every a (a constant term wrong), else None."""
    if np.ptp(off) < 1e-6 and abs(float(off.mean())) > 1e-6:
        return (f"{what}: yours is off by the same amount, {float(off.mean()):+.4g}, at every a: check the "
                "terms without a, -log(sigma) - 0.5*log(2*pi)")
    return None


def _log_prob_is_differentiable(fn: Callable[..., torch.Tensor]) -> str | None:
    a, mu, sigma = _inputs(3, (6,), ())
    mu.requires_grad_(True)
    sigma.requires_grad_(True)
    out, hint = _call(fn, a, mu, sigma)
    if hint:
        return hint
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
    if np.isclose(float(g_sigma), float(r_sigma) + len(a) / float(sigma.detach()), atol=1e-6, rtol=1e-6):
        return ("the -log(sigma) term carries no gradient: math.log or np.log turned sigma into a plain number; "
                "use torch.log(sigma)")
    return compare(g_mu, r_mu.numpy(), "the gradient of your log-density with respect to mu") or compare(
        g_sigma, r_sigma.numpy(), "the gradient of your log-density with respect to sigma"
    )


def _log_prob_under_torch_func(fn: Callable[..., torch.Tensor]) -> str | None:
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
        return ("the notebook differentiates your function one sample at a time with torch.func "
                f"(vmap(grad(...))), and there it raised {type(exc).__name__}: {first[:160]}; write it with plain "
                "torch operations on a, mu and sigma (no .item(), numpy, in-place changes or if on tensor values)")
    sigma = torch.exp(log_sigma)
    return compare(g_mu, ((a - mu) / sigma**2).numpy(), "d log pi / d mu by torch.func.grad of your function") or (
        compare(g_log_sigma, (((a - mu) / sigma) ** 2 - 1).numpy(),
                "d log pi / d log sigma by torch.func.grad of your function")
    )


LOG_PROB_CASES: list[Case] = [
    _log_prob_against_normal(0, (8,), (), "log N(a; mu, sigma) for a batch of a and scalar mu, sigma"),
    _log_prob_against_normal(1, (5, 1), (3,), "log N(a; mu, sigma) with a of shape (5, 1) and mu, sigma of "
                             "shape (3,) (the result should broadcast to (5, 3))"),
    _log_prob_is_differentiable,
    _log_prob_under_torch_func,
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
        "the 2 of d/dmu (a - mu)**2 cancels the 1/2 of the log-density: (a - mu) / sigma**2, not "
        "2 (a - mu) / sigma**2": 2 * d / sigma**2,
        "divide by sigma**2, not by sigma**3: d/dmu of -(a - mu)**2 / (2 sigma**2)": d / sigma**3,
        "divide by sigma**2, do not multiply: the score is (a - mu) / sigma**2": d * sigma**2,
        "the score is linear in a: d/dmu of -(a - mu)**2 / (2 sigma**2) is (a - mu) / sigma**2, you kept the "
        "square": d**2 / sigma**2,
        "that is the log-density's quadratic term -(a - mu)**2 / (2 sigma**2); differentiate it with respect to mu":
            -0.5 * d**2 / sigma**2,
    }
    return {k: v.detach().numpy() for k, v in slips.items()}


def _score_case(seed: int, shape_a: tuple[int, ...], shape_p: tuple[int, ...], what: str) -> Case:
    def case(fn: Callable[..., torch.Tensor]) -> str | None:
        a, mu, sigma = _inputs(seed, shape_a, shape_p)
        want = reference_score_mu(a, mu, sigma).numpy()
        got = fn(a.clone(), mu.clone(), sigma.clone())
        if got is None:
            return "gaussian_score_mu returned None: return the score, a tensor"
        if not isinstance(got, torch.Tensor) and _array(got) is not None:
            return (f"gaussian_score_mu returned {_kind(got)}: return a torch tensor (torch operations on "
                    "a, mu and sigma, no .numpy() or .tolist()); the notebook torch.stack-s it with autograd's score")
        return diagnose(got, want, _score_slips(a, mu, sigma).items(), what)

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
        "only the score is squared: b* = sum(s**2 * r) / sum(s**2), not sum((s * r)**2) / sum(s**2)": (
            (s * r) ** 2
        ).sum() / w.sum(),
        "the denominator is E[s**2], the mean of the squares, not E[s]**2": (w * r).mean() / s.mean() ** 2,
        "numerator and denominator must both be sums (or both means): mean(s**2 * r) / sum(s**2) is n times too "
        "small": (w * r).mean() / w.sum(),
    }
    return {k: v.detach().numpy() for k, v in slips.items()}


def _baseline_case(seed: int, n: int) -> Case:
    def case(fn: Callable[..., torch.Tensor]) -> str | None:
        s, r = _baseline_inputs(seed, n)
        want = reference_optimal_baseline(s, r).numpy()
        got = fn(s.clone(), r.clone())
        if got is None:
            return "optimal_baseline returned None: return b*, a 0-d tensor"
        arr = _array(got)
        if arr is not None and arr.shape == (n,):
            return "return one number (a 0-d tensor), the same baseline for every sample, not one per sample"
        if arr is not None and not isinstance(got, torch.Tensor):
            return (f"optimal_baseline returned {_kind(got)}: return a 0-d tensor, for example "
                    "(w * rewards).sum() / w.sum() without .item() or float(); the notebook torch.stack-s the "
                    "baselines of the two parameters")
        if arr is not None and arr.shape != ():
            return (f"optimal_baseline returned a tensor of shape {tuple(arr.shape)}: return a 0-d tensor, shape () "
                    "(no keepdim, no [None]); the notebook torch.stack-s two of them and prints each as a number")
        return diagnose(got, want, _baseline_slips(s, r).items(), f"b* for {n} samples")

    return case


BASELINE_CASES: list[Case] = [_baseline_case(20, 50), _baseline_case(21, 400)]
