"""Hidden cases of notebook 03 (bounded actions).

Two exercises, each with a reference and a list of cases:

* ``squashed_log_prob(u, log_prob_u, bound)``: log pi(a) of a = B tanh(u),
  ``log_prob_u - log B - 2 (log 2 - u - softplus(-2u))`` (eq. 3.1), elementwise,
  with torch tensors, keeping the gradient of ``log_prob_u``;
* ``penalised_reward(reward, info, coef)``: ``reward - coef * info["force"]**2``
  (eq. 3.3), with the APPLIED force.

A wrong answer is compared with the usual slips, recomputed (the correction
missing or added, the log B term missing or of the wrong sign, 1 - tanh(u)
instead of its square, an unstable form that overflows at large |u|, an
epsilon inside the log; the penalty added, |F| for F^2, the requested force,
the coefficient squared...), and the hint names the slip it matches.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from helpers.bounds import penalised_reward as reference_penalised_reward
from helpers.checks import Case, compare
from helpers.checks import as_array as _array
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
    slips["d tanh(u)/du is 1 - tanh(u)^2 (squared), not 1 - tanh(u)"] = lp64.numpy() - one_minus - logb
    slips["that is the Jacobian of tanh, but without the log: subtract log(B (1 - tanh(u)^2))"] = (
        lp64 - bound * (1.0 - torch.tanh(u64) ** 2)
    )
    return {k: np.asarray(v, dtype=np.float64) for k, v in slips.items()}


def _check_squash(fn: Callable[..., Any], values: list[float], bound: float, dtype: torch.dtype,
                  where: str) -> str | None:
    u, mu_t, lp = _squash_inputs(values, dtype)
    got = fn(u.clone(), lp, bound)
    if got is None:
        return "squashed_log_prob returned None: return log pi(a), a tensor like u"
    want = reference_squashed_log_prob(u.double(), lp.detach().double(), bound).numpy()
    arr = _array(got)
    if arr is None:
        return f"squashed_log_prob should return a tensor of numbers, got {type(got).__name__}"
    if arr.shape != want.shape:
        hint = f"squashed_log_prob returned shape {arr.shape} for u of shape {tuple(u.shape)}: work elementwise"
        if arr.shape == ():
            hint += " (do not sum or average over u)"
        return hint
    if not np.all(np.isfinite(arr)):
        bad = float(np.asarray(values)[~np.isfinite(arr)][0])
        return (f"{where}, at u = {bad:g} your answer is {arr[~np.isfinite(arr)][0]}: 1 - tanh(u)^2 rounds to 0 in "
                f"{str(dtype).replace('torch.', '')}; use the stable form 2 (log 2 - u - softplus(-2u))")
    rtol = 1e-5 if dtype == torch.float64 else 1e-4
    if np.allclose(arr, want, atol=1e-5, rtol=rtol):
        if not (isinstance(got, torch.Tensor) and got.requires_grad):
            return ("the values are right but the gradient is lost: use torch operations on u and log_prob_u "
                    "(no .numpy(), .item() or numpy functions) so that log pi keeps its gradient to the policy's "
                    "parameters")
        return None
    finite = np.isfinite(want)
    for hint, value in _squash_slips(u, lp, bound).items():
        if value.shape == arr.shape and np.allclose(arr[finite], value[finite], atol=1e-4, rtol=1e-4):
            return hint
    big = np.abs(np.asarray(values)) > 1.0
    if big.any() and (~big).any() and np.allclose(arr[~big], want[~big], atol=1e-5, rtol=rtol):
        i = int(np.argmax(np.where(big, np.abs(arr - want), 0)))
        return (f"{where}: right for small |u| but at u = {values[i]:g} you return {arr[i]:.6g} instead of "
                f"{want[i]:.6g} (an epsilon inside the log, or a clamp, changes the correction "
                "where 1 - tanh(u)^2 is small); "
                "use 2 (log 2 - u - softplus(-2u))")
    return compare(arr, want, f"log pi(a) {where}", atol=1e-5, rtol=rtol)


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


def _check_penalty(fn: Callable[..., Any], reward: float, force: float, requested: float, coef: float) -> str | None:
    info = _info(force, requested)
    before = dict(info)
    got = fn(reward, info, coef)
    where = f"with reward {reward:g}, applied force {force:g} N (requested {requested:g} N), c = {coef:g}"
    if info != before:
        return "penalised_reward changed the info dict it was given: read from it, do not modify it"
    if got is None:
        return "penalised_reward returned None: return the penalised reward, a number"
    arr = _array(got)
    if arr is None or arr.size != 1:
        return f"penalised_reward should return one number, got {type(got).__name__}"
    value = float(arr.reshape(()))
    want = reference_penalised_reward(reward, info, coef)
    if math.isclose(value, want, rel_tol=1e-9, abs_tol=1e-9):
        return None
    for hint, slip in _penalty_slips(reward, info, coef).items():
        if math.isclose(value, slip, rel_tol=1e-9, abs_tol=1e-9):
            return f"{hint} ({where})"
    return f"{where}: got {value:.6g}, expected r - c F^2 = {want:.6g}"


def case_penalty_no_force(fn: Callable[..., Any]) -> str | None:
    return _check_penalty(fn, 1.0, 0.0, 0.0, 0.1)


def case_penalty_positive_force(fn: Callable[..., Any]) -> str | None:
    return _check_penalty(fn, 1.0, 3.0, 3.0, 0.05)


def case_penalty_negative_force(fn: Callable[..., Any]) -> str | None:
    return _check_penalty(fn, 1.0, -2.0, -2.0, 0.1)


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
