"""Hidden cases of notebook 04 (discrete actions): a stable log-softmax and the categorical log-probability.

* ``log_softmax(h, temperature)``: log pi over the LAST axis of the action
  preferences ``h`` (``(A,)`` or ``(B, A)``), ``x = h / T``,
  ``log pi = x - max(x) - log sum exp(x - max(x))``;
* ``categorical_log_prob(h, actions, temperature)``: ``log pi(a_i | s_i)`` for
  ``h (B, A)`` and integer ``actions (B,)``, shape ``(B,)``.

The references are ``helpers.discrete``'s. When an answer is wrong, the case
recomputes the usual slips (no max subtracted, the log of a softmax that
underflowed, the wrong axis, the temperature left out or multiplied, the
probabilities instead of their log, an off-by-one action index, rows indexed by
the actions) and names the one the answer equals.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from helpers.checks import Case, compare
from helpers.checks import as_array as _array
from helpers.discrete import categorical_log_prob as reference_categorical_log_prob
from helpers.discrete import log_softmax as reference_log_softmax

__all__ = [
    "CATEGORICAL_CASES",
    "LOG_SOFTMAX_CASES",
    "reference_categorical_log_prob",
    "reference_log_softmax",
]

STABLE = (
    "subtract the max of each row before exp (log pi does not change when every h is shifted by the same amount, "
    "and exp(h - max) is at most 1)"
)


def _matches(arr: np.ndarray | None, value: np.ndarray) -> bool:
    return (
        arr is not None
        and arr.shape == value.shape
        and bool(np.all(np.isfinite(arr)))
        and bool(np.allclose(arr, value, atol=1e-6, rtol=1e-5))
    )


Slips = list[tuple[str, np.ndarray]]


def _diagnose(got: object, want: np.ndarray, slips: Slips, what: str,
              nonfinite: str | None = None) -> str | None:
    """``None`` if ``got`` equals ``want``; else the hint of the slip it equals, else a generic hint."""
    arr = _array(got)
    if got is None:
        return f"{what} is None: did you forget to return it?"
    if arr is not None and arr.shape == want.shape and not np.all(np.isfinite(arr)) and nonfinite:
        return nonfinite
    hint = compare(got, want, what)
    if hint is None:
        return None
    for slip, value in slips:
        if _matches(arr, value):
            return slip
    return hint


# ------------------------------------------------------------ 1. log_softmax
def _log_softmax_slips(h: np.ndarray, t: float) -> Slips:
    ref = reference_log_softmax(h, t)
    x = h / t
    slips = [
        ("you returned the probabilities pi, not their log: return log pi", np.exp(ref)),
        ("the rows are shifted but not normalised: subtract log sum_b exp(x_b - max) as well as the max",
         x - x.max(-1, keepdims=True)),
    ]
    if t != 1.0:
        slips += [
            ("the temperature is missing: divide the preferences by T before normalising", reference_log_softmax(h)),
            ("you multiplied by the temperature: pi = softmax(h / T), divide by T", reference_log_softmax(h * t)),
            ("T was applied after normalising: divide h by T first, then take the log-softmax",
             reference_log_softmax(h) / t),
        ]
    if h.ndim == 2:
        z = x - x.max(0, keepdims=True)
        slips.append(("you normalised over axis 0 (the batch of states): the actions are the LAST axis (axis=-1)",
                      z - np.log(np.exp(z).sum(0, keepdims=True))))
    return slips


def _log_softmax_case(h: list, t: float, what: str, nonfinite: str | None = None) -> Case:
    """A case on preferences ``h`` at temperature ``t`` (called without ``t`` when it is 1: the default)."""
    h_arr = np.asarray(h, dtype=np.float64)

    def case(fn: Callable[..., object]) -> str | None:
        try:
            got = fn(h_arr.copy(), t) if t != 1.0 else fn(h_arr.copy())
        except ValueError as exc:
            if "broadcast" not in str(exc):
                raise
            return (f"log_softmax {what}: shapes do not broadcast ({exc}); keep the reduced axis, "
                    "h.max(axis=-1, keepdims=True), so that (B, A) - (B, 1) works")
        label = f"log_softmax(h, T={t:g}) {what}"
        hint = _diagnose(got, reference_log_softmax(h_arr, t), _log_softmax_slips(h_arr, t), label, nonfinite)
        if hint and "is wrong" in hint and h_arr.ndim == 2:
            arr = _array(got)
            if arr is not None and arr.shape == h_arr.shape and not np.allclose(np.exp(arr).sum(-1), 1, atol=1e-6):
                return (f"{label}: exp of each row does not sum to 1: normalise over the last axis "
                        "(max and sum with axis=-1, keepdims=True)")
        return hint

    case.__doc__ = f"log_softmax {what}"
    return case


LOG_SOFTMAX_CASES: list[Case] = [
    _log_softmax_case([0.5, -1.0, 2.0], 1.0, "for one state, h of shape (3,)"),
    _log_softmax_case([[1.0, 3.0, -2.0, 0.0], [0.0, 0.5, 4.0, 1.0], [2.0, 2.0, 2.0, -1.0]], 2.5,
                      "for a batch, h of shape (3, 4)"),
    _log_softmax_case([[1.0, 3.0, -2.0], [0.0, 0.5, 4.0], [-1.0, 2.0, 0.5]], 1.0, "for a square batch (3, 3)"),
    _log_softmax_case([[1000.0, 1001.0, 999.0], [-1000.0, -1002.0, -1001.0]], 1.0,
                      "for large preferences (+-1000)", nonfinite=f"NaN or infinity for preferences near +-1000: "
                      f"{STABLE}"),
    _log_softmax_case([[0.0, -800.0], [40.0, -40.0]], 0.5, "for preferences far apart (0 and -800)",
                      nonfinite="-inf for preferences far apart: pi underflowed to 0 and log(0) = -inf; compute "
                      "log pi = x - max - log sum exp(x - max) directly instead of the log of a softmax"),
]


# ------------------------------------------------------------ 2. categorical_log_prob
def _categorical_slips(h: np.ndarray, a: np.ndarray, t: float) -> Slips:
    lp = reference_log_softmax(h, t)
    rows = np.arange(len(a))
    n = h.shape[1]
    off = "off by one in the action index: action a is column a of h (0-based), pick lp[i, actions[i]]"
    slips = [
        ("you returned pi(a|s), not log pi(a|s)", np.exp(lp[rows, a])),
        ("the preference h(s, a) / T is not a log-probability: subtract log sum_b exp(h_b / T) (your log_softmax)",
         h[rows, a] / t),
        (off, lp[rows, (a + 1) % n]),
        (off, lp[rows, (a - 1) % n]),
    ]
    if t != 1.0:
        slips += [
            ("the temperature is missing: log pi = log_softmax(h / T)", reference_log_softmax(h)[rows, a]),
            ("you multiplied by the temperature: log pi = log_softmax(h / T), divide by T",
             reference_log_softmax(h * t)[rows, a]),
        ]
    return slips


def _categorical_case(h: list, a: list[int], t: float, what: str, nonfinite: str | None = None) -> Case:
    h_arr = np.asarray(h, dtype=np.float64)
    a_arr = np.asarray(a, dtype=np.int64)

    def case(fn: Callable[..., object]) -> str | None:
        got = fn(h_arr.copy(), a_arr.copy(), t) if t != 1.0 else fn(h_arr.copy(), a_arr.copy())
        label = f"categorical_log_prob {what}"
        arr = _array(got)
        b = len(a_arr)
        if arr is not None and arr.shape in ((b, h_arr.shape[1]), (b, b)) and arr.shape != (b,):
            return (f"{label} has shape {arr.shape}, expected ({b},): index row i with actions[i], "
                    "lp[np.arange(len(actions)), actions] (not lp[actions] or lp[:, actions])")
        hint = _diagnose(got, reference_categorical_log_prob(h_arr, a_arr, t), _categorical_slips(h_arr, a_arr, t),
                         label, nonfinite)
        return hint

    case.__doc__ = f"categorical_log_prob {what}"
    return case


CATEGORICAL_CASES: list[Case] = [
    _categorical_case([[0.2, -1.0, 1.5], [2.0, 0.0, -0.5], [0.0, 0.0, 1.0], [-1.0, 3.0, 0.5]], [2, 0, 1, 0], 1.0,
                      "for 4 states, 3 actions"),
    _categorical_case([[0.3, -0.4], [1.2, 0.1], [-2.0, 0.7]], [1, 0, 0], 0.5,
                      "for CartPole's 2 actions at T = 0.5"),
    _categorical_case([[900.0, 1000.0], [-700.0, 0.0], [5.0, 5.0]], [0, 0, 1], 1.0,
                      "for large preferences", nonfinite=f"NaN or infinity for large preferences: use your stable "
                      f"log_softmax ({STABLE})"),
]


def check_against_policy(fn: Callable[..., object], seed: int = 0, batch: int = 32) -> float:
    """max |fn(h, a, T) - SoftmaxPolicy.log_prob| on random states: the student's maths is the trainer's."""
    import torch

    from helpers.discrete import SoftmaxPolicy

    torch.manual_seed(seed)
    policy = SoftmaxPolicy(temperature=0.8)
    obs = torch.randn(batch, 4)
    actions = torch.randint(0, 2, (batch,))
    z = torch.stack([actions.float(), torch.zeros(batch)], dim=1)
    want = policy.log_prob(obs, z).detach().numpy().astype(np.float64)
    h = policy.pref_net(obs).detach().numpy().astype(np.float64)
    got = np.asarray(fn(h, actions.numpy(), 0.8), dtype=np.float64)
    return float(np.max(np.abs(got - want)))

