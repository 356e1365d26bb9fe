"""Hidden cases of notebook 02 (REINFORCE).

Four exercises, each with a reference and a list of cases:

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
matches, in one line (``helpers.checks.diagnose``: the form first, then the
slips, then where the answer differs). The loop's slips are replayed by
``_simulate`` and matched with ``first_slip``; the check also watches which
seeds the env is reset with and whether the policy's numpy copy is synced (two
slips the returns alone cannot tell apart).
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import torch

from helpers.checks import Case, compare
from helpers.checks.diagnose import diagnose, first_slip
from helpers.policies import ValueBaseline
from helpers.registry import POLICIES, make_policy
from helpers.reinforce import ReinforceConfig, train
from helpers.reinforce import reinforce_loss as reference_reinforce_loss
from helpers.returns import NORMALISE_EPS as EPS  # the reference's guard, which the slips keep
from helpers.returns import discounted_returns as reference_discounted_returns
from helpers.returns import normalise as reference_normalise_returns
from helpers.wrappers import make_env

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


# ------------------------------------------------------ 1. discounted returns
def _returns_slips(r: np.ndarray, gamma: float) -> list[tuple[str, np.ndarray]]:
    """What the usual slips return for rewards ``r`` and discount ``gamma``, each with its hint."""
    T = len(r)
    ref = reference_discounted_returns(r, gamma)
    t = np.arange(T)
    k_minus_t = t[None, :] - t[:, None]  # [t, k] -> k - t
    later = k_minus_t >= 0
    earlier = k_minus_t <= 0
    slips: list[tuple[str, np.ndarray]] = [
        ("off by one in the discount: G_t = r_t + gamma r_{t+1} + ..., the first reward r_t is not discounted "
         "(gamma^(k-t), not gamma^(k-t+1))", gamma * ref),
        ("no discount: G_t = r_t + gamma G_{t+1}, multiply the future return by gamma at each step back",
         np.cumsum(r[::-1])[::-1]),
        ("gamma multiplies the reward instead of the future return: G_t = r_t + gamma * G_{t+1}, not "
         "gamma * r_t + G_{t+1}", gamma * np.cumsum(r[::-1])[::-1]),
        ("right numbers in reverse order: you built G backwards (G_{T-1} first) and did not reverse it at the "
         "end", ref[::-1].copy()),
        ("the discount is counted from the start of the episode (gamma^k); the return-to-go discounts from t, "
         "gamma^(k-t)", (np.where(later, gamma ** np.maximum(t, 0)[None, :], 0.0) * r[None, :]).sum(1)),
        ("the discount is counted from the end of the episode: the nearest reward r_t has gamma^0, later rewards "
         "more powers of gamma", (np.where(later, gamma ** (T - 1 - t)[None, :], 0.0) * r[None, :]).sum(1)),
        ("you summed from the START of the episode up to t: G_t sums the rewards from t to the END, so loop "
         "backwards", (np.where(earlier, gamma ** np.abs(k_minus_t).astype(float), 0.0) * r[None, :]).sum(1)),
        ("you summed from the START of the episode up to t (with gamma^k): G_t sums the rewards from t to the END, "
         "so loop backwards", (np.where(earlier, gamma ** t.astype(float)[None, :], 0.0) * r[None, :]).sum(1)),
        ("every entry is G_0: each G_t restarts at step t and only sums the rewards from t on",
         np.full(T, ref[0]) if T else ref),
        ("you stored G[t] before adding r_t, so each G[t] holds the return from t+1 on (and G[T-1] is 0): update "
         "the running return first, then store it", np.append(ref[1:], 0.0) if T else ref),
    ]
    slips += [
        (f"the result ignores the gamma argument (it looks like gamma = {hard} was written in)",
         reference_discounted_returns(r, hard))
        for hard in (0.98, 0.99, 0.9)
        if abs(hard - gamma) > 1e-9
    ]
    return slips


def _returns_type_hint(got: object, want: np.ndarray, where: str) -> str | None:
    """The hint if ``got`` is not a numpy array (None, a tensor, a string, one number, a list...), else None."""
    if got is None:
        return "discounted_returns returned None: return the array of returns G_t"
    if isinstance(got, torch.Tensor):
        return "return a numpy array, not a torch tensor (np.array(...) or np.zeros(T) and fill it)"
    if isinstance(got, (str, bytes)):
        return (
            f"discounted_returns returned a {type(got).__name__} ({str(got)[:30]!r}), not numbers: return a numpy "
            f"array of floats, shape ({len(want)},)"
        )
    if _is_one_number(got, len(want)):
        return _one_number_hint(got, want, where)
    if isinstance(got, (list, tuple)):
        return (
            "return a numpy array (np.array(...)), not a Python list: the next cells compute G - b and "
            "G.mean() on it"
        )
    if not isinstance(got, np.ndarray):
        return f"discounted_returns should return a numpy array, got {type(got).__name__}"
    if any(stride < 0 for stride in got.strides):
        return (
            "you returned a reversed view of an array (a [::-1] slice): return a copy, np.array(G[::-1]) or "
            "G[::-1].copy(); torch.as_tensor(G), in the next cells and in your loop, refuses negative strides"
        )
    return None


def _is_one_number(got: object, T: int) -> bool:
    """Is ``got`` a single number (a Python or numpy scalar, or a one-element array when T > 1)?"""
    return isinstance(got, (numbers.Real, np.number)) or (
        isinstance(got, np.ndarray) and got.size == 1 and T > 1 and np.issubdtype(got.dtype, np.number)
    )


def _one_number_hint(got: object, want: np.ndarray, where: str) -> str:
    """The hint for one number where the array of G_t was expected (G_0 alone, or some other number)."""
    value = float(np.real(np.asarray(got).reshape(-1)[0]))
    if np.isclose(value, want[0], atol=ATOL, rtol=RTOL):
        return (
            "you returned only G_0, the return of the whole episode: return G_t for every step t, "
            f"an array of shape ({len(want)},)"
        )
    return f"discounted_returns returned one number, expected an array of shape ({len(want)},) {where}"


def _returns_array_hint(got: np.ndarray, want: np.ndarray, where: str) -> str | None:
    """The hint if the array ``got`` has the wrong shape or is not of floats, else None."""
    if got.shape != want.shape:
        return f"discounted_returns returned shape {got.shape}, expected ({len(want)},): one G_t per step {where}"
    if np.issubdtype(got.dtype, np.integer):
        return (
            f"your array has dtype {got.dtype}, so the discounted returns were rounded to whole numbers: create "
            "it with a float dtype (np.zeros(len(rewards)), not np.zeros_like(rewards) of integer rewards)"
        )
    if not np.issubdtype(got.dtype, np.floating):
        return f"your array has dtype {got.dtype}: the returns G_t should be floats (np.zeros(len(rewards)), filled)"
    return None


def _check_returns(fn: Callable[..., object], rewards: object, gamma: float, where: str) -> str | None:
    """None if ``fn`` gives the returns-to-go of ``rewards``; else its form's hint, its slip's, or where it differs."""
    r = np.asarray(rewards, dtype=np.float64)
    want = reference_discounted_returns(r, gamma)
    got = fn(list(rewards) if isinstance(rewards, list) else np.array(rewards), gamma)  # a copy per call
    hint = _returns_type_hint(got, want, where)
    if hint is None:
        assert isinstance(got, np.ndarray)
        hint = _returns_array_hint(got, want, where)
    if hint is not None:
        return hint
    assert isinstance(got, np.ndarray)
    return diagnose(got.astype(np.float64), want, _returns_slips(r, gamma), f"G {where}", atol=ATOL, rtol=RTOL,
                    nonfinite=f"discounted_returns returned NaN or infinity {where}")


def _returns_case(rewards: object, gamma: float, where: str) -> Case:
    def case(fn: Callable[..., object]) -> str | None:
        return _check_returns(fn, rewards, gamma, where)

    case.__name__ = f"case_returns_{where.replace(' ', '_')}"
    return case


def case_returns_input_not_changed(fn: Callable[..., object]) -> str | None:
    """The rewards passed in must not be modified in place."""
    r = np.array([1.0, 0.5, 2.0, 1.0])
    before = r.copy()
    fn(r, 0.9)
    if not np.array_equal(r, before):
        return (
            "discounted_returns changed the rewards it was given (e.g. rewards[t] += gamma * rewards[t+1]): "
            "write the returns into a new array"
        )
    return None


def case_returns_one_step(fn: Callable[..., object]) -> str | None:
    """A one-step episode: G_0 = r_0."""
    got = fn(np.array([5.0]), 0.9)
    if isinstance(got, np.ndarray) and got.shape == (1,) and np.issubdtype(got.dtype, np.floating):
        return None if np.isclose(got[0], 5.0) else f"for the one-step episode [5.0] G should be [5.0], got {got}"
    return _check_returns(fn, np.array([5.0]), 0.9, "for the one-step episode [5.0]")


_RNG = np.random.default_rng(2023)
_RANDOM_REWARDS = np.round(_RNG.normal(0.0, 2.0, size=12), 3)

DISCOUNTED_RETURNS_CASES: list[Case] = [
    _returns_case(np.array([1.0, 2.0, 3.0]), 0.5, "for rewards [1, 2, 3] with gamma = 0.5"),
    case_returns_input_not_changed,
    _returns_case(np.ones(30), 0.98, "for a 30-step CartPole episode (reward 1 per step) with gamma = 0.98"),
    _returns_case(_RANDOM_REWARDS, 0.9, "for 12 random rewards (some negative) with gamma = 0.9"),
    _returns_case([1, 0, 2, 1], 0.5, "for rewards given as a list of ints [1, 0, 2, 1] with gamma = 0.5"),
    _returns_case(np.array([1.0, -1.0, 2.0]), 0.0, "with gamma = 0 (G_t = r_t)"),
    _returns_case(np.array([1.0, -1.0, 2.0]), 1.0, "with gamma = 1 (G_t = the sum of the rewards from t on)"),
    case_returns_one_step,
]


# ---------------------------------------------------- 1b. normalised returns
def _normalise_slips(G: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """What the usual slips return for the returns ``G``, each with its hint (most specific first)."""
    centred = G - G.mean()
    std1 = G.std(ddof=1) if len(G) > 1 else np.nan
    slips: list[tuple[str, np.ndarray]] = [
        ("your std divides by T - 1 (ddof=1, the default of torch and pandas): the normalised returns divide by the "
         "std over the episode's T steps, as np.std does by default (ddof=0)", centred / (std1 + EPS)),
        ("you divided by the std but did not subtract the mean: centre first, G - G.mean(), then divide",
         G / (G.std() + EPS)),
        ("you divided by the std (with ddof=1) but did not subtract the mean: centre first, G - G.mean(), and take "
         "the std over the T steps (ddof=0)", G / (std1 + EPS)),
        ("you subtracted the mean but did not divide by the std: the normalised returns have unit std",
         centred),
        ("divide by the standard deviation, not the variance", centred / (G.var() + EPS)),
        ("the sign is flipped: subtract the mean from G_t (G_t - mean G), not G_t from the mean", -centred / (
            G.std() + EPS)),
        ("that is min-max scaling to [0, 1]: normalising subtracts the episode's mean and divides by its std",
         (G - G.min()) / (G.max() - G.min() + EPS)),
        ("the 1e-8 goes outside the square root: divide by std G + 1e-8, not by sqrt(var G + 1e-8)",
         centred / np.sqrt(G.var() + EPS)),
    ]
    if G.std() > 0:
        slips.append(("the 1e-8 is missing: divide by std G + 1e-8 (it keeps the weights of a constant return at 0, "
                      "not NaN)", centred / G.std()))
    return slips


def _normalise_type_hint(got: object, T: int) -> str | None:
    """The hint if ``got`` is not a numpy array of floats of shape (T,), else None."""
    if got is None:
        return "normalise_returns returned None: return the array of normalised returns"
    if isinstance(got, torch.Tensor):
        return "return a numpy array, not a torch tensor: the returns G came in as a numpy array"
    if isinstance(got, (list, tuple)):
        return (
            f"return a numpy array, not a Python {type(got).__name__}: the next cell computes w.mean() and w.std() "
            "on it"
        )
    if isinstance(got, (numbers.Real, np.number)) or (isinstance(got, np.ndarray) and got.ndim == 0):
        return f"normalise_returns returned one number: return one weight per step, an array of shape ({T},)"
    if not isinstance(got, np.ndarray):
        return f"normalise_returns should return a numpy array, got {type(got).__name__}"
    if got.shape != (T,):
        return f"normalise_returns returned shape {got.shape}, expected ({T},): one weight per step, as G"
    if not np.issubdtype(got.dtype, np.floating):
        return f"your array has dtype {got.dtype}: the normalised returns are floats"
    return None


def _nonfinite_hint(G: np.ndarray, where: str) -> str:
    if np.ptp(G) == 0:
        return (
            f"normalise_returns returned NaN or infinity {where}: every G_t is the same there, so std G = 0; "
            "divide by std G + 1e-8 (with the std over the T steps, ddof=0), so that the weights are 0"
        )
    return f"normalise_returns returned NaN or infinity {where}"


def _check_normalise(fn: Callable[..., object], G: np.ndarray, where: str) -> str | None:
    """None if ``fn`` normalises ``G`` as the course does; else its form's hint, its slip's, or where it differs."""
    given = G.copy()
    got = fn(given)
    if not np.array_equal(given, G):
        return (
            "normalise_returns changed the returns it was given (e.g. returns -= returns.mean() works in place): "
            "compute the weights into a new array, w = (returns - ...) / ..."
        )
    hint = _normalise_type_hint(got, len(G))
    if hint is not None:
        return hint
    assert isinstance(got, np.ndarray)
    return diagnose(got.astype(np.float64), reference_normalise_returns(G), _normalise_slips(G), f"w {where}",
                    atol=ATOL, rtol=RTOL, nonfinite=_nonfinite_hint(G, where))


def _normalise_case(G: np.ndarray, where: str) -> Case:
    def case(fn: Callable[..., object]) -> str | None:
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
LOSS_BASELINES = ("none", "constant", "normalised", "value")


UNBIASED_STD_HINT = (
    "your std divides by T - 1 (torch's default, unbiased=True): the normalised returns divide by the std over "
    "the episode's T steps, as np.std and train do (returns.std(unbiased=False))"
)


def _weights(G: np.ndarray, baseline: str, b: float, v: np.ndarray | None, unbiased: bool = False) -> np.ndarray:
    if baseline == "none":
        return G
    if baseline == "constant":
        return G - b
    if baseline == "normalised":
        return (G - G.mean()) / (G.std(ddof=1 if unbiased else 0) + 1e-8)
    assert v is not None
    return G - v


def _loss_slips(
    G: np.ndarray, lp: np.ndarray, baseline: str, b: float, v: np.ndarray | None
) -> list[tuple[str, float]]:
    """The loss values of the usual slips, each with its hint (a hint may come twice, for both stds)."""
    T = len(G)
    w = _weights(G, baseline, b, v)

    def loss(weights: np.ndarray) -> float:
        return float(-(lp * weights).mean())

    slips: list[tuple[str, float]] = [
        ("the sign is flipped: gradient DEScent must raise log pi of actions with a positive weight, so "
         "loss = -mean_t(w_t log pi_t)", -loss(w)),
        ("you summed over the steps; the course's loss is the MEAN over the episode's steps (.mean(), or divide "
         "by T)", T * loss(w)),
        ("you summed over the steps (the course takes the mean) and the sign is flipped: "
         "loss = -mean_t(w_t log pi_t)", -T * loss(w)),
    ]
    std = G.std()
    if baseline == "none":
        slips += [
            ("baseline='none' uses the returns as they are, w_t = G_t: nothing is subtracted", loss(G - b)),
            ("baseline='none' uses the returns as they are, w_t = G_t: no normalisation",
             loss(_weights(G, "normalised", b, v))),
        ]
    elif baseline == "constant":
        slips += [
            ("the baseline was not subtracted: for baseline='constant', w_t = G_t - b", loss(G)),
            ("you added the baseline: w_t = G_t - b, not G_t + b", loss(G + b)),
            ("the weight has the wrong sign: w_t = G_t - b, not b - G_t", loss(b - G)),
            ("baseline='constant' subtracts b only; it does not normalise", loss((G - b) / std)),
        ]
        if abs(b - 20.0) > 1e-9:
            slips.append((f"you used b = 20, not the argument b (= {b:g} here)", loss(G - 20.0)))
    elif baseline == "normalised":
        slips += [
            (UNBIASED_STD_HINT, loss(_weights(G, baseline, b, v, unbiased=True))),
            ("the returns were not normalised: w_t = (G_t - mean G) / std G", loss(G)),
        ]
        for ddof in (0, 1):  # np.std's and torch's default
            slips += [
                ("you divided by the std but did not subtract the mean: w_t = (G_t - mean G) / std G",
                 loss(G / G.std(ddof=ddof))),
                ("divide by the standard deviation, not the variance: w_t = (G_t - mean G) / std G",
                 loss((G - G.mean()) / G.var(ddof=ddof))),
            ]
        slips += [
            ("you subtracted the mean but did not divide by the std: w_t = (G_t - mean G) / std G",
             loss(G - G.mean())),
            ("normalised returns subtract the episode's mean, not b: w_t = (G_t - mean G) / std G",
             loss((G - b) / std)),
        ]
    else:
        assert v is not None
        slips += [
            ("the values were not subtracted: for baseline='value', w_t = G_t - V(S_t)", loss(G)),
            ("baseline='value' subtracts the values V(S_t), not the constant b", loss(G - b)),
            ("the weight has the wrong sign: w_t = G_t - V(S_t), not V(S_t) - G_t", loss(v - G)),
            ("you added the values: w_t = G_t - V(S_t)", loss(G + v)),
        ]
    return slips


def _episode(seed: int, T: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """log pi (T,) float32 like the policy's, returns G (T,) float64 like the notebook's, values (T,) float32."""
    g = torch.Generator().manual_seed(seed)
    rewards = np.ones(T) if seed % 2 == 0 else np.round(np.random.default_rng(seed).uniform(0.0, 2.0, T), 3)
    G = torch.as_tensor(reference_discounted_returns(rewards, 0.98), dtype=torch.float64)
    log_probs = -1.6 - torch.rand(T, generator=g)  # log N(a; mu, 5) is about -1.6 at a = mu
    values = (G + 4.0 * torch.randn(T, generator=g, dtype=torch.float64)).float()
    return log_probs, G, values


def _loss_form_hint(got: object, returns: torch.Tensor, G0: torch.Tensor) -> str | None:
    """The hint if ``got`` cannot be the loss (not a one-number tensor with a gradient) or the returns changed."""
    if got is None:
        return "reinforce_loss returned None: return the loss, a 0-d torch tensor"
    if not isinstance(got, torch.Tensor):
        return (
            f"reinforce_loss returned a {type(got).__name__}: return the torch tensor itself (no .item(), no "
            "numpy), so that loss.backward() can reach the policy"
        )
    if not torch.equal(returns, G0):
        return (
            "reinforce_loss changed the returns it was given (e.g. returns -= b works in place): compute the "
            "weights into a new tensor, w = returns - b"
        )
    if got.numel() != 1:
        return (
            f"the loss has shape {tuple(got.shape)}: reduce it to one number with .mean() over the steps "
            "(the course's loss is the mean)"
        )
    if not got.requires_grad:
        return (
            "no gradient reaches log_probs: keep the loss a torch expression of log_probs (no .detach(), .item() "
            "or numpy on them)"
        )
    return None


def _loss_gradient_hint(got: torch.Tensor, log_probs: torch.Tensor, values: torch.Tensor | None, w: np.ndarray,
                        where: str) -> str | None:
    """The hint if the right loss value does not have the right gradient: -w_t / T into log_probs, none into V."""
    inputs = (log_probs, values) if values is not None else (log_probs,)
    grads = torch.autograd.grad(got.reshape(()), inputs, allow_unused=True)
    if grads[0] is None:
        return "no gradient reaches log_probs: keep the loss a torch expression of log_probs"
    hint = compare(grads[0], -w / len(w), f"the gradient of your loss with respect to log_probs {where}", 1e-6, 1e-3)
    if hint:
        return hint + " (it should be -w_t / T: the weights are constants)"
    if values is not None and grads[1] is not None and bool(grads[1].abs().max() > 0):
        return (
            "the policy's loss sends a gradient into the values V(S_t): use values.detach(), so that the "
            "critic learns only from its own loss (G_t - V(S_t))^2"
        )
    return None


def _check_loss(fn: Callable[..., object], baseline: str, b: float, seed: int, T: int, where: str) -> str | None:
    """None if ``fn``'s loss and its gradient are the reference's; else the form's hint, the slip's, or the values."""
    lp0, G0, v0 = _episode(seed, T)
    log_probs = lp0.clone().requires_grad_(True)
    returns = G0.clone()
    values = v0.clone().requires_grad_(True) if baseline == "value" else None
    got = fn(log_probs, returns, baseline, b=b, values=values)
    hint = _loss_form_hint(got, returns, G0)
    if hint is not None:
        return hint
    assert isinstance(got, torch.Tensor)
    lp_np, G_np = lp0.numpy().astype(np.float64), G0.numpy()
    v_np = v0.numpy().astype(np.float64) if baseline == "value" else None
    value = float(got.detach().double().reshape(()))
    want = float(reference_reinforce_loss(lp0.double(), G0, baseline, b, v0))
    hint = diagnose(value, want, _loss_slips(G_np, lp_np, baseline, b, v_np), f"the loss {where}", atol=1e-5,
                    rtol=1e-4, nonfinite=f"the loss is {value} {where}",
                    otherwise=lambda _: f"the loss is wrong {where}: got {value:.6g}, expected {want:.6g}")
    return hint or _loss_gradient_hint(got, log_probs, values, _weights(G_np, baseline, b, v_np), where)


def _loss_case(baseline: str, b: float, seed: int, T: int) -> Case:
    where = f"for baseline={baseline!r}" + (f" with b = {b:g}" if baseline == "constant" else "") + f", T = {T}"

    def case(fn: Callable[..., object]) -> str | None:
        return _check_loss(fn, baseline, b, seed, T, where)

    case.__name__ = f"case_loss_{baseline}_{seed}"
    return case


def case_loss_unknown_baseline(fn: Callable[..., object]) -> str | None:
    """A misspelt baseline must raise, not fall through to some other variant."""
    lp, G, _ = _episode(0, 5)
    try:
        fn(lp.clone().requires_grad_(True), G.clone(), "normalized", b=20.0, values=None)
    except Exception:  # noqa: BLE001 - any error stops a typo; a ValueError says best why
        return None
    return (
        "reinforce_loss accepted baseline='normalized' (with a z): raise a ValueError for a name it does not "
        "know, so that a typo cannot silently train another variant"
    )


def case_loss_normalised_equal_returns(fn: Callable[..., object]) -> str | None:
    """Every G_t equal (std 0, e.g. a one-step episode): the 1e-8 keeps the normalised weights at 0, not NaN."""
    lp = (-1.6 - torch.linspace(0.0, 1.0, 5)).requires_grad_(True)
    returns = torch.full((5,), 7.0, dtype=torch.float64)
    got = fn(lp, returns, "normalised", b=20.0, values=None)
    value = _as_number(got)
    if value is None:
        return None  # the other cases say what is wrong with the type
    if not np.isfinite(value):
        return (
            f"when every return of an episode is the same (std 0, as in a one-step episode) your loss is {value}: "
            "divide by std G + 1e-8, not by std G"
        )
    if abs(value) > 1e-6:
        return (
            "when every return of an episode is the same, the normalised weights are all 0 and so is the loss; "
            f"got {value:.6g}"
        )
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


def reference_reinforce(config: ReinforceConfig, seed: int, episodes: int) -> list[float]:
    """The training returns of ``helpers.reinforce.train`` for ``episodes`` episodes: exercise 3's reference."""
    return list(train(replace(config, episodes=episodes, test_episodes=0), seed).returns)


@dataclass
class _Trainer:
    """What ``_simulate`` trains with: the env, the policy and its optimiser, the critic and its (or None), the rng."""

    env: Any
    policy: Any
    opt: torch.optim.Optimizer
    rng: np.random.Generator
    value: ValueBaseline | None = None
    value_opt: torch.optim.Optimizer | None = None


def _set_up(config: ReinforceConfig, seed: int) -> _Trainer:
    """The cell's given lines: the seeds, the env, the policy and, for baseline='value', the critic."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    env = make_env(config.env_id, config.env_kwargs, config.wrappers)
    n_obs = int(np.prod(env.observation_space.shape))
    policy = make_policy(config.policy, n_obs=n_obs, **config.policy_kwargs)
    trainer = _Trainer(env, policy, torch.optim.Adam(policy.parameters(), lr=config.lr), rng)
    if config.baseline == "value":
        trainer.value = ValueBaseline(n_obs)
        trainer.value_opt = torch.optim.Adam(trainer.value.parameters(), lr=config.value_lr)
    return trainer


def _collect(tr: _Trainer, obs: np.ndarray, slip: str | None, states: list[np.ndarray], zs: list[np.ndarray],
             rewards: list[float]) -> np.ndarray:
    """Play one episode from ``obs``, appending to the lists; the observation it ended with."""
    done = False
    while not done:
        if slip == "deterministic":
            z = action = tr.policy.deterministic(obs)
        else:
            z, action = tr.policy.sample(obs, tr.rng)
        before = obs
        obs, r, terminated, truncated, _ = tr.env.step(action)
        states.append(obs if slip == "state_after" else before)
        zs.append(z)
        rewards.append(r)
        done = terminated or (truncated and slip != "ignore_truncated")
    return obs


def _returns_to_go(rewards: list[float], gamma: float, slip: str | None) -> np.ndarray:
    """The weights' returns G_t of the episode (the whole return at every step, for the "total_return" slip)."""
    if slip == "total_return":
        return np.full(len(rewards), float(np.sum(rewards)))
    return reference_discounted_returns(rewards, gamma)


def _log_probs(tr: _Trainer, states: list[np.ndarray], zs: list[np.ndarray],
               slip: str | None) -> tuple[torch.Tensor, torch.Tensor]:
    """The states as a float32 tensor and log pi of the episode's z's in them."""
    obs_t = torch.as_tensor(np.asarray(states), dtype=torch.float32)
    z_t = torch.as_tensor(np.asarray(zs), dtype=torch.float32)
    if slip == "z_flat":
        z_t = z_t.reshape(-1)  # (T,) against the (T, 1) means: log_prob broadcasts to (T, T), then sums a row
    return obs_t, tr.policy.log_prob(obs_t, z_t)


def _critic_step(tr: _Trainer, obs_t: torch.Tensor, G: np.ndarray,
                 slip: str | None) -> tuple[torch.Tensor, torch.Tensor | None]:
    """The critic's update; the values V(s_t) the policy's loss uses, and the critic's loss if it is left to the
    policy's backward (the "value_not_detached" slip: one backward through both), else None."""
    assert tr.value is not None and tr.value_opt is not None
    v = tr.value(obs_t)
    err = torch.as_tensor(G, dtype=torch.float32) - v
    critic = {"critic_sum": (err**2).sum(), "critic_abs": err.abs().mean(), "critic_unsquared": err.mean()}
    value_loss = critic.get(slip or "", (err**2).mean())
    if slip == "value_not_detached":
        return v, value_loss  # one backward through both losses, the policy's weights not detached
    if slip != "no_critic_step":
        if slip != "critic_no_zero_grad":
            tr.value_opt.zero_grad()
        value_loss.backward()
        tr.value_opt.step()
    return (tr.value(obs_t) if slip == "values_after_step" else v), None


def _policy_loss(config: ReinforceConfig, log_probs: torch.Tensor, G: np.ndarray, b: float,
                 values: torch.Tensor | None, joint: torch.Tensor | None, slip: str | None) -> torch.Tensor:
    """The policy's loss: ``reinforce_loss``, or the slip's own (a T - 1 std, values not detached, the sign)."""
    if slip == "unbiased_std" and config.baseline == "normalised":
        w = (G - G.mean()) / (G.std(ddof=1) + 1e-8)
        loss = -(log_probs * torch.as_tensor(w, dtype=log_probs.dtype)).mean()
    elif joint is not None and values is not None:
        loss = -(log_probs * (torch.as_tensor(G, dtype=torch.float32) - values)).mean()
    else:
        loss = reference_reinforce_loss(log_probs, G, config.baseline, b, values)
    return -loss if slip == "sign" else loss


def _update(tr: _Trainer, loss: torch.Tensor, joint: torch.Tensor | None, slip: str | None) -> None:
    """zero_grad, backward, step and sync, in the slip's order (the critic's too, if ``joint`` carries its loss)."""
    if joint is not None and tr.value_opt is not None:
        tr.opt.zero_grad()
        tr.value_opt.zero_grad()
        (loss + joint).backward()
        tr.opt.step()
        tr.value_opt.step()
        tr.policy.sync()
    elif slip == "frozen":  # no step, or a policy that never syncs: the same episodes
        pass
    elif slip == "sync_before_step":
        tr.opt.zero_grad()
        loss.backward()
        tr.policy.sync()
        tr.opt.step()
    else:
        if slip != "no_zero_grad":
            tr.opt.zero_grad()
        loss.backward()
        tr.opt.step()
        tr.policy.sync()


_RECORDED: dict[str, Callable[[list[float], np.ndarray], float]] = {
    "length": lambda rewards, G: float(len(rewards)),
    "discounted": lambda rewards, G: float(G[0]),
}
"""What the slips that append something else than the episode's return append."""


def _simulate(config: ReinforceConfig, seed: int, episodes: int, slip: str | None = None) -> list[float]:
    """``train``'s loop written out as exercise 3 asks for it, with one of the usual slips (``LOOP_SLIPS``).

    With ``slip=None`` it gives ``train``'s returns exactly (a test says so).
    """
    tr = _set_up(config, seed)
    gamma = {"gamma_one": 1.0, "gamma_0.98": 0.98, "gamma_0.99": 0.99}.get(slip or "", config.gamma)
    b = 20.0 if slip == "b_20" else config.baseline_value
    record = _RECORDED.get(slip or "", lambda rewards, G: float(np.sum(rewards)))
    out: list[float] = []
    states: list[np.ndarray] = []
    zs: list[np.ndarray] = []
    rewards: list[float] = []
    obs, _ = tr.env.reset(seed=seed)
    for episode in range(episodes):
        if episode > 0:
            obs, _ = tr.env.reset()
        if slip != "lists_kept":
            states, zs, rewards = [], [], []
        obs = _collect(tr, obs, slip, states, zs, rewards)
        G = _returns_to_go(rewards, gamma, slip)
        obs_t, log_probs = _log_probs(tr, states, zs, slip)
        values, joint = _critic_step(tr, obs_t, G, slip) if tr.value is not None else (None, None)
        _update(tr, _policy_loss(config, log_probs, G, b, values, joint, slip), joint, slip)
        out.append(record(rewards, G))
    tr.env.close()
    return out


NO_SYNC_HINT = (
    "the policy kept acting with its initial weights: it acts with a numpy copy of its network, and your loop "
    "never refreshed that copy after opt.step() (policy.sync())"
)
NO_STEP_HINT = (
    "the policy's weights never changed: each episode needs opt.zero_grad(), then loss.backward(), then opt.step() "
    "(a zero_grad between backward and step erases the gradient before the step uses it)"
)
VALUE_NOT_DETACHED_HINT = (
    "the critic also learned from the policy's loss: for the policy the weights G_t - V(s_t) are constants, so "
    "its loss must get the values detached (values.detach(), as your reinforce_loss does); the critic learns only "
    "from (G_t - V(s_t))^2"
)
CRITIC_SQUARED_HINT = "the critic's loss is the mean of the squared errors (G_t - V(s_t))^2"
GRAPH_KEPT_HINT = (
    "an earlier episode's graph is still part of this episode's loss (a running sum of losses over the episodes, "
    "or log-probabilities kept from an earlier episode): build each episode's loss from that episode alone"
)

LOOP_SLIPS: dict[str, str] = {
    "deterministic": "you acted with the policy's mean (policy.deterministic): training samples every action, "
    "z, action = policy.sample(obs, rng), and keeps z for log_prob",
    "state_after": "the states you stored are the ones after each step: log pi(a_t | s_t) needs the state each "
    "action was chosen in, so store obs before env.step(action) replaces it",
    "lists_kept": "the lists of states, actions and rewards carry over from episode to episode: start them empty "
    "for each episode, so that each update and each return use that episode alone",
    "ignore_truncated": "your episodes ran past the env's time limit: an episode ends when the env says "
    "terminated or truncated",
    "total_return": "every step was weighted by the whole episode's return: REINFORCE weighs a_t by the "
    "return-to-go G_t, from step t on (your discounted_returns)",
    "gamma_one": "the returns-to-go were not discounted: pass config.gamma to discounted_returns",
    "gamma_0.98": "the returns-to-go used gamma = 0.98, not config.gamma",
    "gamma_0.99": "the returns-to-go used gamma = 0.99, not config.gamma",
    "b_20": "the constant baseline was 20, not config.baseline_value",
    "sign": "the update went the wrong way (it made the actions with w_t > 0 less likely): reinforce_loss is "
    "already the loss to minimise, so call backward() on it as it is",
    "no_zero_grad": "the policy's gradients added up over the episodes: clear them before each backward() "
    "(opt.zero_grad())",
    "frozen": NO_STEP_HINT,
    "sync_before_step": "policy.sync() ran before opt.step(), so the policy acted one update behind: sync after "
    "the step",
    "z_flat": "log_prob got the actions with shape (T,), but it needs (T, 1), one row per step like the states "
    "(with (T,) it broadcasts against the (T, 1) means into a T x T table): np.asarray of the z's policy.sample "
    "returned, as they are",
    "length": "you appended each episode's length; append its return, the sum of its rewards (the two differ "
    "when the rewards are not all 1)",
    "discounted": "you appended G_0, the discounted return; the list holds each episode's undiscounted return, "
    "the sum of its rewards",
    "unbiased_std": UNBIASED_STD_HINT,
    "value_not_detached": VALUE_NOT_DETACHED_HINT,
    "no_critic_step": "the critic never learned: take one step of value_opt on its loss in every episode",
    "critic_no_zero_grad": "the critic's gradients added up over the episodes: value_opt.zero_grad() before its "
    "backward()",
    "critic_sum": "the critic's loss is the mean over the episode's steps of (G_t - V(s_t))^2, not the sum",
    "critic_abs": CRITIC_SQUARED_HINT,
    "critic_unsquared": CRITIC_SQUARED_HINT,
    "values_after_step": "the policy's loss used V(s_t) computed again after the critic's step: use the values from "
    "before it (the critic's forward pass of this episode, as train does)",
}
"""Each slip ``_simulate`` can replay, with its hint."""

_VALUE_SLIPS = ("value_not_detached", "no_critic_step", "critic_no_zero_grad", "critic_sum", "critic_abs",
                "critic_unsquared", "values_after_step")


def _slips_for(config: ReinforceConfig) -> list[str]:
    """The slips that can show in a case with this config."""
    out = []
    for slip in LOOP_SLIPS:
        if slip in _VALUE_SLIPS and config.baseline != "value":
            continue
        if slip == "unbiased_std" and config.baseline != "normalised":
            continue
        if slip == "b_20" and (config.baseline != "constant" or config.baseline_value == 20.0):
            continue
        if slip.startswith("gamma_0.") and abs(float(slip.removeprefix("gamma_")) - config.gamma) < 1e-9:
            continue
        if slip == "ignore_truncated" and "max_episode_steps" not in config.env_kwargs:
            continue
        out.append(slip)
    return out


@dataclass
class _Seen:
    """What the check saw the student's loop do: the seed of every env reset, and how often a policy synced."""

    resets: list[int | None] = field(default_factory=list)
    syncs: int = 0


@contextmanager
def _watching(config: ReinforceConfig) -> Iterator[_Seen]:
    """Record the env's resets and the policy's syncs while the student's loop runs (the classes, patched briefly)."""
    seen = _Seen()
    env_cls = type(make_env(config.env_id, config.env_kwargs).unwrapped)
    policy_cls = POLICIES[config.policy]
    saved = [(cls, name, cls.__dict__.get(name)) for cls, name in ((env_cls, "reset"), (policy_cls, "sync"))]
    reset, sync = env_cls.reset, policy_cls.sync

    def watched_reset(self: Any, *args: Any, **kwargs: Any) -> Any:
        seen.resets.append(kwargs.get("seed"))
        return reset(self, *args, **kwargs)

    def watched_sync(self: Any) -> None:
        seen.syncs += 1
        sync(self)

    env_cls.reset = watched_reset  # type: ignore[method-assign]
    policy_cls.sync = watched_sync  # type: ignore[method-assign]
    try:
        yield seen
    finally:
        for cls, name, original in saved:
            if original is None:
                delattr(cls, name)
            else:
                setattr(cls, name, original)


def _runtime_hint(exc: RuntimeError, config: ReinforceConfig) -> str | None:
    """A hint for the errors torch and the env raise at the usual slips, or None."""
    msg = str(exc)
    if "backward through the graph a second time" in msg or "modified by an inplace operation" in msg:
        if config.baseline == "value":
            if "inplace" in msg:
                return (
                    "a backward() went through the critic's weights after value_opt.step() had changed them: the "
                    "critic's backward() comes before its step(), and " + VALUE_NOT_DETACHED_HINT.split(": ", 1)[1]
                )
            return VALUE_NOT_DETACHED_HINT
        if "inplace" in msg:
            return (
                "a backward() ran through weights that opt.step() had already changed: in each episode compute the "
                "loss, then backward(), then step() (not step() before backward(), and no graph kept from an "
                "earlier episode)"
            )
        return GRAPH_KEPT_HINT
    if "does not require grad" in msg:
        return (
            "your loss carries no gradient: compute policy.log_prob(states, zs) with its gradient (not under "
            "torch.no_grad(), no .detach() or numpy on it)"
        )
    if "dtype" in msg and ("Double" in msg or "double" in msg):
        return (
            "a float64 tensor met the policy's float32 weights: build the states and the z's with "
            "dtype=torch.float32 (numpy arrays are float64)"
        )
    if "episode has terminated" in msg:
        return (
            "the env was not reset between episodes: reset it at the start of every episode (without a seed after "
            "the first)"
        )
    return None


def _as_returns(got: object, episodes: int, config_episodes: int) -> tuple[np.ndarray | None, str | None]:
    """The student's returns as a float array, or a hint about their type and number."""
    hint = _container_hint(got)
    if hint is None:
        items = list(got)  # type: ignore[call-overload]  # a list, tuple or array: _container_hint said so
        hint = _entries_hint(items) or _count_hint(len(items), episodes, config_episodes)
    if hint:
        return None, hint
    arr = np.array([float(x) for x in items], dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        return None, "a return is NaN or infinite: each episode's return is the sum of its rewards"
    return arr, None


def _container_hint(got: object) -> str | None:
    if got is None:
        return "reinforce returned None: return episode_returns, the list of the episodes' returns"
    if isinstance(got, (str, bytes, dict)) or not hasattr(got, "__len__") or isinstance(got, torch.Tensor):
        return (
            f"reinforce returned a {type(got).__name__}: return a list with one float per episode (each episode's "
            "return)"
        )
    if not isinstance(got, (list, tuple, np.ndarray)):
        return (
            f"reinforce returned a {type(got).__name__}: return a list (one float per episode); the later cells "
            "slice it, returns[-100:]"
        )
    return None


def _entries_hint(items: list) -> str | None:
    for item in items:
        if isinstance(item, torch.Tensor):
            return "the returns in your list are torch tensors: append float(...) of each episode's return"
        if isinstance(item, (bool, np.bool_)) or not isinstance(item, (numbers.Real, np.integer, np.floating)):
            return f"each entry of the list should be one number, the episode's return; got a {type(item).__name__}"
    return None


def _count_hint(n: int, episodes: int, config_episodes: int) -> str | None:
    if n == episodes:
        return None
    if n == config_episodes:
        return (
            f"you trained for config.episodes (= {config_episodes}) episodes; train for episodes "
            f"(= {episodes}), the function's argument"
        )
    if n > episodes:
        return (
            f"reinforce returned {n} values for {episodes} episodes: append one return per episode, "
            "after the episode has ended"
        )
    return f"reinforce returned {n} values for {episodes} episodes: one return per episode"


def _agree(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= RTOL_LOOP * np.maximum(1.0, np.abs(b))))


def _run_loop(fn: Callable[..., object], config: ReinforceConfig, seed: int,
              episodes: int) -> tuple[np.ndarray | None, str | None, _Seen]:
    """Run the student's loop, watched, with a config whose ``episodes`` is not the argument's: its returns as an
    array, or the hint for the error it raised or for what it returned, and what the watch saw."""
    given = replace(config, episodes=episodes + 2)  # the argument says how many; config.episodes must not
    with _watching(config) as seen:
        try:
            got = fn(given, seed, episodes)
        except RuntimeError as exc:
            hint = _runtime_hint(exc, config)
            if hint is None:
                raise
            return None, hint, seen
    arr, hint = _as_returns(got, episodes, given.episodes)
    return arr, hint, seen


def _reset_hint(resets: list[int | None], seed: int, episodes: int) -> str | None:
    """The hint if the env was not reset as ``train`` does (seed=seed first, then no seed), else None."""
    if not resets:
        return None
    if resets[0] is None:
        return (
            "the first reset had no seed, so the episodes start where chance puts them: reset the env with "
            "seed=seed before the first episode, as train does (later resets without a seed)"
        )
    if resets[0] != seed:
        return f"the first reset used seed={resets[0]}, not the seed argument (= {seed} here): env.reset(seed=seed)"
    if len(resets) == episodes + 1:
        return (
            "the env was reset once more than there are episodes, so the first episode did not start from the "
            "seeded reset: reset with seed=seed for the first episode, without a seed for each later one"
        )
    if len(resets) > 1 and all(s == seed for s in resets):
        return (
            "every episode was reset with seed=seed, so every episode starts from the same state: seed only the "
            "first reset, and reset without a seed after it"
        )
    return None


def _loop_slips(config: ReinforceConfig, seed: int, episodes: int, seen: _Seen) -> Iterator[tuple[str, np.ndarray]]:
    """Each slip that can show with ``config`` and runs there, with its hint and returns (replayed when needed)."""
    for slip in _slips_for(config):
        try:
            value = np.array(_simulate(config, seed, episodes, slip))
        except Exception:  # noqa: BLE001 - a slip that cannot run here cannot be the student's
            continue
        no_sync = slip == "frozen" and seen.syncs <= 1  # the policy syncs once when it is built
        yield (NO_SYNC_HINT if no_sync else LOOP_SLIPS[slip]), value


def _parting_hint(got: np.ndarray, want: np.ndarray, where: str) -> str:
    """Where the student's returns first differ from train's, and what that episode points to."""
    k = int(np.argmax(np.abs(got - want) > RTOL_LOOP * np.maximum(1.0, np.abs(want))))
    if k == 0:
        return (
            f"your first episode already differs from train's {where} (return {got[0]:.6g}, train's {want[0]:.6g}); "
            "before any update only the start and the actions matter: reset with seed=seed, act with "
            "policy.sample(obs, rng) and send its action to env.step"
        )
    return (
        f"episode {k + 1} differs from train's {where} (return {got[k]:.6g}, train's {want[k]:.6g}; the first {k} "
        "agree): the episodes are collected right, so look at the update (the returns-to-go, the loss, zero_grad, "
        "backward, step and sync, in this episode's order)"
    )


UNSEEDED_HINT = (
    "two runs from the same seed gave different returns: something in your loop is not seeded: draw every "
    "action with policy.sample(obs, rng), using the rng made from seed, and nothing else at random"
)


def _check_loop(fn: Callable[..., object], config: ReinforceConfig, seed: int, episodes: int,
                where: str) -> str | None:
    """None if ``fn`` trains as ``train`` does; else the hint of its error, its resets, its seeding, its slip,
    or the episode where the two runs part."""
    want = np.array(reference_reinforce(config, seed, episodes))
    got, hint, seen = _run_loop(fn, config, seed, episodes)
    if hint:
        return hint
    assert got is not None
    if _agree(got, want):
        return None
    hint = _reset_hint(seen.resets, seed, episodes)
    if hint:
        return hint
    again, _, _ = _run_loop(fn, config, seed, episodes)
    if again is None or not _agree(again, got):
        return UNSEEDED_HINT
    return (first_slip(got, want, _loop_slips(config, seed, episodes, seen), _agree)
            or _parting_hint(got, want, where))


def _loop_case(name: str, config: ReinforceConfig, seed: int, episodes: int, where: str) -> Case:
    def case(fn: Callable[..., object]) -> str | None:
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
