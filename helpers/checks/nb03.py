"""Hidden cases of notebook 03 (bounded actions).

Two exercises, each with a reference and a list of cases:

* ``squashed_log_prob(u, log_prob_u, bound)``: log pi(a) of a = B tanh(u),
  ``log_prob_u - log B - 2 (log 2 - u - softplus(-2u))`` (eq. 3.1), elementwise,
  with torch tensors, keeping the gradient of ``log_prob_u``;
* ``penalised_reward(reward, info, coef)``: ``reward - coef * info["force"]**2``
  (eq. 3.3), with the APPLIED force.

A wrong answer is compared with the usual slips, recomputed (the correction
missing or added, the log B term missing or of the wrong sign, 1 - tanh(u)
instead of its square, softplus(2u) for softplus(-2u), a factor 2 missing, an
epsilon inside the log; the penalty added, |F| for F^2, the requested force,
the coefficient squared...), and the hint names the slip it matches
(``helpers.checks.diagnose``). An answer that is infinite or NaN far out
(float32 at |u| up to 50, float64 at 400) is compared with the unstable forms
(log(1 - tanh^2), the identity log(4 e^{-2u} / (1 + e^{-2u})^2) written
literally, log(1 + exp(-2u))) by where it breaks, and the hint says which overflow or rounding it hit.

The later cells need a tensor from ``squashed_log_prob`` (they call ``.exp()``
and ``.tolist()`` on it) and one number from ``penalised_reward`` (they format
it with ``:7.3f``, which an array of one element refuses).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from helpers.bounds import penalised_reward as reference_penalised_reward
from helpers.checks import Case
from helpers.checks import as_array as _array
from helpers.checks.diagnose import diagnose, first_slip
from helpers.distributions import squashed_log_prob as reference_squashed_log_prob

__all__ = [
    "PENALTY_CASES",
    "SQUASH_CASES",
    "reference_penalised_reward",
    "reference_squashed_log_prob",
]

LOG2 = math.log(2.0)


# ------------------------------------------------- 1. tanh log-prob correction
def _squash_inputs(values: list[float], dtype: torch.dtype, mu: float = 0.3, sigma: float = 2.0):
    """u (no grad, a sample), a parameter mu (leaf), and log N(u; mu, sigma) (with grad to mu)."""
    u = torch.tensor(values, dtype=dtype)
    mu_t = torch.tensor(mu, dtype=dtype, requires_grad=True)
    log_prob_u = torch.distributions.Normal(mu_t, torch.tensor(sigma, dtype=dtype)).log_prob(u)
    return u, mu_t, log_prob_u


def _squash_slips(u: torch.Tensor, lp: torch.Tensor, bound: float) -> dict[str, np.ndarray]:
    """The values of the usual wrong answers (computed in float64, where they are finite)."""
    u64, lp64 = u.detach().double(), lp.detach().double()
    stable = 2.0 * (LOG2 - u64 - F.softplus(-2.0 * u64))  # log(1 - tanh^2)
    logb = math.log(bound)
    slips = {
        "the correction is missing: a = B tanh(u) squeezes the line into (-B, B), so subtract "
        "log|da/du| = log B + log(1 - tanh(u)^2) from log N(u)": lp64,
        "the correction has the wrong sign: log pi(a) = log N(u) MINUS log|da/du| (the squash packs "
        "probability into a shorter interval, so the density of a is higher, not lower)": lp64 + stable + logb,
    }
    if bound != 1.0:
        slips[f"right for B = 1 but not for B = {bound:g}: da/du = B (1 - tanh(u)^2), so subtract log B as well"] = (
            lp64 - stable
        )
        slips["log B has the wrong sign: subtract log|da/du| = log B + log(1 - tanh(u)^2), both terms"] = (
            lp64 - stable + logb
        )
        slips["you subtracted log(2B) + ...: the derivative of B tanh(u) is B (1 - tanh(u)^2), the factor is B"] = (
            lp64 - stable - math.log(2 * bound)
        )
    with np.errstate(divide="ignore", invalid="ignore"):
        one_minus = np.log(np.maximum(1.0 - np.tanh(u64.numpy()), 1e-300))
        of_action = np.log(1.0 - (bound * np.tanh(u64.numpy())) ** 2)
    slips["d tanh(u)/du is 1 - tanh(u)^2 (squared), not 1 - tanh(u)"] = lp64.numpy() - one_minus - logb
    slips["that is the Jacobian of tanh, but without the log: subtract log(B (1 - tanh(u)^2))"] = (
        lp64 - bound * (1.0 - torch.tanh(u64) ** 2)
    )
    slips["softplus(-2u), with the minus: log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u))"] = (
        lp64 - logb - 2.0 * (LOG2 - u64 - F.softplus(2.0 * u64))
    )
    slips["the factor 2 multiplies all three terms: log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u))"] = (
        lp64 - logb - (LOG2 - u64 - F.softplus(-2.0 * u64))
    )
    slips["the factor 2 multiplies softplus(-2u) too: log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u))"] = (
        lp64 - logb - (2.0 * (LOG2 - u64) - F.softplus(-2.0 * u64))
    )
    if bound != 1.0:
        slips["d tanh(u)/du = 1 - tanh(u)^2 is about u: use tanh(u), not the action a = B tanh(u)"] = (
            lp64.numpy() - logb - of_action
        )
    return {k: np.asarray(v, dtype=np.float64) for k, v in slips.items()}


def _unstable_forms(u: torch.Tensor, dtype: torch.dtype, bound: float) -> list[tuple[torch.Tensor, str]]:
    """log(1 - tanh(u)^2) written the usual unstable ways, in ``dtype``, each with what breaks."""
    name = str(dtype).replace("torch.", "")
    big = {torch.float32: (9, 22, 44), torch.float64: (19, 177, 354)}.get(dtype, (19, 177, 354))
    e = torch.exp(-2.0 * u)
    with np.errstate(all="ignore"):
        return [
            (torch.log(1.0 - torch.tanh(u) ** 2),
             f"tanh(u) rounds to exactly 1 in {name} for |u| > {big[0]}, so 1 - tanh(u)^2 is 0 and its log -inf"),
            (torch.log(4.0 * e / (1.0 + e) ** 2),
             f"you wrote log(4 e^(-2u) / (1 + e^(-2u))^2) as it stands: for u < -{big[1]} the square (1 + e^(-2u))^2 "
             f"overflows {name} (its largest number is {torch.finfo(dtype).max:.2g}), and far out e^(-2u) itself"),
            (torch.log(4.0 * torch.exp(2.0 * u) / (1.0 + torch.exp(2.0 * u)) ** 2),
             f"you wrote log(4 e^(2u) / (1 + e^(2u))^2) as it stands: for u > {big[1]} the square (1 + e^(2u))^2 "
             f"overflows {name} (its largest number is {torch.finfo(dtype).max:.2g})"),
            (2.0 * (LOG2 - u - torch.log(1.0 + e)),
             f"log(1 + exp(-2u)) overflows: exp(-2u) is inf in {name} for u < -{big[2]}; softplus(-2u) is the same "
             "log(1 + e^(-2u)) computed without forming e^(-2u)"),
            (torch.log(1.0 - (bound * torch.tanh(u)) ** 2),
             "d tanh(u)/du = 1 - tanh(u)^2 is about u: use tanh(u), not the action a = B tanh(u) (1 - a^2 is "
             "negative where |a| > 1, and its log is NaN)"),
        ]


STABLE = "use the stable form log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)), which never overflows"


def _call_squash(fn: Callable[..., Any], u: torch.Tensor, lp: torch.Tensor, bound: float) -> tuple[Any, str | None]:
    """``(fn(u, lp, bound), None)``, or ``(None, hint)`` when torch.log was given the plain float ``bound``."""
    try:
        with np.errstate(all="ignore"):
            return fn(u.clone(), lp, bound), None
    except TypeError as exc:
        if "must be Tensor, not float" in str(exc):
            return None, ("bound is a plain float: take its log with math.log(bound) (torch.log takes tensors), or "
                          "write the correction with tensors only")
        raise


def _squash_form_hint(got: object, arr: np.ndarray | None, u: torch.Tensor) -> str | None:
    """The hint if the answer is not a tensor of numbers of u's shape, else None."""
    if got is None:
        return "squashed_log_prob returned None: return log pi(a), a tensor like u"
    if arr is None:
        return f"squashed_log_prob should return a tensor of numbers, got {type(got).__name__}"
    if arr.shape != tuple(u.shape):
        hint = f"squashed_log_prob returned shape {arr.shape} for u of shape {tuple(u.shape)}: work elementwise"
        if arr.shape == ():
            hint += " (do not sum or average over u)"
        return hint
    return None


def _squash_breakdown(arr: np.ndarray, want: np.ndarray, values: list[float], dtype: torch.dtype, bound: float,
                      where: str) -> str:
    """For an answer with NaN or infinity: the unstable form that breaks down where it does, and why."""
    bad = ~np.isfinite(arr)
    said = f"{where}, at u = {float(np.asarray(values)[bad][0]):g} your answer is {arr[bad][0]}"
    u = torch.tensor(values, dtype=dtype)
    forms = ((f"{said}: {why}; {STABLE}", ~np.isfinite(form.double().numpy()))
             for form, why in _unstable_forms(u, dtype, bound))
    return (first_slip(bad, ~np.isfinite(want), forms, np.array_equal)
            or f"{said}: something overflowed or rounded to 0 there; {STABLE}")


def _where_finite(want: np.ndarray) -> Callable[[np.ndarray, np.ndarray], bool]:
    """A slip's test: the answer equals its output (to 1e-4) wherever the reference is finite."""
    finite = np.isfinite(want)

    def same(arr: np.ndarray, value: np.ndarray) -> bool:
        return value.shape == arr.shape and bool(np.allclose(arr[finite], value[finite], atol=1e-4, rtol=1e-4))

    return same


def _only_small_u(arr: np.ndarray, want: np.ndarray, values: list[float], rtol: float, where: str) -> str | None:
    """The hint for an answer right for |u| <= 1 only (an epsilon or a clamp in the log), else None."""
    big = np.abs(np.asarray(values)) > 1.0
    if big.any() and (~big).any() and np.allclose(arr[~big], want[~big], atol=1e-5, rtol=rtol):
        i = int(np.argmax(np.where(big, np.abs(arr - want), 0)))
        return (f"{where}: right for small |u| but at u = {values[i]:g} you return {arr[i]:.6g} instead of "
                f"{want[i]:.6g} (an epsilon inside the log, or a clamp, changes the correction "
                "where 1 - tanh(u)^2 is small); "
                "use 2 (log 2 - u - softplus(-2u))")
    return None


def _check_squash(fn: Callable[..., Any], values: list[float], bound: float, dtype: torch.dtype,
                  where: str) -> str | None:
    u, _, lp = _squash_inputs(values, dtype)
    got, hint = _call_squash(fn, u, lp, bound)
    if hint:
        return hint
    arr = _array(got)
    hint = _squash_form_hint(got, arr, u)
    if hint:
        return hint
    want = reference_squashed_log_prob(u.double(), lp.detach().double(), bound).numpy()
    rtol = 1e-5 if dtype == torch.float64 else 1e-4
    hint = diagnose(arr, want, _squash_slips(u, lp, bound).items(), f"log pi(a) {where}", atol=1e-5, rtol=rtol,
                    match=_where_finite(want),
                    nonfinite=lambda a: _squash_breakdown(a, want, values, dtype, bound, where),
                    otherwise=lambda a: _only_small_u(a, want, values, rtol, where))
    if hint is None and not (isinstance(got, torch.Tensor) and got.requires_grad):
        return ("the values are right but the gradient is lost: use torch operations on u and log_prob_u "
                "(no .numpy(), .item() or numpy functions) so that log pi keeps its gradient to the policy's "
                "parameters")
    return hint


def case_squash_unit_bound(fn: Callable[..., Any]) -> str | None:
    return _check_squash(fn, [-3.0, -0.5, 0.0, 0.7, 2.0], 1.0, torch.float64, "with B = 1 N")


def case_squash_other_bound(fn: Callable[..., Any]) -> str | None:
    return _check_squash(fn, [-2.0, -0.1, 0.4, 1.5, 3.0], 2.5, torch.float64, "with B = 2.5 N")


def case_squash_small_bound(fn: Callable[..., Any]) -> str | None:
    return _check_squash(fn, [-1.0, 0.2, 1.2], 0.5, torch.float64, "with B = 0.5 N")


def case_squash_large_u_float64(fn: Callable[..., Any]) -> str | None:
    return _check_squash(fn, [-25.0, -4.0, 0.0, 12.0, 25.0], 1.0, torch.float64, "in float64")


def case_squash_large_u_float32(fn: Callable[..., Any]) -> str | None:
    return _check_squash(fn, [-12.0, -1.0, 0.5, 10.0, 15.0], 2.0, torch.float32, "in float32")


def case_squash_far_out_float32(fn: Callable[..., Any]) -> str | None:
    """Beyond |u| = 22 the literal identity overflows float32; beyond 44, log(1 + exp(-2u)) does."""
    return _check_squash(fn, [-50.0, -30.0, -23.0, 0.3, 23.0, 30.0, 50.0], 1.5, torch.float32,
                         "in float32, far out")


def case_squash_far_out_float64(fn: Callable[..., Any]) -> str | None:
    return _check_squash(fn, [-400.0, -200.0, -25.0, 0.0, 12.0, 200.0, 400.0], 1.0, torch.float64,
                         "in float64, far out")


def case_squash_keeps_gradient(fn: Callable[..., Any]) -> str | None:
    """The gradient to mu must be the Gaussian's: the correction does not depend on mu."""
    u, mu_t, lp = _squash_inputs([-1.0, 0.5, 2.0], torch.float64)
    got = fn(u, lp, 1.5)
    if not (isinstance(got, torch.Tensor) and got.requires_grad):
        return ("the gradient is lost: use torch operations on u and log_prob_u (no .numpy(), .item() or numpy "
                "functions) so that log pi keeps its gradient to the policy's parameters")
    (g,) = torch.autograd.grad(got.sum(), mu_t)
    want = ((u - 0.3) / 4.0).sum()
    if not torch.allclose(g, want, atol=1e-8):
        return (f"d log pi / d mu is {g.item():.6g}, expected {want.item():.6g}: the correction depends on u only, "
                "so it must not change the gradient (did you detach log_prob_u, or use mu?)")
    return None


SQUASH_CASES: list[Case] = [
    case_squash_unit_bound,
    case_squash_other_bound,
    case_squash_small_bound,
    case_squash_large_u_float64,
    case_squash_large_u_float32,
    case_squash_far_out_float32,
    case_squash_far_out_float64,
    case_squash_keeps_gradient,
]


# ------------------------------------------------------ 2. the penalised reward
def _info(force: float, requested: float) -> dict[str, Any]:
    return {"force": force, "requested_force": requested, "clipped": force != requested}


def _penalty_slips(reward: float, info: dict[str, Any], coef: float) -> dict[str, float]:
    f, q = float(info["force"]), float(info["requested_force"])
    slips = {
        "the penalty was added: the reward is r MINUS c F^2": reward + coef * f**2,
        "you used |F|: this penalty is quadratic, c F^2": reward - coef * abs(f),
        "F is not squared: a negative force then earns a bonus; the penalty is c F^2": reward - coef * f,
        "the coefficient is squared too: the penalty is c F^2, not (c F)^2": reward - (coef * f) ** 2,
        "you returned the penalty alone: return r - c F^2": -coef * f**2,
        "you returned the penalty alone, with a plus sign: return r - c F^2": coef * f**2,
        "the reward is missing its penalty: return r - c F^2": reward,
        "the sign is flipped: return r - c F^2, not c F^2 - r": coef * f**2 - reward,
        "the penalty is subtracted, not multiplied: return r - c F^2, not r (1 - c F^2)": reward * (1 - coef * f**2),
        "F * 2 doubles the force; square it: F ** 2": reward - coef * f * 2,
        "the coefficient multiplies F^2, it does not divide it: r - c F^2": reward - f**2 / coef if coef else reward,
    }
    if q != f:
        slips = {
            "you used info['requested_force']: penalise the force applied, info['force'] (a request beyond "
            "the bound costs the actuator no more than the bound)": reward - coef * q**2,
            "you used info['requested_force'] and |F|: penalise c F^2 of the APPLIED force, info['force']":
                reward - coef * abs(q),
            **slips,
        }
    return slips


def _call_penalty(fn: Callable[..., Any], reward: float, info: dict[str, Any], coef: float) -> tuple[Any, str | None]:
    """``(fn(reward, info, coef), None)``, or ``(None, hint)`` for a key info lacks or a ``^`` for a power."""
    try:
        return fn(reward, info, coef), None
    except KeyError as exc:
        return None, (f"info has no key {exc}: its keys are 'force' (the force applied, in N), 'requested_force' "
                      "and 'clipped'")
    except TypeError as exc:
        if "^" in str(exc):
            return None, "^ is bitwise XOR in Python, not a power: square with ** 2"
        raise


def _check_penalty(fn: Callable[..., Any], reward: float, force: float, requested: float, coef: float) -> str | None:
    info = _info(force, requested)
    before = dict(info)
    got, hint = _call_penalty(fn, reward, info, coef)
    if hint:
        return hint
    where = f"with reward {reward:g}, applied force {force:g} N (requested {requested:g} N), c = {coef:g}"
    if info != before:
        return "penalised_reward changed the info dict it was given: read from it, do not modify it"
    if got is None:
        return "penalised_reward returned None: return the penalised reward, a number"
    hint = _one_number(got)
    if hint:
        return hint
    want = reference_penalised_reward(reward, info, coef)

    def generic(arr: np.ndarray) -> str:
        return f"{where}: got {float(arr):.6g}, expected r - c F^2 = {want:.6g}"

    slips = ((f"{hint} ({where})", value) for hint, value in _penalty_slips(reward, info, coef).items())
    return diagnose(got, want, slips, "the penalised reward", atol=1e-6, rtol=1e-6,  # float32 passes, every slip
                    match=_isclose, nonfinite=generic, otherwise=generic)  # is far larger


def _isclose(a: np.ndarray, b: np.ndarray) -> bool:
    """Two numbers equal to 1e-6, relative or absolute."""
    return math.isclose(float(a), float(b), rel_tol=1e-6, abs_tol=1e-6)


def _one_number(got: object) -> str | None:
    """None if ``got`` is one real number (a float, an int, a numpy number, a 0-d array or tensor)."""
    if isinstance(got, bool | np.bool_):
        return "penalised_reward returned a bool: return the penalised reward, a number"
    if isinstance(got, int | float | np.integer | np.floating):
        return None
    arr = None if isinstance(got, str | bytes) else _array(got)
    if arr is None:
        return f"penalised_reward should return one number, got {type(got).__name__}"
    if isinstance(got, np.ndarray | torch.Tensor) and arr.shape == ():
        return None
    kind = {"ndarray": "an array", "Tensor": "a tensor"}.get(type(got).__name__, f"a {type(got).__name__}")
    return (f"penalised_reward returned {kind} of shape {arr.shape}: return one number (a float, for example "
            "reward - coef * info['force'] ** 2 with plain numbers); the notebook prints it with :7.3f, which "
            "refuses an array")


def case_penalty_no_force(fn: Callable[..., Any]) -> str | None:
    return _check_penalty(fn, 1.0, 0.0, 0.0, 0.1)


def case_penalty_positive_force(fn: Callable[..., Any]) -> str | None:
    return _check_penalty(fn, 1.0, 3.0, 3.0, 0.05)


def case_penalty_negative_force(fn: Callable[..., Any]) -> str | None:
    return _check_penalty(fn, 1.0, -2.5, -2.5, 0.1)  # every slip below gives a different number here


def case_penalty_clipped_request(fn: Callable[..., Any]) -> str | None:
    return _check_penalty(fn, 1.0, 1.0, 4.5, 0.2)


def case_penalty_clipped_negative(fn: Callable[..., Any]) -> str | None:
    return _check_penalty(fn, 0.5, -10.0, -37.0, 0.01)


PENALTY_CASES: list[Case] = [
    case_penalty_no_force,
    case_penalty_negative_force,
    case_penalty_positive_force,
    case_penalty_clipped_request,
    case_penalty_clipped_negative,
]
