"""Hidden cases of notebook 04 (discrete actions): a stable log-softmax, the categorical log-probability, the entropy.

* ``log_softmax(h, temperature)``: log pi over the LAST axis of the action
  preferences ``h`` (``(A,)`` or ``(B, A)``), ``x = h / T``,
  ``log pi = x - max(x) - log sum exp(x - max(x))``;
* ``categorical_log_prob(h, actions, temperature)``: ``log pi(a_i | s_i)`` for
  ``h (B, A)`` and integer ``actions (B,)``, shape ``(B,)``;
* ``softmax_entropy(h, temperature)``: ``H = -sum_a pi(a) log pi(a)`` in nats
  over the last axis, shape ``()`` or ``(B,)``, finite for any finite ``h``
  (``0 log 0 = 0``), ``T = inf`` included.

The references are ``helpers.discrete``'s. When an answer is wrong, the case
recomputes the usual slips (no max subtracted, one max for the whole batch
instead of one per row, the log of a softmax that underflowed, the wrong axis
for the max or the sum, the temperature left out or multiplied, the
probabilities instead of their log, the sign, log10, an off-by-one action index,
rows indexed by the actions, the greedy action's log-probability; for the
entropy also log2, the mean over the actions, h / T taken for log pi, nan from
0 log 0 or hidden by nansum, the per-action terms left unsummed) and names the
one the answer equals (``helpers.checks.diagnose``). An answer that is infinite
somewhere is compared with the unstable slips by where it is infinite.

``log_softmax`` must return an array (or a tensor): the solution of the next
exercise indexes it as ``lp[rows, actions]``. ``softmax_entropy`` may return
any numbers of the right shape (the cell after it takes ``float`` of one state's
and ``np.asarray`` of a batch's). No function may change ``h``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from helpers.checks import Case
from helpers.checks import as_array as _array
from helpers.checks.diagnose import diagnose, first_slip
from helpers.discrete import categorical_log_prob as reference_categorical_log_prob
from helpers.discrete import entropy as reference_softmax_entropy
from helpers.discrete import log_softmax as reference_log_softmax

__all__ = [
    "CATEGORICAL_CASES",
    "ENTROPY_CASES",
    "LOG_SOFTMAX_CASES",
    "reference_categorical_log_prob",
    "reference_log_softmax",
    "reference_softmax_entropy",
]

STABLE = (
    "subtract the max of each row before exp (log pi does not change when every h is shifted by the same amount, "
    "and exp(h - max) is at most 1)"
)


Slips = list[tuple[str, np.ndarray]]


def _same_breakdown(arr: np.ndarray, value: np.ndarray) -> bool:
    """``arr`` is infinite or NaN exactly where ``value`` is, and equal to it elsewhere."""
    bad = ~np.isfinite(arr)
    return (arr.shape == value.shape and bool(bad.any()) and np.array_equal(bad, ~np.isfinite(value))
            and bool(np.allclose(arr[~bad], value[~bad], atol=1e-6, rtol=1e-5)))


def _breakdown(want: np.ndarray, breakdowns: Slips, otherwise: str | None) -> Callable[[np.ndarray], str | None]:
    """The hint for an answer with NaN or infinity: the unstable slip that breaks down where it does, else
    ``otherwise``."""

    def hint(arr: np.ndarray) -> str | None:
        return first_slip(arr, want, breakdowns, _same_breakdown) or otherwise

    return hint


# ------------------------------------------------------------ 1. log_softmax
def _log_softmax_slips(h: np.ndarray, t: float) -> Slips:
    with np.errstate(all="ignore"):
        return _log_softmax_slips_raw(h, t)


def _log_softmax_slips_raw(h: np.ndarray, t: float) -> Slips:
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
    z = x - x.max(-1, keepdims=True)
    slips += [
        ("the sign is flipped: log pi <= 0, you returned -log pi", -ref),
        ("np.log10 is the base-10 log: log pi needs the natural log, np.log",
         z - np.log10(np.exp(z).sum(-1, keepdims=True))),
    ]
    if h.ndim == 2:
        z0 = x - x.max(0, keepdims=True)
        slips += [
            ("you normalised over axis 0 (the batch of states): the actions are the LAST axis (axis=-1)",
             z0 - np.log(np.exp(z0).sum(0, keepdims=True))),
            ("you subtracted the max of each column (axis=0): subtract the max of each row, axis=-1 (a shift "
             "leaves log pi unchanged only if it is the same for every action of the row)",
             z0 - np.log(np.exp(z0).sum(-1, keepdims=True))),
            ("the sum in log sum exp runs over axis 0 (the batch): sum each row's actions, axis=-1, keepdims=True",
             z - np.log(np.exp(z).sum(0, keepdims=True))),
            ("the sum in log sum exp runs over the whole array: sum each row's actions, axis=-1, keepdims=True",
             z - np.log(np.exp(z).sum())),
            ("the log sum exp runs over the whole array: compute it for each row, axis=-1, keepdims=True",
             x - x.max() - np.log(np.exp(x - x.max()).sum())),
        ]
    return slips


def _log_softmax_breakdowns(h: np.ndarray, t: float) -> Slips:
    """The unstable slips, computed as the student would (infinite where theirs is)."""
    x = h / t
    with np.errstate(all="ignore"):
        e = np.exp(x - x.max(-1, keepdims=True))
        slips = [
            (f"exp overflowed: {STABLE}", x - np.log(np.exp(x).sum(-1, keepdims=True))),
            ("you subtracted one max for the whole batch (h.max()): subtract the max of each row, "
             "h.max(axis=-1, keepdims=True); a row far below the batch's max underflows to exp(...) = 0, and its "
             "log is -inf", x - x.max() - np.log(np.exp(x - x.max()).sum(-1, keepdims=True))),
            ("-inf where pi underflowed to 0: log(0) = -inf; compute log pi = x - max - log sum exp(x - max) "
             "directly instead of the log of a softmax", np.log(e / e.sum(-1, keepdims=True))),
        ]
    return slips


def _call_log_softmax(fn: Callable[..., object], h: np.ndarray, t: float, what: str) -> tuple[object, str | None]:
    """``(fn(h[, t]), None)``, or ``(None, hint)`` when numpy refused an axis or a broadcast."""
    try:
        with np.errstate(all="ignore"):
            return (fn(h, t) if t != 1.0 else fn(h)), None
    except np.exceptions.AxisError as exc:
        return None, (f"log_softmax {what}: {exc}; use axis=-1, the last axis, which is the actions' for one state "
                      "(A,) and for a batch (B, A)")
    except ValueError as exc:
        if "broadcast" not in str(exc):
            raise
        return None, (f"log_softmax {what}: shapes do not broadcast ({exc}); keep the reduced axis, "
                      "h.max(axis=-1, keepdims=True), so that (B, A) - (B, 1) works")


def _rows_not_normalised(arr: np.ndarray, label: str) -> str | None:
    """For a batch whose rows' probabilities do not sum to 1 (a sum over the wrong axis that broadcast), the hint."""
    if arr.ndim == 2 and not np.allclose(np.exp(arr).sum(-1), 1, atol=1e-6):
        return (f"{label}: exp of each row does not sum to 1: normalise over the last axis "
                "(max and sum with axis=-1, keepdims=True)")
    return None


def _log_softmax_case(h: list, t: float, what: str, nonfinite: str | None = None) -> Case:
    """A case on preferences ``h`` at temperature ``t`` (called without ``t`` when it is 1: the default)."""
    h_arr = np.asarray(h, dtype=np.float64)

    def case(fn: Callable[..., object]) -> str | None:
        given = h_arr.copy()
        got, hint = _call_log_softmax(fn, given, t, what)
        if hint:
            return hint
        if not np.array_equal(given, h_arr):
            return ("log_softmax changed the h it was given (h -= ... or h /= ... work in place): compute new arrays "
                    "and leave h as it was")
        if got is not None and not isinstance(got, np.ndarray | np.generic) and not hasattr(got, "detach"):
            return (f"log_softmax returned a {type(got).__name__}: return a numpy array of h's shape (the next "
                    "exercise indexes it, lp[rows, actions])")
        label = f"log_softmax(h, T={t:g}) {what}"
        want = reference_log_softmax(h_arr, t)
        return diagnose(got, want, _log_softmax_slips(h_arr, t), label,
                        nonfinite=_breakdown(want, _log_softmax_breakdowns(h_arr, t), nonfinite),
                        otherwise=lambda arr: _rows_not_normalised(arr, label))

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
        ("the sign is flipped: log pi <= 0, you returned -log pi(a|s) (the loss's sign belongs in the loss)",
         -lp[rows, a]),
        ("that is the log-probability of the most likely action (the max of each row): pick the action taken, "
         "lp[i, actions[i]]", lp.max(-1)),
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


def _categorical_shape_hint(arr: np.ndarray | None, b: int, n_actions: int, label: str) -> str | None:
    """The hint for the shapes a batch of ``b`` log-probabilities is usually given by mistake, else None."""
    if arr is None or arr.shape == (b,):
        return None
    if arr.shape in ((b, n_actions), (b, b)):
        return (f"{label} has shape {arr.shape}, expected ({b},): index row i with actions[i], "
                "lp[np.arange(len(actions)), actions] (not lp[actions] or lp[:, actions])")
    if arr.shape == (b, 1):
        return (f"{label} has shape ({b}, 1), expected ({b},): one number per row, drop the last axis "
                "(take_along_axis keeps it: add [:, 0])")
    if arr.shape == ():
        return (f"{label} is one number, expected shape ({b},): one log-probability per row, do not sum or "
                "average them")
    return None


def _categorical_case(h: list, a: list[int], t: float, what: str, nonfinite: str | None = None) -> Case:
    h_arr = np.asarray(h, dtype=np.float64)
    a_arr = np.asarray(a, dtype=np.int64)

    def case(fn: Callable[..., object]) -> str | None:
        given = h_arr.copy()
        with np.errstate(all="ignore"):
            got = fn(given, a_arr.copy(), t) if t != 1.0 else fn(given, a_arr.copy())
        if not np.array_equal(given, h_arr):
            return ("categorical_log_prob changed the h it was given (h -= ... or h /= ... work in place): compute "
                    "new arrays and leave h as it was")
        label = f"categorical_log_prob {what}"
        hint = None if got is None else _categorical_shape_hint(_array(got), len(a_arr), h_arr.shape[1], label)
        return hint or diagnose(got, reference_categorical_log_prob(h_arr, a_arr, t),
                                _categorical_slips(h_arr, a_arr, t), label, nonfinite=nonfinite)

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



# ------------------------------------------------------------ 3. softmax_entropy
ZERO_LOG_ZERO = (
    "NaN where a probability underflowed to 0: in floating point 0 * log(0) = 0 * (-inf) = nan, but the term's limit "
    "is 0 (0 log 0 = 0): take log pi from a stable log-softmax (your log_softmax, finite for any finite h) instead of "
    "np.log of the probabilities"
)
OVERFLOW = (
    f"exp overflowed: np.exp(h / T) is inf for large preferences and inf / inf is nan; {STABLE}, or build on your "
    "log_softmax"
)


def _entropy_parts(h: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x = h / T, log pi and pi over the last axis (the reference's)."""
    lp = reference_log_softmax(h, t)
    return h / t, lp, np.exp(lp)


def _entropy_slips(h: np.ndarray, t: float) -> Slips:
    with np.errstate(all="ignore"):
        return _entropy_slips_raw(h, t)


def _entropy_slips_raw(h: np.ndarray, t: float) -> Slips:
    ref = reference_softmax_entropy(h, t)
    x, lp, p = _entropy_parts(h, t)
    z = x - x.max(-1, keepdims=True)
    e = np.exp(z)
    naive = np.exp(x) / np.exp(x).sum(-1, keepdims=True)
    slips = [
        ("np.log2 gives bits: the entropy here is in nats, use the natural log, np.log", ref / np.log(2)),
        ("np.log10 is the base-10 log: the entropy in nats needs the natural log, np.log", ref / np.log(10)),
        ("the sign is flipped: H = -sum_a pi(a) log pi(a) >= 0 (log pi <= 0), you returned sum_a pi(a) log pi(a)",
         -ref),
        ("you averaged over the actions: the entropy is the SUM over the actions of -pi(a) log pi(a), not their mean",
         ref / h.shape[-1]),
        ("log pi is not h / T: subtract log sum_b exp(h_b / T) as well (your log_softmax gives log pi)",
         -(p * x).sum(-1)),
        ("log pi is not h / T - max: the rows are shifted but not normalised, subtract log sum_b exp(x_b - max) as "
         "well (your log_softmax gives log pi)", -(p * z).sum(-1)),
        ("the probabilities are not normalised: divide exp(h / T - max) by its sum over the actions, so that pi sums "
         "to 1 (or take pi = exp(log_softmax(h, T)))", -(e * z).sum(-1)),
        (f"H came out 0 where exp(h / T) overflowed: inf / inf is nan, and nansum or np.where(p > 0, ...) turned "
         f"that nan into 0; {STABLE}, or build on your log_softmax", np.nansum(-naive * np.log(naive), -1)),
    ]
    if t != 1.0:
        slips += [
            ("the temperature is missing: pi = softmax(h / T), divide the preferences by T",
             reference_softmax_entropy(h)),
            ("you multiplied by the temperature: pi = softmax(h / T), divide by T", reference_softmax_entropy(h * t)),
        ]
    if h.ndim == 2:
        z0 = x - x.max(0, keepdims=True)
        p0 = np.exp(z0) / np.exp(z0).sum(0, keepdims=True)
        g = np.exp(x - x.max())
        pg = g / g.sum(-1, keepdims=True)
        slips += [
            ("you normalised over axis 0 (the batch of states): the actions are the LAST axis (axis=-1)",
             -(p0 * np.log(p0)).sum(-1)),
            ("you summed over axis 0 (the batch of states): sum each state's actions, axis=-1", -(p * lp).sum(0)),
            ("you subtracted one max for the whole batch (h.max()): subtract the max of each row, "
             "h.max(axis=-1, keepdims=True); a row far below the batch's max underflows to exp(...) = 0 for every "
             "action, 0 / 0 is nan, and nansum or np.where turned it into 0", np.nansum(-pg * np.log(pg), -1)),
        ]
    return slips


def _entropy_breakdowns(h: np.ndarray, t: float) -> Slips:
    """The unstable slips, computed as the student would (NaN or infinite where theirs is)."""
    x = h / t
    with np.errstate(all="ignore"):
        _, _, p = _entropy_parts(h, t)
        naive = np.exp(x) / np.exp(x).sum(-1, keepdims=True)
        lse = x - np.log(np.exp(x).sum(-1, keepdims=True))
        slips = [
            (ZERO_LOG_ZERO, -(p * np.log(p)).sum(-1)),
            (OVERFLOW, -(naive * np.log(naive)).sum(-1)),
            (OVERFLOW, -(np.exp(lse) * lse).sum(-1)),
        ]
        if h.ndim == 2:
            g = np.exp(x - x.max())
            pg = g / g.sum(-1, keepdims=True)
            slips.append(("you subtracted one max for the whole batch (h.max()): subtract the max of each row, "
                          "h.max(axis=-1, keepdims=True); a row far below the batch's max underflows to exp(...) = 0 "
                          "for every action, and 0 / 0 is nan", -(pg * np.log(pg)).sum(-1)))
    return slips


def _entropy_shape_hint(arr: np.ndarray | None, h: np.ndarray, t: float, label: str) -> str | None:
    """The hint for the shapes the entropy is usually given by mistake, else None."""
    want = h.shape[:-1]
    if arr is None or arr.shape == want:
        return None
    one = "one number per state" if h.ndim == 2 else "one number (shape ())"
    if arr.shape == h.shape:
        _, lp, p = _entropy_parts(h, t)

        def close(v: np.ndarray) -> bool:
            return bool(np.allclose(arr, v, atol=1e-6, rtol=1e-5))

        if close(-p * lp) or close(p * lp):
            return (f"{label} has shape {arr.shape}, expected {want}: you returned -pi(a) log pi(a) for each action; "
                    "the entropy is their sum over the actions (axis=-1)")
        if close(p):
            return f"{label}: you returned the probabilities pi; the entropy is {one}, -sum_a pi(a) log pi(a)"
        if close(lp):
            return f"{label}: you returned log pi; the entropy is {one}, -sum_a pi(a) log pi(a)"
        return (f"{label} has shape {arr.shape}, the shape of h, expected {want}: the entropy is {one}, a sum over "
                "the actions (axis=-1)")
    if arr.shape == (*want, 1):
        return (f"{label} has shape {arr.shape}, expected {want}: {one}, drop keepdims=True from the sum over the "
                "actions (or index [..., 0])")
    if h.ndim == 2 and arr.shape == ():
        return (f"{label} is one number, expected shape {want}: one entropy per state; sum over the actions only "
                "(axis=-1), not over the whole array, and do not average over the states")
    if h.ndim == 2 and arr.shape == h.shape[1:]:
        return (f"{label} has shape {arr.shape}, expected {want}: you summed over axis 0 (the batch of states); sum "
                "each state's actions, axis=-1")
    return None


def _call_entropy(fn: Callable[..., object], h: np.ndarray, t: float, what: str) -> tuple[object, str | None]:
    """``(fn(h, t), None)``, or ``(None, hint)`` when numpy refused an axis or a broadcast."""
    try:
        with np.errstate(all="ignore"):
            return fn(h, t), None
    except np.exceptions.AxisError as exc:
        return None, (f"softmax_entropy {what}: {exc}; use axis=-1, the last axis, which is the actions' for one "
                      "state (A,) and for a batch (B, A)")
    except ValueError as exc:
        if "broadcast" not in str(exc):
            raise
        return None, (f"softmax_entropy {what}: shapes do not broadcast ({exc}); keep the reduced axis in the max "
                      "and the sum you normalise with, x.max(axis=-1, keepdims=True), so that (B, A) - (B, 1) works")


def _entropy_case(h: list, t: float, what: str, nonfinite: str | None = None) -> Case:
    """A case on preferences ``h`` at temperature ``t`` (always passed, even when it is 1)."""
    h_arr = np.asarray(h, dtype=np.float64)

    def case(fn: Callable[..., object]) -> str | None:
        given = h_arr.copy()
        got, hint = _call_entropy(fn, given, t, what)
        if hint:
            return hint
        if not np.array_equal(given, h_arr):
            return ("softmax_entropy changed the h it was given (h -= ... or h /= ... work in place): compute new "
                    "arrays and leave h as it was")
        label = f"softmax_entropy(h, T={t:g}) {what}"
        hint = None if got is None else _entropy_shape_hint(_array(got), h_arr, t, label)
        if hint:
            return hint
        want = reference_softmax_entropy(h_arr, t)
        return diagnose(got, want, _entropy_slips(h_arr, t), label,
                        nonfinite=_breakdown(want, _entropy_breakdowns(h_arr, t), nonfinite))

    case.__doc__ = f"softmax_entropy {what}"
    return case


ENTROPY_CASES: list[Case] = [
    _entropy_case([0.5, -1.0, 2.0], 1.0, "for one state, h of shape (3,)"),
    _entropy_case([[1.0, 3.0, -2.0, 0.0], [0.0, 0.5, 4.0, 1.0], [2.0, 2.0, 2.0, -1.0]], 2.5,
                  "for a batch, h of shape (3, 4)"),
    _entropy_case([[1.0, 3.0, -2.0], [0.0, 0.5, 4.0], [-1.0, 2.0, 0.5]], 0.5, "for a square batch (3, 3)"),
    _entropy_case([[0.0, -800.0], [40.0, -40.0]], 1.0, "for preferences far apart (0 and -800)",
                  nonfinite=ZERO_LOG_ZERO),
    _entropy_case([[1000.0, 1001.0, 999.0], [-1000.0, -1002.0, -1001.0]], 1.0, "for large preferences (+-1000)",
                  nonfinite=f"NaN or infinity for preferences near +-1000: {OVERFLOW}"),
    _entropy_case([2.0, 1.0, -1.0], 0.002, "near T = 0 (pi is almost greedy, H almost 0)",
                  nonfinite="NaN or infinity near T = 0: h / T is large, so exp(h / T) overflows and the smaller "
                  "probabilities underflow to 0; shift by the max before exp and count 0 log 0 as 0 (your "
                  "log_softmax does both)"),
    _entropy_case([[0.5, -1.0, 2.0], [3.0, 3.0, -3.0]], np.inf, "at T = inf (pi uniform, H = log 3)",
                  nonfinite="NaN or infinity at T = inf: h / T is 0 for every finite h, so pi is uniform and "
                  "H = log A; divide h by T (do not multiply by 1 / T after something infinite)"),
]
