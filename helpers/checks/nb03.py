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
the coefficient squared, the survival reward taken as 1...), and the hint names
the slip it matches (``helpers.checks.diagnose``). Every hint is a
``helpers.checks.Hint`` in three steps: the symptom and the idea to revisit in
words, then where in the answer (with the values the case computed), then the
fix (the only step that gives a formula or code). An answer that is infinite or NaN far out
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
from helpers.checks import Case, Hint
from helpers.checks import as_array as _array
from helpers.checks.diagnose import Form, diagnose, first_slip, form_hint
from helpers.distributions import squashed_log_prob as reference_squashed_log_prob

__all__ = [
    "PENALTY_CASES",
    "SQUASH_CASES",
    "reference_penalised_reward",
    "reference_squashed_log_prob",
]

LOG2 = math.log(2.0)


# ------------------------------------------------- 1. tanh log-prob correction
STABLE = ("use the stable form log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)), which never overflows: "
          "log_prob_u - math.log(bound) - 2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))")
JACOBIAN = "log pi(a) = log N(u) - log|da/du| with da/du = B (1 - tanh(u)^2): subtract log B + log(1 - tanh(u)^2)"
CHANGE_OF_VARIABLES = "revisit the change of variables at the start of section 2"
SQUASH_FORM = Form(
    "squashed_log_prob", "tensor", result="the log-probabilities of the squashed actions",
    why="the later cells call .exp() and .tolist() on it, and the policy learns through its gradient",
    shape="one log-probability per sample, like u: nothing sums them", grad="log_prob_u",
    args=("u", "log_prob_u", "bound"), unchanged=("u",), formula=JACOBIAN + "; " + STABLE, revisit=CHANGE_OF_VARIABLES)
"""What squashed_log_prob must return: a tensor like u that keeps the gradient of log_prob_u."""


def _squash_inputs(values: list[float], dtype: torch.dtype, mu: float = 0.3, sigma: float = 2.0):
    """u (no grad, a sample), a parameter mu (leaf), and log N(u; mu, sigma) (with grad to mu)."""
    u = torch.tensor(values, dtype=dtype)
    mu_t = torch.tensor(mu, dtype=dtype, requires_grad=True)
    log_prob_u = torch.distributions.Normal(mu_t, torch.tensor(sigma, dtype=dtype)).log_prob(u)
    return u, mu_t, log_prob_u


def _at(values: list[float], got: np.ndarray, want: np.ndarray, where: str) -> str:
    """Where the answer differs most from the reference (among the finite values): '<where>: at u = .., got .., ...'."""
    finite = np.isfinite(want) & np.isfinite(got)
    i = int(np.argmax(np.where(finite, np.abs(got - want), -1.0)))
    return f"{where}, at u = {float(values[i]):g}: got {got[i]:.6g}, expected {want[i]:.6g}"


def _squash_slips(u: torch.Tensor, lp: torch.Tensor, bound: float, at: str) -> list[tuple[Hint, np.ndarray]]:
    """The values of the usual wrong answers (computed in float64, where they are finite), each with its hint."""
    u64, lp64 = u.detach().double(), lp.detach().double()
    stable = 2.0 * (LOG2 - u64 - F.softplus(-2.0 * u64))  # log(1 - tanh^2)
    logb = math.log(bound)
    factor = "redo the log of the squared denominator of the identity"
    slips = [
        (Hint("the squash changes the density, and your answer leaves it as it was: " + CHANGE_OF_VARIABLES,
              f"{at}: your answer is the Gaussian log-density of u alone, with no Jacobian term", JACOBIAN),
         lp64),
        (Hint("the correction goes the wrong way: squeezing the line into a short interval packs the probability "
              "and raises the density, it does not lower it",
              f"{at}: you add log|da/du| where it must be subtracted", JACOBIAN + " (a minus for both terms)"),
         lp64 + stable + logb),
    ]
    if bound != 1.0:
        slips += [
            (Hint("right for a bound of one newton only: the scale of the bound is part of the Jacobian too",
                  f"{at}: the log B term is missing", "da/du = B (1 - tanh(u)^2), so subtract math.log(bound) as well"),
             lp64 - stable),
            (Hint("the scale of the bound enters with the wrong sign: a wider bound spreads the probability over a "
                  "longer interval and lowers the density",
                  f"{at}: you add log B where it must be subtracted", JACOBIAN),
             lp64 - stable + logb),
        ]
    slips.append((Hint("the scale of the squash is counted twice: revisit the derivative of the squash",
                       f"{at}: you subtract log(2B) where the Jacobian has log B",
                       "the derivative of B tanh(u) is B (1 - tanh(u)^2): subtract log B, not log(2B)"),
                  lp64 - stable - math.log(2 * bound)))
    with np.errstate(divide="ignore", invalid="ignore"):
        one_minus = np.log(np.maximum(1.0 - np.tanh(u64.numpy()), 1e-300))
        of_action = np.log(1.0 - (bound * np.tanh(u64.numpy())) ** 2)
    slips += [
        (Hint("the derivative of the squash is not the one of the hyperbolic tangent: revisit how it differentiates",
              f"{at}: your Jacobian term takes the log of one minus tanh(u), unsquared",
              "d tanh(u)/du = 1 - tanh(u)^2 (squared): " + STABLE),
         lp64.numpy() - one_minus - logb),
        (Hint("the correction of a log-density is the logarithm of the Jacobian, and yours is the Jacobian itself",
              f"{at}: you subtract B (1 - tanh(u)^2), not its log", "subtract log(B (1 - tanh(u)^2)); " + STABLE),
         lp64 - bound * (1.0 - torch.tanh(u64) ** 2)),
        (Hint("one sign inside your stable form is wrong: the answer is right at zero and wrong on either side",
              f"{at}: softplus(2u) where the derivation gives softplus(-2u)", STABLE),
         lp64 - logb - 2.0 * (LOG2 - u64 - F.softplus(2.0 * u64))),
        (Hint("a constant factor is missing from your stable form: " + factor,
              f"{at}: your log(1 - tanh(u)^2) is half the right one (the factor 2 is missing from all three terms)",
              STABLE),
         lp64 - logb - (LOG2 - u64 - F.softplus(-2.0 * u64))),
        (Hint("the factor of your stable form multiplies only part of it: " + factor,
              f"{at}: the factor 2 multiplies log 2 - u but not softplus(-2u)", STABLE),
         lp64 - logb - (2.0 * (LOG2 - u64) - F.softplus(-2.0 * u64))),
    ]
    if bound != 1.0:
        slips.append((_tanh_of_action(at), lp64.numpy() - logb - of_action))
    return [(h, np.asarray(v, dtype=np.float64)) for h, v in slips]


def _tanh_of_action(at: str) -> Hint:
    return Hint("the derivative is taken with respect to the wrong variable: the squash is a function of the "
                "Gaussian sample, not of the force it produces",
                f"{at}: your Jacobian uses the action a = B tanh(u) where it needs tanh(u) (1 - a^2 is negative "
                "where |a| > 1, and its log is NaN)",
                "d tanh(u)/du = 1 - tanh(u)^2 is about u: use tanh(u), not bound * tanh(u); " + STABLE)


def _unstable_forms(u: torch.Tensor, dtype: torch.dtype, bound: float, said: str) -> list[tuple[torch.Tensor, Hint]]:
    """log(1 - tanh(u)^2) written the usual unstable ways, in ``dtype``, each with the hint of what breaks."""
    name = str(dtype).replace("torch.", "")
    big = {torch.float32: (9, 22, 44), torch.float64: (19, 177, 354)}.get(dtype, (19, 177, 354))
    largest = f"{torch.finfo(dtype).max:.2g}"
    e = torch.exp(-2.0 * u)
    far = "your answer is infinite or not a number far from zero, and the exercise asks for a form finite for every "
    with np.errstate(all="ignore"):
        return [
            (torch.log(1.0 - torch.tanh(u) ** 2),
             Hint(far + "sample: one minus the square of the squash rounds to zero there, and its log is minus "
                  "infinity (section 2 says where)",
                  f"{said}: tanh(u) rounds to exactly 1 in {name} for |u| > {big[0]}, so 1 - tanh(u)^2 is 0 "
                  "and its log -inf", STABLE)),
            (torch.log(4.0 * e / (1.0 + e) ** 2),
             Hint(far + "sample: the identity written as it stands squares a number that overflows",
                  f"{said}: you wrote log(4 e^(-2u) / (1 + e^(-2u))^2) as it stands: for u < -{big[1]} the square "
                  f"(1 + e^(-2u))^2 overflows {name} (its largest number is {largest}), and far out e^(-2u) itself",
                  "take the log by hand, log 4 - 2u - 2 log(1 + e^(-2u)), and write log(1 + e^x) as softplus; "
                  + STABLE)),
            (torch.log(4.0 * torch.exp(2.0 * u) / (1.0 + torch.exp(2.0 * u)) ** 2),
             Hint(far + "sample: the identity written as it stands squares a number that overflows",
                  f"{said}: you wrote log(4 e^(2u) / (1 + e^(2u))^2) as it stands: for u > {big[1]} the square "
                  f"(1 + e^(2u))^2 overflows {name} (its largest number is {largest})",
                  "take the log by hand and write log(1 + e^x) as softplus; " + STABLE)),
            (2.0 * (LOG2 - u - torch.log(1.0 + e)),
             Hint(far + "sample: an exponential overflows before its log is taken",
                  f"{said}: log(1 + exp(-2u)) overflows: exp(-2u) is inf in {name} for u < -{big[2]}",
                  "softplus(-2u) is the same log(1 + e^(-2u)) computed without forming e^(-2u): F.softplus(-2.0 * u); "
                  + STABLE)),
            (torch.log(1.0 - (bound * torch.tanh(u)) ** 2), _tanh_of_action(said)),
        ]


def _call_squash(fn: Callable[..., Any], u: torch.Tensor, lp: torch.Tensor,
                 bound: float) -> tuple[Any, tuple[str, ...], Hint | None]:
    """``SQUASH_FORM.call`` of ``fn``, or a hint when torch.log was given the plain float ``bound``."""
    try:
        with np.errstate(all="ignore"):
            return (*SQUASH_FORM.call(fn, u, lp, bound), None)
    except TypeError as exc:
        if "must be Tensor, not float" in str(exc):
            return None, (), Hint("the bound is a plain number, and the logarithm you took of it accepts tensors only",
                                  f"the log B term raised TypeError: {exc}",
                                  "take its log with math.log(bound) (torch.log takes tensors), or write the "
                                  "correction with tensors only")
        raise


def _squash_breakdown(arr: np.ndarray, want: np.ndarray, values: list[float], dtype: torch.dtype, bound: float,
                      where: str) -> Hint:
    """For an answer with NaN or infinity: the unstable form that breaks down where it does, and why."""
    bad = ~np.isfinite(arr)
    said = f"{where}, at u = {float(np.asarray(values)[bad][0]):g} your answer is {arr[bad][0]}"
    u = torch.tensor(values, dtype=dtype)
    forms = ((hint, ~np.isfinite(form.double().numpy())) for form, hint in _unstable_forms(u, dtype, bound, said))
    found = first_slip(bad, ~np.isfinite(want), forms, np.array_equal)
    return found if isinstance(found, Hint) else Hint(
        "your answer is infinite or not a number for some samples: something overflowed or rounded to zero, and the "
        "exercise asks for a form finite for every sample", f"{said}: something overflowed or rounded to 0 there",
        STABLE)


def _where_finite(want: np.ndarray) -> Callable[[np.ndarray, np.ndarray], bool]:
    """A slip's test: the answer equals its output (to 1e-4) wherever the reference is finite."""
    finite = np.isfinite(want)

    def same(arr: np.ndarray, value: np.ndarray) -> bool:
        return value.shape == arr.shape and bool(np.allclose(arr[finite], value[finite], atol=1e-4, rtol=1e-4))

    return same


def _only_small_u(arr: np.ndarray, want: np.ndarray, values: list[float], rtol: float, at: str) -> Hint:
    """The hint for an answer right for |u| <= 1 only (an epsilon or a clamp in the log), else the generic one."""
    big = np.abs(np.asarray(values)) > 1.0
    if big.any() and (~big).any() and np.allclose(arr[~big], want[~big], atol=1e-5, rtol=rtol):
        return Hint("right near zero but wrong far out: something added inside the logarithm, or a clamp, changes "
                    "the correction where the Jacobian is small",
                    f"{at} (an epsilon inside the log, or a clamp, changes the correction where 1 - tanh(u)^2 is "
                    "small)",
                    "drop the epsilon or the clamp; " + STABLE)
    return Hint("your log-probability is not that of the squashed action: " + CHANGE_OF_VARIABLES, at,
                JACOBIAN + "; " + STABLE)


def _lost_gradient(where: str) -> Hint:
    return Hint("the values are right, but the policy could not learn from them: the gradient to its parameters is "
                "lost", where + " (a detach, .numpy(), .item() or a numpy function cuts the graph)",
                "use torch operations on u and log_prob_u only, so that log pi keeps its gradient")


def _check_squash(fn: Callable[..., Any], values: list[float], bound: float, dtype: torch.dtype,
                  where: str) -> str | Hint | None:
    u, _, lp = _squash_inputs(values, dtype)
    got, changed, hint = _call_squash(fn, u, lp, bound)
    hint = hint or form_hint(SQUASH_FORM, got, tuple(u.shape), changed)
    if hint:
        return hint
    arr = np.asarray(_array(got))
    want = reference_squashed_log_prob(u.double(), lp.detach().double(), bound).numpy()
    rtol = 1e-5 if dtype == torch.float64 else 1e-4
    at = _at(values, arr, want, f"log pi(a) {where}")
    return diagnose(got, want, _squash_slips(u, lp, bound, at), f"log pi(a) {where}", atol=1e-5, rtol=rtol,
                    match=_where_finite(want), form=SQUASH_FORM,
                    nonfinite=lambda a: _squash_breakdown(a, want, values, dtype, bound, where),
                    otherwise=lambda a: _only_small_u(a, want, values, rtol, at))


def case_squash_unit_bound(fn: Callable[..., Any]) -> str | Hint | None:
    return _check_squash(fn, [-3.0, -0.5, 0.0, 0.7, 2.0], 1.0, torch.float64, "with B = 1 N")


def case_squash_other_bound(fn: Callable[..., Any]) -> str | Hint | None:
    return _check_squash(fn, [-2.0, -0.1, 0.4, 1.5, 3.0], 2.5, torch.float64, "with B = 2.5 N")


def case_squash_small_bound(fn: Callable[..., Any]) -> str | Hint | None:
    return _check_squash(fn, [-1.0, 0.2, 1.2], 0.5, torch.float64, "with B = 0.5 N")


def case_squash_large_u_float64(fn: Callable[..., Any]) -> str | Hint | None:
    return _check_squash(fn, [-25.0, -4.0, 0.0, 12.0, 25.0], 1.0, torch.float64, "in float64")


def case_squash_large_u_float32(fn: Callable[..., Any]) -> str | Hint | None:
    return _check_squash(fn, [-12.0, -1.0, 0.5, 10.0, 15.0], 2.0, torch.float32, "in float32")


def case_squash_far_out_float32(fn: Callable[..., Any]) -> str | Hint | None:
    """Beyond |u| = 22 the literal identity overflows float32; beyond 44, log(1 + exp(-2u)) does."""
    return _check_squash(fn, [-50.0, -30.0, -23.0, 0.3, 23.0, 30.0, 50.0], 1.5, torch.float32,
                         "in float32, far out")


def case_squash_far_out_float64(fn: Callable[..., Any]) -> str | Hint | None:
    return _check_squash(fn, [-400.0, -200.0, -25.0, 0.0, 12.0, 200.0, 400.0], 1.0, torch.float64,
                         "in float64, far out")


def case_squash_keeps_gradient(fn: Callable[..., Any]) -> str | Hint | None:
    """The gradient to mu must be the Gaussian's: the correction does not depend on mu."""
    u, mu_t, lp = _squash_inputs([-1.0, 0.5, 2.0], torch.float64)
    got = fn(u, lp, 1.5)
    if not (isinstance(got, torch.Tensor) and got.requires_grad):
        return _lost_gradient("with B = 1.5 N: your answer does not require grad")
    (g,) = torch.autograd.grad(got.sum(), mu_t)
    want = ((u - 0.3) / 4.0).sum()
    if not torch.allclose(g, want, atol=1e-8):
        return Hint("the gradient with respect to the policy's mean is wrong: the correction depends on the sample "
                    "only, so it must leave the Gaussian's gradient as it is",
                    f"d log pi / d mu is {g.item():.6g}, expected {want.item():.6g} (did you detach log_prob_u, or "
                    "use mu?)", "subtract a correction computed from u alone from log_prob_u as it is given")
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
RIGHT = "return reward - coef * info['force'] ** 2"
PENALTY_FORM = Form(
    "penalised_reward", "number", result="the penalised reward of this step", dtype="real",
    why="the notebook prints it with :7.3f, which refuses an array",
    shape="one number, the penalised reward of this one step",
    args=("reward", "info", "coef"), unchanged=("info",), formula=RIGHT, revisit="go back to eq. (3.3)")
"""What penalised_reward must return (one number: a float, a numpy number, a 0-d array or tensor), leaving info as
it was."""


def _info(force: float, requested: float) -> dict[str, Any]:
    return {"force": force, "requested_force": requested, "clipped": force != requested}


def _penalty_slips(reward: float, info: dict[str, Any], coef: float, at: str) -> list[tuple[Hint, float]]:
    """The values of the usual wrong answers on these inputs, each with its hint (most specific first)."""
    f, q = float(info["force"]), float(info["requested_force"])

    def h(symptom: str, form: str, fix: str = RIGHT) -> Hint:
        return Hint(symptom, f"{at}, which is {form}", fix)

    slips = [
        (h("the penalty raises the reward: a cost must lower it", "r + c F^2"), reward + coef * f**2),
        (h("your penalty grows in proportion to the force, while eq. (3.3) charges its square", "r - c |F|",
           "square the force instead of taking its absolute value: " + RIGHT), reward - coef * abs(f)),
        (h("your penalty changes sign with the force: a push to the left earns a bonus", "r - c F",
           "square the force: " + RIGHT), reward - coef * f),
        (h("the coefficient is squared along with the force", "r - (c F)^2", "only the force is squared: " + RIGHT),
         reward - (coef * f) ** 2),
        (h("the survival reward is missing: your answer is the penalty alone", "- c F^2"), -coef * f**2),
        (h("the survival reward is missing, and the penalty has the wrong sign", "c F^2"), coef * f**2),
        (h("the reward comes back unchanged: the penalty is missing", "r alone"), reward),
        (h("the reward and the penalty have swapped signs", "c F^2 - r"), coef * f**2 - reward),
        (h("your answer ignores the reward it is given: it is right only when the survival reward is one",
           "1 - c F^2 (the reward taken as 1)", "start from the reward argument: " + RIGHT), 1.0 - coef * f**2),
        (h("the penalty scales the reward instead of being subtracted from it", "r (1 - c F^2)",
           "subtract the penalty: " + RIGHT), reward * (1 - coef * f**2)),
        (h("the force is doubled, not squared", "r - c F * 2", "F ** 2 squares it: " + RIGHT), reward - coef * f * 2),
        (h("the coefficient divides the square of the force instead of multiplying it", "r - F^2 / c"),
         reward - f**2 / coef if coef else reward),
    ]
    if q != f:
        requested = ("your penalty charges the force the policy asked for, not the force the actuator applied "
                     "(think back to your answer before the exercise)")
        fix = ("penalise info['force'], the force applied (a request beyond the bound costs the actuator no more than "
               "the bound): " + RIGHT)
        slips = [(h(requested, "r - c F_requested^2, with info['requested_force']", fix), reward - coef * q**2),
                 (h(requested + ", and in proportion to it rather than to its square",
                    "r - c |F_requested|, with info['requested_force'] and |F|", fix), reward - coef * abs(q)),
                 *slips]
    return slips


def _call_penalty(fn: Callable[..., Any], reward: float, info: dict[str, Any],
                  coef: float) -> tuple[Any, tuple[str, ...], Hint | None]:
    """``PENALTY_FORM.call`` of ``fn``, or a hint for a key info lacks or a ``^`` for a power."""
    try:
        return (*PENALTY_FORM.call(fn, reward, info, coef), None)
    except KeyError as exc:
        return None, (), Hint("the step's information has no entry of that name",
                              f"info has no key {exc}: its keys are 'force' (the force applied, in N), "
                              "'requested_force' and 'clipped'", "the applied force is info['force']")
    except TypeError as exc:
        if "^" in str(exc):
            return None, (), Hint("the operator you used to square the force is not a power in Python",
                                  f"{exc}: ^ is bitwise XOR in Python, not a power", "square with ** 2: " + RIGHT)
        raise


def _check_penalty(fn: Callable[..., Any], reward: float, force: float, requested: float,
                   coef: float) -> str | Hint | None:
    info = _info(force, requested)
    got, changed, hint = _call_penalty(fn, reward, info, coef)
    hint = hint or form_hint(PENALTY_FORM, got, (), changed)
    if hint:
        return hint
    want = reference_penalised_reward(reward, info, coef)
    where = f"with reward {reward:g}, applied force {force:g} N (requested {requested:g} N), c = {coef:g}"
    at = f"{where}: got {float(np.asarray(_array(got))):.6g}, expected {want:.6g}"
    generic = Hint("your penalised reward is not the one of eq. (3.3) for this step", at, RIGHT)
    return diagnose(got, want, _penalty_slips(reward, info, coef, at), "the penalised reward", atol=1e-6, rtol=1e-6,
                    match=_isclose, form=PENALTY_FORM, nonfinite=generic, otherwise=lambda a: generic)


def _isclose(a: np.ndarray, b: np.ndarray) -> bool:
    """Two numbers equal to 1e-6, relative or absolute (float32 passes, every slip is far larger)."""
    return math.isclose(float(a), float(b), rel_tol=1e-6, abs_tol=1e-6)


def case_penalty_no_force(fn: Callable[..., Any]) -> str | Hint | None:
    return _check_penalty(fn, 1.0, 0.0, 0.0, 0.1)


def case_penalty_positive_force(fn: Callable[..., Any]) -> str | Hint | None:
    return _check_penalty(fn, 1.0, 3.0, 3.0, 0.05)


def case_penalty_negative_force(fn: Callable[..., Any]) -> str | Hint | None:
    return _check_penalty(fn, 1.0, -2.5, -2.5, 0.1)  # every slip below gives a different number here


def case_penalty_other_reward(fn: Callable[..., Any]) -> str | Hint | None:
    """A reward that is not 1, and 1 - c F^2 not 0: the reward taken as 1 and r (1 - c F^2) differ here."""
    return _check_penalty(fn, 2.0, -1.5, -1.5, 0.2)


def case_penalty_clipped_request(fn: Callable[..., Any]) -> str | Hint | None:
    return _check_penalty(fn, 1.0, 1.0, 4.5, 0.2)


def case_penalty_clipped_negative(fn: Callable[..., Any]) -> str | Hint | None:
    return _check_penalty(fn, 0.5, -10.0, -37.0, 0.01)


PENALTY_CASES: list[Case] = [
    case_penalty_no_force,
    case_penalty_negative_force,
    case_penalty_positive_force,
    case_penalty_other_reward,
    case_penalty_clipped_request,
    case_penalty_clipped_negative,
]
