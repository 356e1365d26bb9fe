"""Hidden cases of notebook 02 (REINFORCE).

Four exercises, each with a reference, a ``Form`` (what its answer must be before its values are compared)
and a list of cases:

* ``discounted_returns(rewards, gamma) -> np.ndarray``: the returns-to-go
  ``G_t = sum_{k>=t} gamma^(k-t) r_k`` of one episode, shape ``(T,)``, a numpy
  array of floats (a list is refused: the notebook goes on to compute
  ``G - b`` and ``G.mean()``). Reference: ``helpers.returns.discounted_returns``.
* ``normalise_returns(returns) -> np.ndarray``: the normalised returns
  ``(G_t - mean G) / (std G + 1e-8)`` of one episode, the std over its T steps
  (ddof=0), shape ``(T,)``, a numpy array of floats; the 1e-8 maps a constant
  return to 0. Reference: ``helpers.returns.normalise``, what ``train`` uses.
* ``reinforce_loss(log_probs, returns, baseline, b=20.0, values=None)``: the
  course's loss ``-(1/T) sum_t w_t log pi(A_t|S_t)`` as a 0-d torch tensor,
  with ``w_t`` the return (``'none'``), ``G_t - b`` (``'constant'``), the
  normalised return ``(G_t - mean G) / (std G + 1e-8)`` with the std over the
  T steps, as np.std and ``train`` (``'normalised'``), or ``G_t - V(S_t)``
  with ``V`` detached (``'value'``). Reference: ``helpers.reinforce.reinforce_loss``.
* ``reinforce(config, seed, episodes) -> list[float]``: the training loop, one
  update per episode, seeded as ``train`` is; it returns each training
  episode's undiscounted return. Each case trains it and ``train`` from the
  same seed for a few episodes (on a reward with a small power penalty, so that
  any change of the policy shows in the returns) and compares them episode by
  episode. Reference: ``train``'s returns (``reference_reinforce``).

When an answer is wrong, the case recomputes the usual slips (an off-by-one in
the discount, a forward instead of a backward sum, a flipped sign, a sum for
the mean, half of the normalisation, a critic that is not detached, gradients
never cleared, a policy copy never synced...) and names the one the answer
matches (``helpers.checks.diagnose``: the form first, then the slips, then
where the answer differs), in three steps (``helpers.checks.Hint``). The loop's
slips are replayed by ``helpers.checks.loop_slips``; the check also watches the
env's resets and steps, the generators the actions are drawn from and the
policy's syncs, which name the slips the returns alone cannot tell apart.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Iterator
from dataclasses import replace
from typing import Any

import numpy as np
import torch

from helpers.checks import Case, Hint, compare
from helpers.checks import loop_slips as loop
from helpers.checks.diagnose import Form, diagnose, first_slip, form_hint, kind_of
from helpers.reinforce import ReinforceConfig, train
from helpers.reinforce import reinforce_loss as reference_reinforce_loss
from helpers.returns import NORMALISE_EPS as EPS  # the reference's guard, which the slips keep
from helpers.returns import discounted_returns as reference_discounted_returns
from helpers.returns import normalise as reference_normalise_returns

__all__ = [
    "DISCOUNTED_RETURNS_CASES",
    "NORMALISE_RETURNS_CASES",
    "NORMALISE_RETURNS_INPUTS",
    "REINFORCE_CASES",
    "REINFORCE_LOSS_CASES",
    "reference_discounted_returns",
    "reference_normalise_returns",
    "reference_reinforce",
    "reference_reinforce_loss",
]

ATOL, RTOL = 1e-6, 1e-5
Slips = list[tuple[Hint, Any]]


# ------------------------------------------------------ 1. discounted returns
RETURNS_FORM = Form(
    "discounted_returns", "array", result="the returns-to-go, one per step",
    why="the next cells compute G - b and G.mean() on it, and your loop torch.as_tensor(G)",
    shape="one G_t per step of the episode", unchanged=("rewards",),
    formula="G_t = r_t + gamma G_{t+1} from the last step back (G_T = 0)")
BACKWARDS = "loop backwards: for t in reversed(range(T)): g = rewards[t] + gamma * g; G[t] = g"


def _returns_slips(r: np.ndarray, gamma: float) -> Slips:
    """What the usual slips return for rewards ``r`` and discount ``gamma``, each with its hint."""
    T = len(r)
    ref = reference_discounted_returns(r, gamma)
    t = np.arange(T)
    k_minus_t = t[None, :] - t[:, None]  # [t, k] -> k - t
    later, earlier = k_minus_t >= 0, k_minus_t <= 0
    from_start = "each G_t sums the rewards up to step t, where the return-to-go sums those from t to the episode's end"
    slips: Slips = [
        (Hint("each return-to-go is discounted once too often: the first reward of a return counts in full",
              "the discount of the first term: every G_t comes out gamma times too small",
              "G_t = r_t + gamma G_{t+1}: add r_t as it is (gamma^(k-t), not gamma^(k-t+1))"), gamma * ref),
        (Hint("no discount: the returns-to-go are not discounted, where at each step back the future return is "
              "multiplied by the discount gamma", "the recursion: the future return is added without gamma",
              "G_t = r_t + gamma G_{t+1}"),
         np.cumsum(r[::-1])[::-1]),
        (Hint("the discount multiplies the reward instead of the future return",
              "the recursion: gamma multiplies r_t, and G_{t+1} is added as it is",
              "G_t = r_t + gamma * G_{t+1}, not gamma * r_t + G_{t+1}"), gamma * np.cumsum(r[::-1])[::-1]),
        (Hint("the right numbers come out in reverse order: the last step's return comes first",
              "the end of the function: G was built from the last step back and not turned around",
              "reverse it before returning, G[::-1].copy(), or write each value into G[t]"), ref[::-1].copy()),
        (Hint("the discount is counted from the start of the episode, where a return-to-go counts it from its own "
              "step", "the power of gamma: gamma^k of the episode's step k, not gamma^(k-t)",
              "G_t = sum over k >= t of gamma^(k-t) r_k"),
         (np.where(later, gamma ** np.maximum(t, 0)[None, :], 0.0) * r[None, :]).sum(1)),
        (Hint("the discount is counted from the end of the episode: the nearest reward gets no discount, later "
              "ones more", "the power of gamma: it counts the steps to the end of the episode",
              "G_t = sum over k >= t of gamma^(k-t) r_k: gamma^0 for r_t"),
         (np.where(later, gamma ** (T - 1 - t)[None, :], 0.0) * r[None, :]).sum(1)),
        (Hint(from_start, "the direction of the sum: it runs forwards from the start of the episode", BACKWARDS),
         (np.where(earlier, gamma ** np.abs(k_minus_t).astype(float), 0.0) * r[None, :]).sum(1)),
        (Hint(from_start, "the direction of the sum (forwards from the start) and the power gamma^k of the "
              "episode's step", BACKWARDS),
         (np.where(earlier, gamma ** t.astype(float)[None, :], 0.0) * r[None, :]).sum(1)),
        (Hint("every entry is the return of the whole episode: each G_t starts at its own step",
              "the running return: each entry holds G_0", "G_t = r_t + gamma G_{t+1}, one value per step, from the "
                                                           "last step back"), np.full(T, ref[0]) if T else ref),
        (Hint("each entry holds the return from the next step on, and the last one is 0: the reward of its own "
              "step is missing", "the order in the loop: G[t] is stored before r_t is added",
              "update the running return first, then store it: g = rewards[t] + gamma * g; G[t] = g"),
         np.append(ref[1:], 0.0) if T else ref),
    ]
    slips += [
        (Hint("the result ignores the discount it is given: a discount is written into the function",
              f"it looks like gamma = {hard} was written in (this case's gamma is {gamma:g})",
              "use the argument gamma wherever the function discounts"), reference_discounted_returns(r, hard))
        for hard in (0.98, 0.99, 0.9)
        if abs(hard - gamma) > 1e-9
    ]
    return slips


def _only_g0(got: object, want: np.ndarray) -> Hint | None:
    """The hint for one number that is G_0, where the array of every G_t was expected; else None."""
    one = kind_of(got) == "number" or (isinstance(got, np.ndarray) and got.size == 1 and len(want) > 1)
    if not one or len(want) < 2 or kind_of(np.asarray(got).reshape(-1)[0]) != "number":
        return None
    value = float(np.asarray(got).reshape(-1)[0])
    if not np.isclose(value, want[0], atol=ATOL, rtol=RTOL):
        return None
    return Hint("discounted_returns gives back only the return of the whole episode, where it should give one per "
                "step", f"it returned one number, {value:.6g}, which is G_0; expected shape ({len(want)},)",
                "return G_t for every step t: an array of shape (T,), with G_0 first")


def _check_returns(fn: Callable[..., object], rewards: object, gamma: float, where: str) -> str | Hint | None:
    """None if ``fn`` gives the returns-to-go of ``rewards``; else its form's hint, its slip's, or where it differs."""
    r = np.asarray(rewards, dtype=np.float64)
    want = reference_discounted_returns(r, gamma)
    given = list(rewards) if isinstance(rewards, list) else np.array(rewards)  # a copy per call
    got = fn(given, gamma)
    changed = () if np.array_equal(np.asarray(given, dtype=np.float64), r) else ("rewards",)
    return (None if changed else _only_g0(got, want)) or diagnose(
        got, want, _returns_slips(r, gamma), f"G {where}", atol=ATOL, rtol=RTOL, form=RETURNS_FORM, changed=changed)


def _returns_case(rewards: object, gamma: float, where: str) -> Case:
    def case(fn: Callable[..., object]) -> str | Hint | None:
        return _check_returns(fn, rewards, gamma, where)

    case.__name__ = f"case_returns_{where.replace(' ', '_')}"
    return case


_RNG = np.random.default_rng(2023)
_RANDOM_REWARDS = np.round(_RNG.normal(0.0, 2.0, size=12), 3)

DISCOUNTED_RETURNS_CASES: list[Case] = [
    _returns_case(np.array([1.0, 2.0, 3.0]), 0.5, "for rewards [1, 2, 3] with gamma = 0.5"),
    _returns_case(np.array([1.0, 0.5, 2.0, 1.0]), 0.9, "for rewards [1, 0.5, 2, 1] with gamma = 0.9"),
    _returns_case(np.ones(30), 0.98, "for a 30-step CartPole episode (reward 1 per step) with gamma = 0.98"),
    _returns_case(_RANDOM_REWARDS, 0.9, "for 12 random rewards (some negative) with gamma = 0.9"),
    _returns_case([1, 0, 2, 1], 0.5, "for rewards given as a list of ints [1, 0, 2, 1] with gamma = 0.5"),
    _returns_case(np.array([1.0, -1.0, 2.0]), 0.0, "with gamma = 0 (G_t = r_t)"),
    _returns_case(np.array([1.0, -1.0, 2.0]), 1.0, "with gamma = 1 (G_t = the sum of the rewards from t on)"),
    _returns_case(np.array([5.0]), 0.9, "for the one-step episode [5.0]"),
]


# ---------------------------------------------------- 1b. normalised returns
NORMALISE_FORM = Form(
    "normalise_returns", "array", result="the normalised returns, one weight per step",
    why="the next cell computes w.mean() and w.std() on it", shape="one weight per step, as G",
    unchanged=("returns",), formula="w_t = (G_t - mean G) / (std G + 1e-8), the std over the T steps (ddof=0)")
NORMALISED = "w = (G - G.mean()) / (G.std() + 1e-8)"


def _normalise_slips(G: np.ndarray) -> Slips:
    """What the usual slips return for the returns ``G``, each with its hint (most specific first)."""
    centred = G - G.mean()
    std1 = G.std(ddof=1) if len(G) > 1 else np.nan
    not_centred = "the returns are scaled but not centred: normalising first subtracts the episode's mean"
    slips: Slips = [
        (Hint("the spread is taken over T - 1 steps, where the normalised returns use the std over the episode's "
              "T steps", "the std: ddof=1, the default of torch and pandas",
              f"numpy's default std, ddof=0: {NORMALISED}"), centred / (std1 + EPS)),
        (Hint(not_centred, "the numerator: G is divided by its std as it is", f"centre first: {NORMALISED}"),
         G / (G.std() + EPS)),
        (Hint(not_centred + ", and the spread is taken over T - 1 steps", "the numerator, G as it is, and the std, "
              "with ddof=1", f"{NORMALISED}, with the std over the T steps (ddof=0)"), G / (std1 + EPS)),
        (Hint("the returns are centred but not scaled: the normalised returns have a spread of one",
              "the division by the std is missing", NORMALISED), centred),
        (Hint("the centred returns are divided by their variance, where normalising divides by their standard "
              "deviation", "the denominator: the variance, not the std", NORMALISED), centred / (G.var() + EPS)),
        (Hint("the weights have the wrong sign: returns above the episode's mean must get positive weights",
              "the numerator: the mean minus G_t, not G_t minus the mean", NORMALISED),
         -centred / (G.std() + EPS)),
        (Hint("that is min-max scaling into 0 to 1: normalising subtracts the episode's mean and divides by its "
              "spread", "the numerator and the denominator: the minimum and the range of G", NORMALISED),
         (G - G.min()) / (G.max() - G.min() + EPS)),
        (Hint("the small guard against a zero spread sits inside the square root, where it is added to the std",
              "the denominator: the square root of var G + 1e-8",
              "divide by G.std() + 1e-8, not by np.sqrt(G.var() + 1e-8)"), centred / np.sqrt(G.var() + EPS)),
    ]
    if G.std() > 0:
        slips.append((Hint("the small guard against a zero spread is missing, so a constant return would give NaN",
                           "the denominator: std G alone", "divide by G.std() + 1e-8: it keeps the weights of a "
                                                           "constant return at 0"), centred / G.std()))
    return slips


def _nonfinite_hint(G: np.ndarray, where: str) -> Hint | None:
    if np.ptp(G) > 0:
        return None  # diagnose's own words
    return Hint("normalise_returns gives NaN or infinity when every return of the episode is the same: a zero spread "
                "must give weights of 0", f"the division by the std {where}: every G_t is the same there, so std G "
                                          "is 0", "divide by std G + 1e-8 (the std over the T steps, ddof=0)")


def _check_normalise(fn: Callable[..., object], G: np.ndarray, where: str) -> str | Hint | None:
    """None if ``fn`` normalises ``G`` as the course does; else its form's hint, its slip's, or where it differs."""
    given = G.copy()
    got = fn(given)
    changed = () if np.array_equal(given, G) else ("returns",)
    return diagnose(got, reference_normalise_returns(G), _normalise_slips(G), f"w {where}", atol=ATOL, rtol=RTOL,
                    form=NORMALISE_FORM, changed=changed, nonfinite=lambda _: _nonfinite_hint(G, where))


def _normalise_case(G: np.ndarray, where: str) -> Case:
    def case(fn: Callable[..., object]) -> str | Hint | None:
        return _check_normalise(fn, np.asarray(G, dtype=np.float64), where)

    case.__name__ = f"case_normalise_{where.replace(' ', '_')}"
    return case


NORMALISE_RETURNS_INPUTS: list[tuple[np.ndarray, str]] = [
    (np.array([1.0, 2.0, 3.0, 4.0]), "for G = [1, 2, 3, 4]"),
    (reference_discounted_returns(np.ones(30), 0.98),
     "for a 30-step CartPole episode (reward 1 per step) with gamma = 0.98"),
    (np.round(np.random.default_rng(7).normal(0.0, 3.0, size=12), 3), "for 12 random returns (some negative)"),
    (np.array([0.0, 1e-4, 2e-4, 3e-4]), "for G = [0, 1e-4, 2e-4, 3e-4] (std about 1e-4)"),
    (np.full(5, 7.0), "when every G_t is 7 (std 0)"),
    (np.array([5.0]), "for a one-step episode, G = [5]"),
]
"""The returns of the cases, easiest first, each with the words that say where."""

NORMALISE_RETURNS_CASES: list[Case] = [_normalise_case(G, where) for G, where in NORMALISE_RETURNS_INPUTS]
"""Each case also checks that the returns passed in are left as they were."""


# ------------------------------------------------------------ 2. the loss
LOSS_FORM = Form(
    "reinforce_loss", "tensor", result="the loss, one number", why="loss.backward() must reach the policy through it",
    shape="the mean over the episode's steps, as the course's loss is", grad="log_probs",
    unchanged=("returns",), formula="loss = -(1/T) sum_t w_t log pi_t, with the weights w_t of the baseline")
MEAN_LOSS = "-(log_probs * w).mean()"


def _weights(G: np.ndarray, baseline: str, b: float, v: np.ndarray | None, unbiased: bool = False) -> np.ndarray:
    if baseline == "none":
        return G
    if baseline == "constant":
        return G - b
    if baseline == "normalised":
        return (G - G.mean()) / (G.std(ddof=1 if unbiased else 0) + 1e-8)
    assert v is not None
    return G - v


def _weight_slips(G: np.ndarray, baseline: str, b: float, v: np.ndarray | None) -> list[tuple[Hint, np.ndarray]]:
    """The weights of the usual slips of ``baseline``, each with its hint."""
    where = f"the weights of baseline={baseline!r}"
    fix = {"none": "w = returns for baseline='none'", "constant": "w = returns - b, with the argument b",
           "normalised": "w = (returns - returns.mean()) / (returns.std(unbiased=False) + 1e-8)",
           "value": "w = returns - values.detach()"}[baseline]

    def h(symptom: str, at: str = where) -> Hint:
        return Hint(symptom, at, fix)

    if baseline == "none":
        return [(h("with no baseline the weights are the returns as they are, but something was subtracted"), G - b),
                (h("with no baseline the weights are the returns as they are, but they were normalised"),
                 _weights(G, "normalised", b, v))]
    if baseline == "constant":
        out = [(h("the constant baseline was not subtracted from the returns"), G),
               (h("the baseline was added to the returns instead of subtracted"), G + b),
               (h("the weights have the wrong sign: the baseline minus the return, not the return minus it"), b - G),
               (h("the constant baseline subtracts b only, but the weights were also divided by the returns' "
                  "spread"), (G - b) / G.std())]
        if abs(b - 20.0) > 1e-9:
            out.append((h("the baseline is written into the function, not taken from its argument",
                          f"the weights use b = 20, while this case's b is {b:g}"), G - 20.0))
        return out
    if baseline == "normalised":
        out = [(Hint("the normalised weights divide by the spread over T - 1 steps, where the course takes it over "
                     "the episode's T steps", "the std: torch's std divides by T - 1 by default (unbiased=True)",
                     "returns.std(unbiased=False) + 1e-8, as np.std and train do"),
                _weights(G, baseline, b, v, unbiased=True)),
               (h("the returns were not normalised"), G)]
        for ddof in (0, 1):  # np.std's and torch's default
            out += [(h("the returns were scaled but not centred: the normalised weights subtract the episode's mean "
                       "first"), G / G.std(ddof=ddof)),
                    (h("the centred returns were divided by their variance, not by their standard deviation"),
                     (G - G.mean()) / G.var(ddof=ddof))]
        return out + [(h("the returns were centred but not divided by their spread"), G - G.mean()),
                      (h("the normalised weights subtract the constant b instead of the episode's mean"),
                       (G - b) / G.std())]
    assert v is not None
    return [(h("the critic's values were not subtracted from the returns"), G),
            (h("the value baseline subtracts the critic's values, but the constant b was subtracted"), G - b),
            (h("the weights have the wrong sign: the values minus the returns"), v - G),
            (h("the critic's values were added to the returns instead of subtracted"), G + v)]


def _loss_slips(G: np.ndarray, lp: np.ndarray, baseline: str, b: float, v: np.ndarray | None) -> Slips:
    """The loss values of the usual slips, each with its hint."""
    T = len(G)
    w = _weights(G, baseline, b, v)

    def loss(weights: np.ndarray) -> float:
        return float(-(lp * weights).mean())

    return [
        (Hint("the loss has the wrong sign: gradient descent on it makes the actions with a positive weight less "
              "likely", "the sign in front of the mean", f"loss = -mean_t(w_t log pi_t), {MEAN_LOSS}"), -loss(w)),
        (Hint("the loss sums over the episode's steps, where the course's loss is the mean over them",
              "the reduction: a sum, not a mean", f"{MEAN_LOSS}, or divide the sum by T"), T * loss(w)),
        (Hint("the loss sums over the steps where the course takes the mean, and its sign is flipped",
              "the reduction and the sign", MEAN_LOSS), -T * loss(w)),
    ] + [(hint, loss(weights)) for hint, weights in _weight_slips(G, baseline, b, v)]


def _episode(seed: int, T: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """log pi (T,) float32 like the policy's, returns G (T,) float64 like the notebook's, values (T,) float32."""
    g = torch.Generator().manual_seed(seed)
    rewards = np.ones(T) if seed % 2 == 0 else np.round(np.random.default_rng(seed).uniform(0.0, 2.0, T), 3)
    G = torch.as_tensor(reference_discounted_returns(rewards, 0.98), dtype=torch.float64)
    log_probs = -1.6 - torch.rand(T, generator=g)  # log N(a; mu, 5) is about -1.6 at a = mu
    values = (G + 4.0 * torch.randn(T, generator=g, dtype=torch.float64)).float()
    return log_probs, G, values


def _loss_gradient_hint(got: torch.Tensor, log_probs: torch.Tensor, values: torch.Tensor | None, w: np.ndarray,
                        where: str) -> Hint | None:
    """The hint if the right loss value does not have the right gradient: -w_t / T into log_probs, none into V."""
    inputs = (log_probs, values) if values is not None else (log_probs,)
    grads = torch.autograd.grad(got.reshape(()), inputs, allow_unused=True)
    if grads[0] is None:
        return Hint("no gradient flows back from the loss to the log-probabilities, so the update cannot change the "
                    "policy", "the loss is built from a copy of log_probs, not from log_probs itself",
                    "keep the loss a torch expression of log_probs")
    hint = compare(grads[0], -w / len(w), f"the gradient of your loss with respect to log_probs {where}", 1e-6, 1e-3)
    if hint:
        return Hint("the loss has the right value but the wrong gradient: its weights must be constants",
                    hint + " (it should be -w_t / T)", f"weights without a gradient of their own: {MEAN_LOSS}")
    if values is not None and grads[1] is not None and bool(grads[1].abs().max() > 0):
        return Hint("the policy's loss also sends a gradient into the critic's values: for the policy the weights "
                    "are constants", "the values in the weights are not detached",
                    "w = returns - values.detach(): the critic learns only from its own loss (G_t - V(S_t))^2")
    return None


def _check_loss(fn: Callable[..., object], baseline: str, b: float, seed: int, T: int,
                where: str) -> str | Hint | None:
    """None if ``fn``'s loss and its gradient are the reference's; else the form's hint, the slip's, or the values."""
    lp0, G0, v0 = _episode(seed, T)
    log_probs = lp0.clone().requires_grad_(True)
    returns = G0.clone()
    values = v0.clone().requires_grad_(True) if baseline == "value" else None
    got = fn(log_probs, returns, baseline, b=b, values=values)
    changed = () if torch.equal(returns, G0) else ("returns",)
    lp_np, G_np = lp0.numpy().astype(np.float64), G0.numpy()
    v_np = v0.numpy().astype(np.float64) if baseline == "value" else None
    want = float(reference_reinforce_loss(lp0.double(), G0, baseline, b, v0))

    def otherwise(value: np.ndarray) -> Hint:
        return Hint("reinforce_loss gives another value than the course's loss, and none of the usual slips explains "
                    "it", f"the loss {where}: got {float(value):.6g}, expected {want:.6g}", LOSS_FORM.formula)

    hint = diagnose(got, want, _loss_slips(G_np, lp_np, baseline, b, v_np), f"the loss {where}", atol=1e-5,
                    rtol=1e-4, form=LOSS_FORM, changed=changed, otherwise=otherwise)
    if hint is not None:
        return hint
    assert isinstance(got, torch.Tensor)
    return _loss_gradient_hint(got, log_probs, values, _weights(G_np, baseline, b, v_np), where)


def _loss_case(baseline: str, b: float, seed: int, T: int) -> Case:
    where = f"for baseline={baseline!r}" + (f" with b = {b:g}" if baseline == "constant" else "") + f", T = {T}"

    def case(fn: Callable[..., object]) -> str | Hint | None:
        return _check_loss(fn, baseline, b, seed, T, where)

    case.__name__ = f"case_loss_{baseline}_{seed}"
    return case


def case_loss_unknown_baseline(fn: Callable[..., object]) -> Hint | None:
    """A misspelt baseline must raise, not fall through to some other variant."""
    lp, G, _ = _episode(0, 5)
    try:
        fn(lp.clone().requires_grad_(True), G.clone(), "normalized", b=20.0, values=None)
    except Exception:  # noqa: BLE001 - any error stops a typo; a ValueError says best why
        return None
    return Hint("a misspelt baseline name is accepted, so a typo would silently train another variant",
                "the end of the branches on baseline: 'normalized' (with a z) fell through to one of them",
                "raise a ValueError for a name the function does not know: else: raise ValueError(...)")


def case_loss_normalised_equal_returns(fn: Callable[..., object]) -> Hint | None:
    """Every G_t equal (std 0, e.g. a one-step episode): the 1e-8 keeps the normalised weights at 0, not NaN."""
    lp = (-1.6 - torch.linspace(0.0, 1.0, 5)).requires_grad_(True)
    returns = torch.full((5,), 7.0, dtype=torch.float64)
    value = _as_number(fn(lp, returns, "normalised", b=20.0, values=None))
    if value is None:
        return None  # the other cases say what is wrong with the type
    if not np.isfinite(value):
        return Hint("when every return of an episode is the same, the loss is NaN or infinite: a zero spread must "
                    "give weights of 0", f"the loss for five equal returns (std 0, as in a one-step episode): "
                                         f"{value}", "divide by std G + 1e-8, not by std G")
    if abs(value) > 1e-6:
        return Hint("when every return of an episode is the same, the normalised weights are all 0, and so is the "
                    "loss", f"the loss for five equal returns: got {value:.6g}, expected 0",
                    "w = (G - mean G) / (std G + 1e-8), which is 0 when every G_t is the same")
    return None


def _as_number(x: object) -> float | None:
    """``x`` as a float if it is one number (a 0-d or one-element tensor or array, a Python number), else None."""
    if isinstance(x, torch.Tensor):
        return float(x.detach().double().reshape(-1)[0]) if x.numel() == 1 and not x.is_complex() else None
    if isinstance(x, np.ndarray):
        real = np.issubdtype(x.dtype, np.integer) or np.issubdtype(x.dtype, np.floating)
        return float(x.reshape(-1)[0]) if x.size == 1 and real else None
    if isinstance(x, (numbers.Real, np.integer, np.floating)) and not isinstance(x, bool):
        return float(x)
    return None


REINFORCE_LOSS_CASES: list[Case] = [
    _loss_case("none", 20.0, 0, 40),
    _loss_case("constant", 20.0, 2, 40),
    _loss_case("constant", 10.0, 3, 25),
    _loss_case("normalised", 20.0, 4, 40),
    _loss_case("normalised", 20.0, 5, 17),
    case_loss_normalised_equal_returns,
    _loss_case("value", 20.0, 6, 40),
    _loss_case("value", 20.0, 7, 12),
    case_loss_unknown_baseline,
]


# ------------------------------------------------------------ 3. the loop
PENALTY: tuple[Any, ...] = (("action_penalty", {"coef": 0.05, "kind": "power"}),)
"""A reward that varies with the state, 1 - 0.05 |F x_dot| per step: any change of the policy shows in the returns."""

RTOL_LOOP = 3e-6
"""Returns agree within this (relative, and absolute below 1): a loop that computes the same numbers in another
order (a float32 G, torch's mean for numpy's) stays within 3e-7 over a case; the slips move them by 1e-5 or more."""

LOOP_FORM = Form("reinforce", "list", result="the list of the episodes' returns", dtype="real",
                 why="the later cells slice it (returns[-100:]) and average it")


def reference_reinforce(config: ReinforceConfig, seed: int, episodes: int) -> list[float]:
    """The training returns of ``helpers.reinforce.train`` for ``episodes`` episodes: exercise 3's reference."""
    return list(train(replace(config, episodes=episodes, test_episodes=0), seed).returns)


def _count_hint(n: int, episodes: int, config_episodes: int) -> Hint | None:
    if n == episodes:
        return None
    if n == config_episodes:
        return Hint("the loop trained for the config's number of episodes instead of the number it was given",
                    f"the loop's range: {n} episodes, config.episodes; the argument episodes is {episodes} here",
                    "for episode in range(episodes):")
    if n > episodes:
        return Hint("the list holds more values than there are episodes: one return per episode, once it has ended",
                    f"the list has {n} values for {episodes} episodes: something is appended inside the episode",
                    loop.RECORD_FIX)
    return Hint("the list holds fewer values than there are episodes", f"{n} values for {episodes} episodes",
                f"one return per episode: {loop.RECORD_FIX}")


def _as_returns(got: object, episodes: int, config_episodes: int) -> tuple[np.ndarray | None, Hint | None]:
    """The student's returns as a float array, or a hint about their form and number."""
    hint = form_hint(LOOP_FORM, got, None)
    if hint:
        return None, hint
    assert isinstance(got, (list, tuple, np.ndarray))  # what form_hint lets through
    items = list(got)
    hint = _count_hint(len(items), episodes, config_episodes)
    if hint:
        return None, hint
    arr = np.array([float(x) for x in items], dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        return None, Hint("a return is NaN or infinite, where each episode's return is the sum of its rewards",
                          f"the returns: {arr[~np.isfinite(arr)][:3]}", loop.RECORD_FIX)
    return arr, None


def _agree(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= RTOL_LOOP * np.maximum(1.0, np.abs(b))))


def _run_loop(fn: Callable[..., object], config: ReinforceConfig, seed: int,
              episodes: int) -> tuple[np.ndarray | None, Hint | None, loop.Seen]:
    """Run the student's loop, watched, with a config whose ``episodes`` is not the argument's: its returns as an
    array, or the hint for the error it raised or for what it returned, and what the watch saw."""
    given = replace(config, episodes=episodes + 2)  # the argument says how many; config.episodes must not
    with loop.watching(config) as seen:
        try:
            got = fn(given, seed, episodes)
        except RuntimeError as exc:
            hint = loop.EMPTY_EPISODE if seen.empty_episode(finished=False) else loop.error_hint(exc, config)
            if hint is None:
                raise
            return None, hint, seen
    arr, hint = _as_returns(got, episodes, given.episodes)
    return arr, hint, seen


def _replays(config: ReinforceConfig, seed: int, episodes: int,
             seen: loop.Seen) -> Iterator[tuple[Hint, np.ndarray]]:
    """Each slip that can show with ``config`` and runs there, with its hint and returns (replayed when needed)."""
    for name in loop.replays(config):
        try:
            value = np.array(loop.play(config, seed, episodes, name))
        except Exception:  # noqa: BLE001 - a slip that cannot run here cannot be the student's
            continue
        hint = loop.SLIPS[name].hint
        assert hint is not None
        yield (loop.NO_SYNC if name == "no step" and seen.syncs <= 1 else hint), value  # one sync when built


def _parting_hint(got: np.ndarray, want: np.ndarray, where: str) -> Hint:
    """Where the student's returns first differ from train's, and what that episode points to."""
    k = int(np.argmax(np.abs(got - want) > RTOL_LOOP * np.maximum(1.0, np.abs(want))))
    if k == 0:
        return Hint("the very first episode already differs from train's, before any update: only its start and "
                    "its actions matter there", f"episode 1 {where}: return {got[0]:.6g}, train's {want[0]:.6g}",
                    "reset with seed=seed, act with policy.sample(obs, rng) and send its action to env.step")
    return Hint("the first episodes agree with train's and a later one does not: the env is reset and the actions "
                "drawn as train does, so the mistake is in the update between the episodes",
                f"episode {k + 1} differs {where} (return {got[k]:.6g}, train's {want[k]:.6g}; the first {k} agree): "
                "the returns-to-go, the loss, zero_grad, backward, step and sync",
                "G = discounted_returns(rewards, config.gamma); loss = reinforce_loss(...); " + loop.BACKWARD_ORDER)


def _check_loop(fn: Callable[..., object], config: ReinforceConfig, seed: int, episodes: int,
                where: str) -> str | Hint | None:
    """None if ``fn`` trains as ``train`` does; else the hint of its error, its episodes, resets and generators, its
    seeding, its slip, or the episode where the two runs part."""
    want = np.array(reference_reinforce(config, seed, episodes))
    got, hint, seen = _run_loop(fn, config, seed, episodes)
    if hint:
        return hint
    assert got is not None
    if _agree(got, want):
        return None
    hint = ((loop.EMPTY_EPISODE if seen.empty_episode() else None) or loop.reset_hint(seen.resets, seed, episodes)
            or loop.rng_hint(seen, episodes))
    if hint:
        return hint
    again, _, _ = _run_loop(fn, config, seed, episodes)
    if again is None or not _agree(again, got):
        return loop.UNSEEDED
    return first_slip(got, want, _replays(config, seed, episodes, seen), _agree) or _parting_hint(got, want, where)


def _loop_case(name: str, config: ReinforceConfig, seed: int, episodes: int, where: str) -> Case:
    def case(fn: Callable[..., object]) -> str | Hint | None:
        return _check_loop(fn, config, seed, episodes, where)

    case.__name__ = f"case_loop_{name}"
    return case


_LOOP_BASE = ReinforceConfig(test_episodes=0, wrappers=PENALTY)
_PENALISED = " (and the reward 1 - 0.05 |F x_dot| per step)"

REINFORCE_CASES: list[Case] = [
    _loop_case("constant", replace(_LOOP_BASE, baseline="constant", baseline_value=10.0, gamma=0.9), 5, 6,
               "for baseline='constant' with b = 10 and gamma = 0.9" + _PENALISED),
    _loop_case("none", replace(_LOOP_BASE, baseline="none"), 7, 6, "for baseline='none'" + _PENALISED),
    _loop_case("normalised", replace(_LOOP_BASE, baseline="normalised", lr=0.1), 8, 8,
               "for baseline='normalised' with lr = 0.1" + _PENALISED),
    _loop_case("value", replace(_LOOP_BASE, baseline="value", gamma=0.5, value_lr=0.1), 9, 8,
               "for baseline='value' with gamma = 0.5 and value_lr = 0.1" + _PENALISED),
    _loop_case("time_limit", replace(_LOOP_BASE, baseline="none", env_kwargs={"max_episode_steps": 15}), 4, 4,
               "with a time limit of 15 steps" + _PENALISED),
    _loop_case("course", ReinforceConfig(baseline="constant", test_episodes=0), 3, 6,
               "with the course's settings (baseline='constant', b = 20, reward 1 per step)"),
]
"""Each case trains the student's loop and ``train`` from one seed for a few episodes (milliseconds each)."""
