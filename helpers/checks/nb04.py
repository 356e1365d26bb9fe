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
0 log 0 or hidden by nansum, the per-action terms left unsummed, and a special
case for T = inf that returns one number for a batch, counts the states or
assumes two actions) and names the one the answer equals
(``helpers.checks.diagnose``). An answer that is infinite somewhere is compared
with the unstable slips by where it is infinite.

Every hint is a ``helpers.checks.Hint`` in three steps: the symptom and the idea
of the notebook to revisit in words, then where in the answer the mistake is
(with the values the case computed), then the fix.

What each answer must be before its values are compared is one ``Form`` per
exercise (``LOG_SOFTMAX_FORM``, ``CATEGORICAL_FORM``, ``ENTROPY_FORM``), read by
``diagnose``: ``log_softmax`` returns an array (or a tensor), since the solution
of the next exercise indexes it by rows and actions; ``categorical_log_prob``
any container of one number per state (the next cell takes ``np.asarray`` of
it); ``softmax_entropy`` any numbers of the right shape (the cell after it takes
``float`` of one state's and ``np.asarray`` of a batch's). No function may
change ``h``. The shapes a usual slip gives (one value per action, a kept axis,
one number for a batch) are named before the form's generic shape hint.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from helpers.checks import Case, Hint
from helpers.checks import as_array as _array
from helpers.checks.diagnose import Form, diagnose, first_slip, form_hint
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
    "subtract the max of each row before exp, z = x - x.max(axis=-1, keepdims=True) (log pi does not change when "
    "every h is shifted by the same amount, and exp(z) is at most 1), then log pi = z - log(sum(exp(z)))"
)
LOG_SOFTMAX_FIX = ("x = h / temperature; z = x - x.max(axis=-1, keepdims=True); "
                   "return z - np.log(np.exp(z).sum(axis=-1, keepdims=True))")


Slips = list[tuple[Hint, np.ndarray]]
Said = str | Hint | None


SECTION_3 = "section 3 shows how the shifted form avoids overflow and underflow"


def _not_finite(form: Form, label: str) -> Hint:
    """The hint for NaN or infinity that none of the unstable slips explains."""
    return Hint(f"{form.name} is not finite everywhere: {SECTION_3}", f"{label} contains NaN or infinity",
                form.formula)


def _same_breakdown(arr: np.ndarray, value: np.ndarray) -> bool:
    """``arr`` is infinite or NaN exactly where ``value`` is, and equal to it elsewhere."""
    bad = ~np.isfinite(arr)
    return (arr.shape == value.shape and bool(bad.any()) and np.array_equal(bad, ~np.isfinite(value))
            and bool(np.allclose(arr[~bad], value[~bad], atol=1e-6, rtol=1e-5)))


def _breakdown(want: np.ndarray, breakdowns: Slips, otherwise: Hint) -> Callable[[np.ndarray], Said]:
    """The hint for an answer with NaN or infinity: the unstable slip that breaks down where it does, else
    ``otherwise``."""

    def hint(arr: np.ndarray) -> Said:
        return first_slip(arr, want, breakdowns, _same_breakdown) or otherwise

    return hint


def _axis_error(name: str, what: str, exc: Exception) -> Hint:
    return Hint(f"{name} fails on one state alone: the actions are the last axis, for one state as for a batch",
                f"{name} {what}: {exc}", "use axis=-1, the last axis, which is the actions' for one state (A,) and "
                "for a batch (B, A)")


def _broadcast_error(name: str, what: str, exc: Exception, reduced: str) -> Hint:
    return Hint(f"{name} fails on a batch: each state's largest value and total must keep their axis to be taken "
                "away from that state's row", f"{name} {what}: shapes do not broadcast ({exc})",
                f"keep the reduced axis, {reduced}, so that (B, A) - (B, 1) works")


# ------------------------------------------------------------ 1. log_softmax
def _log_softmax_slips(h: np.ndarray, t: float) -> Slips:
    with np.errstate(all="ignore"):
        return _log_softmax_slips_raw(h, t)


def _temperature_slips(name: str, missing: np.ndarray, times: np.ndarray) -> Slips:
    """The temperature left out, or multiplied instead of divided (only told apart from the right answer at T != 1)."""
    return [
        (Hint(f"{name} does not depend on the temperature: the softmax is taken of the preferences divided by it",
              "the temperature is missing: the preferences are never divided by T",
              "x = h / temperature first, and everything after it on x"), missing),
        (Hint(f"{name} uses the temperature the wrong way round: a higher temperature must flatten the distribution, "
              "and yours sharpens it", "you multiplied by the temperature where the preferences are divided by it",
              "pi = softmax(h / T): x = h / temperature, not h * temperature"), times),
    ]


def _log_softmax_slips_raw(h: np.ndarray, t: float) -> Slips:
    ref = reference_log_softmax(h, t)
    x = h / t
    slips = [
        (Hint("the answer holds the probabilities themselves, not their logarithms: the policy gradient needs the "
              "log-probability", "you returned the probabilities pi, not their log: every value lies between 0 and "
              "1", "return log pi itself, z - log(sum(exp(z))), without an exp at the end"), np.exp(ref)),
        (Hint("each row is shifted by its largest value but not normalised: its probabilities do not sum to one",
              "the rows are shifted but not normalised: the largest value of every row is exactly 0, the log of "
              "the sum of exponentials is never taken away",
              "subtract np.log(np.exp(z).sum(axis=-1, keepdims=True)) as well, with z = x - x.max(axis=-1, "
              "keepdims=True)"), x - x.max(-1, keepdims=True)),
    ]
    if t != 1.0:
        slips += _temperature_slips("log_softmax", reference_log_softmax(h), reference_log_softmax(h * t))
        slips.append((Hint("the temperature comes in at the wrong moment: the softmax is taken of the scaled "
                           "preferences, so the scaling comes before normalising",
                           "T was applied after normalising: you divided the log-softmax of h by T, so the rows no "
                           "longer normalise", "divide h by T first, then take the log-softmax of h / T"),
                      reference_log_softmax(h) / t))
    z = x - x.max(-1, keepdims=True)
    slips += [
        (Hint("every value has the wrong sign: a log-probability is never positive",
              "the sign is flipped: log pi <= 0, you returned -log pi", "return z - log(sum(exp(z))) without the "
              "minus in front"), -ref),
        (Hint("the logarithm has the wrong base: the log-softmax takes the natural logarithm, the inverse of the "
              "exponential", "np.log10 is the base-10 log, in the log of the sum of exponentials",
              "log pi needs the natural log, np.log"), z - np.log10(np.exp(z).sum(-1, keepdims=True))),
    ]
    if h.ndim == 2:
        slips += _log_softmax_axis_slips(x, z)
    return slips


def _log_softmax_axis_slips(x: np.ndarray, z: np.ndarray) -> Slips:
    """A batch normalised, shifted or summed over the states (axis 0) or the whole array instead of each row."""
    z0 = x - x.max(0, keepdims=True)
    return [
        (Hint("the batch is normalised across the states instead of across the actions: each state's probabilities "
              "sum to one on their own", "you normalised over axis 0 (the batch of states): the actions are the "
              "LAST axis", "axis=-1 with keepdims=True, in the max and in the sum"),
         z0 - np.log(np.exp(z0).sum(0, keepdims=True))),
        (Hint("each row is shifted by numbers that differ from action to action, which changes its probabilities: a "
              "shift leaves the softmax unchanged only when it is the same for every action of a state",
              "you subtracted the max of each column (axis=0)", "subtract the max of each row, x.max(axis=-1, "
              "keepdims=True)"), z0 - np.log(np.exp(z0).sum(-1, keepdims=True))),
        (Hint("the normalising total runs across the states instead of across the actions of one state",
              "the sum in log sum exp runs over axis 0 (the batch)", "sum each row's actions: np.exp(z).sum(axis=-1, "
              "keepdims=True)"), z - np.log(np.exp(z).sum(0, keepdims=True))),
        (Hint("the normalising total mixes every state of the batch: each state has a total of its own",
              "the sum in log sum exp runs over the whole array", "sum each row's actions, axis=-1, keepdims=True"),
         z - np.log(np.exp(z).sum())),
        (Hint("the whole batch is normalised as one big distribution: each state needs its own largest value and its "
              "own total", "the log sum exp (its max and its sum) runs over the whole array",
              "compute both for each row, axis=-1, keepdims=True"), x - x.max() - np.log(np.exp(x - x.max()).sum())),
    ]


GLOBAL_MAX = Hint(
    "one state far below the others breaks the answer: the shift that keeps the exponential finite is chosen state "
    "by state, not once for the whole batch",
    "you subtracted one max for the whole batch (h.max()): a row far below the batch's max underflows to exp(...) = 0, "
    "and its log is -inf", "subtract the max of each row, h.max(axis=-1, keepdims=True)")
LOG_OF_SOFTMAX = Hint(
    "minus infinity where a probability rounds to zero: the logarithm was taken of a probability that underflowed; "
    "section 3 asks for a form that never forms the probability",
    "-inf where pi underflowed to 0: the log of a softmax, log(0) = -inf",
    "compute log pi = x - max - log sum exp(x - max) directly instead of the log of a softmax")


def _log_softmax_breakdowns(h: np.ndarray, t: float) -> Slips:
    """The unstable slips, computed as the student would (infinite where theirs is)."""
    x = h / t
    with np.errstate(all="ignore"):
        e = np.exp(x - x.max(-1, keepdims=True))
        return [
            (Hint("the answer breaks down for large preferences: the exponential overflows; section 3 shows the "
                  "shift by one number per state that avoids it",
                  "exp overflowed: exp of the preferences themselves is inf for h near 1000, and inf / inf is nan",
                  STABLE), x - np.log(np.exp(x).sum(-1, keepdims=True))),
            (GLOBAL_MAX, x - x.max() - np.log(np.exp(x - x.max()).sum(-1, keepdims=True))),
            (LOG_OF_SOFTMAX, np.log(e / e.sum(-1, keepdims=True))),
        ]


def _call(form: Form, fn: Callable[..., object], *args: object, what: str, reduced: str,
          default_t: bool = True) -> tuple[object, tuple[str, ...], Hint | None]:
    """``form.call`` of ``fn`` on ``args``, the temperature last (left out when it is 1 and ``default_t``: the
    default): the answer, the inputs it changed and None; or a hint when numpy refused an axis or a broadcast."""
    run = (lambda *a: fn(*a[:-1])) if default_t and args[-1] == 1.0 else fn
    try:
        with np.errstate(all="ignore"):
            return (*form.call(run, *args), None)
    except np.exceptions.AxisError as exc:
        return None, (), _axis_error(form.name, what, exc)
    except ValueError as exc:
        if "broadcast" not in str(exc):
            raise
        return None, (), _broadcast_error(form.name, what, exc, reduced)


def _rows_not_normalised(arr: np.ndarray, label: str) -> Hint | None:
    """For a batch whose rows' probabilities do not sum to 1 (a sum over the wrong axis that broadcast), the hint."""
    if arr.ndim == 2 and not np.allclose(np.exp(arr).sum(-1), 1, atol=1e-6):
        return Hint("the probabilities of a state do not sum to one: the normalisation runs over the wrong axis",
                    f"{label}: exp of each row does not sum to 1", "normalise over the last axis (max and sum with "
                    "axis=-1, keepdims=True)")
    return None


LOG_SOFTMAX_FORM = Form(
    "log_softmax", ("array", "tensor"), result="the log-probabilities of the actions of each state",
    why="the next exercise picks the entries of the result by row and by action",
    shape="one log-probability per action of each state, the shape of the preferences", args=("h", "temperature"),
    unchanged=("h",), reversed_view=True, formula=LOG_SOFTMAX_FIX,
    revisit="go through the stable form of section 3 step by step",
    kind_fix="return a numpy array of h's shape (drop the .tolist() or the conversion)")
"""What log_softmax must return (an array or a tensor of h's shape), leaving h as it was."""


def _log_softmax_case(h: list, t: float, what: str, nonfinite: Hint | None = None) -> Case:
    """A case on preferences ``h`` at temperature ``t`` (called without ``t`` when it is 1: the default)."""
    h_arr = np.asarray(h, dtype=np.float64)

    def case(fn: Callable[..., object]) -> str | Hint | None:
        got, changed, hint = _call(LOG_SOFTMAX_FORM, fn, h_arr, t, what=what, reduced="h.max(axis=-1, keepdims=True)")
        if hint:
            return hint
        label = f"log_softmax(h, T={t:g}) {what}"
        want = reference_log_softmax(h_arr, t)
        return diagnose(got, want, _log_softmax_slips(h_arr, t), label, form=LOG_SOFTMAX_FORM, changed=changed,
                        nonfinite=_breakdown(want, _log_softmax_breakdowns(h_arr, t),
                                             nonfinite or _not_finite(LOG_SOFTMAX_FORM, label)),
                        otherwise=lambda arr: _rows_not_normalised(arr, label))

    case.__doc__ = f"log_softmax {what}"
    return case


LOG_SOFTMAX_CASES: list[Case] = [
    _log_softmax_case([0.5, -1.0, 2.0], 1.0, "for one state, h of shape (3,)"),
    _log_softmax_case([[1.0, 3.0, -2.0, 0.0], [0.0, 0.5, 4.0, 1.0], [2.0, 2.0, 2.0, -1.0]], 2.5,
                      "for a batch, h of shape (3, 4)"),
    _log_softmax_case([[1.0, 3.0, -2.0], [0.0, 0.5, 4.0], [-1.0, 2.0, 0.5]], 1.0, "for a square batch (3, 3)"),
    _log_softmax_case([[1000.0, 1001.0, 999.0], [-1000.0, -1002.0, -1001.0]], 1.0,
                      "for large preferences (+-1000)",
                      nonfinite=Hint("the answer is not finite for preferences near a thousand: the exponential "
                                     "overflows, and section 3 shows the shift that avoids it",
                                     "NaN or infinity for preferences near +-1000", STABLE)),
    _log_softmax_case([[0.0, -800.0], [40.0, -40.0]], 0.5, "for preferences far apart (0 and -800)",
                      nonfinite=LOG_OF_SOFTMAX),
]


# ------------------------------------------------------------ 2. categorical_log_prob
def _categorical_slips(h: np.ndarray, a: np.ndarray, t: float) -> Slips:
    lp = reference_log_softmax(h, t)
    rows = np.arange(len(a))
    n = h.shape[1]
    off = Hint("the right kind of numbers, but of a neighbouring action: actions are numbered from zero, like the "
               "columns of the preferences", "off by one in the action index: action a is column a of h (0-based)",
               "pick lp[i, actions[i]], with no +1 or -1")
    slips = [
        (Hint("the answer holds probabilities, not log-probabilities: REINFORCE's loss weights the logarithm",
              "you returned pi(a|s), not log pi(a|s): every value lies between 0 and 1",
              "pick the entries of log_softmax(h, temperature) without an exp"), np.exp(lp[rows, a])),
        (Hint("every value has the wrong sign: a log-probability is never positive, and the minus of the loss "
              "belongs to the loss", "the sign is flipped: log pi <= 0, you returned -log pi(a|s)",
              "return the picked entries of log_softmax(h, temperature) as they are"), -lp[rows, a]),
        (Hint("the answer ignores the actions that were taken: it is the log-probability of each state's most "
              "likely action", "that is the log-probability of the most likely action (the max of each row)",
              "pick the action taken, lp[np.arange(len(actions)), actions]"), lp.max(-1)),
        (Hint("the answer is the scaled preference of the action taken, not its log-probability: the preferences "
              "are not normalised yet", "the preference h(s, a) / T is not a log-probability: the log sum exp of "
              "the row is missing", "start from your log_softmax: lp = log_softmax(h, temperature), then pick "
              "lp[np.arange(len(actions)), actions]"), h[rows, a] / t),
        (off, lp[rows, (a + 1) % n]),
        (off, lp[rows, (a - 1) % n]),
    ]
    if t != 1.0:
        slips += _temperature_slips("categorical_log_prob", reference_log_softmax(h)[rows, a],
                                    reference_log_softmax(h * t)[rows, a])
    return slips


def _categorical_shape_hint(arr: np.ndarray | None, b: int, n_actions: int, label: str) -> Hint | None:
    """The hint for the shapes a batch of ``b`` log-probabilities is usually given by mistake, else None."""
    if arr is None or arr.shape == (b,):
        return None
    if arr.shape in ((b, n_actions), (b, b)):
        return Hint("the answer has a whole row of values per state: each state's row is read at its own action "
                    "only", f"{label} has shape {arr.shape}, expected ({b},): lp[actions] or lp[:, actions] pick "
                    "whole rows or whole columns", "index row i with actions[i]: lp[np.arange(len(actions)), actions]")
    if arr.shape == (b, 1):
        return Hint("one value per state, but each wrapped in an axis of its own: the loss expects a flat array of "
                    "one log-probability per step", f"{label} has shape ({b}, 1), expected ({b},): take_along_axis "
                    "keeps the last axis", "drop the last axis: add [:, 0]")
    if arr.shape == ():
        return Hint("the answer is one number for the whole batch: REINFORCE weights each step's log-probability by "
                    "that step's return", f"{label} is one number, expected shape ({b},)",
                    "one log-probability per row: do not sum or average them")
    return None


CATEGORICAL_FIX = "lp = log_softmax(h, temperature); return lp[np.arange(len(actions)), actions]"
CATEGORICAL_FORM = Form(
    "categorical_log_prob", ("array", "tensor", "list"), result="the log-probabilities of the actions taken",
    why="REINFORCE's loss weights each step's log-probability by that step's return, one per step",
    shape="one log-probability per state, at the action taken there", args=("h", "actions", "temperature"),
    unchanged=("h", "actions"), reversed_view=True, formula=CATEGORICAL_FIX,
    revisit="check your log-softmax of the scaled preferences, then which entry of each row you read")
"""What categorical_log_prob must return (one number per state, in an array, a tensor or a list), leaving h and
the actions as they were."""


def _categorical_case(h: list, a: list[int], t: float, what: str, nonfinite: Hint | None = None) -> Case:
    h_arr = np.asarray(h, dtype=np.float64)
    a_arr = np.asarray(a, dtype=np.int64)

    def case(fn: Callable[..., object]) -> str | Hint | None:
        got, changed, hint = _call(CATEGORICAL_FORM, fn, h_arr, a_arr, t, what=what,
                                   reduced="h.max(axis=-1, keepdims=True)")
        label = f"categorical_log_prob {what}"
        # an input changed or nothing returned first; then the shapes the usual slips give (one number for the batch)
        hint = hint or (form_hint(CATEGORICAL_FORM, got, None, changed) if changed or got is None else None)
        return hint or _categorical_shape_hint(_array(got), len(a_arr), h_arr.shape[1], label) or diagnose(
            got, reference_categorical_log_prob(h_arr, a_arr, t), _categorical_slips(h_arr, a_arr, t), label,
            form=CATEGORICAL_FORM, nonfinite=nonfinite or _not_finite(CATEGORICAL_FORM, label))

    case.__doc__ = f"categorical_log_prob {what}"
    return case


CATEGORICAL_CASES: list[Case] = [
    _categorical_case([[0.2, -1.0, 1.5], [2.0, 0.0, -0.5], [0.0, 0.0, 1.0], [-1.0, 3.0, 0.5]], [2, 0, 1, 0], 1.0,
                      "for 4 states, 3 actions"),
    _categorical_case([[0.3, -0.4], [1.2, 0.1], [-2.0, 0.7]], [1, 0, 0], 0.5,
                      "for CartPole's 2 actions at T = 0.5"),
    _categorical_case([[900.0, 1000.0], [-700.0, 0.0], [5.0, 5.0]], [0, 0, 1], 1.0,
                      "for large preferences",
                      nonfinite=Hint("the answer is not finite for large preferences: the log-probability has to "
                                     "come from the stable log-softmax of exercise 1",
                                     "NaN or infinity for preferences near 1000",
                                     f"use your stable log_softmax ({STABLE})")),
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
ZERO_LOG_ZERO = Hint(
    "NaN where a probability is zero: an action that is never taken adds nothing to the entropy, the limit of its "
    "term, but floating point does not know that",
    "NaN where a probability underflowed to 0: in floating point 0 * log(0) = 0 * (-inf) = nan",
    "the term's limit is 0 (0 log 0 = 0): take log pi from a stable log-softmax (your log_softmax, finite for any "
    "finite h) instead of np.log of the probabilities")
OVERFLOW = Hint(
    "the entropy is not finite for large preferences: the exponential overflows, and section 3 shows the shift that "
    "avoids it", "exp overflowed: np.exp(h / T) is inf for large preferences and inf / inf is nan",
    f"{STABLE}; or build on your log_softmax")
ENTROPY_FIX = "lp = log_softmax(h, temperature); return -(np.exp(lp) * lp).sum(axis=-1)"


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
        (Hint("the entropy is in bits: this notebook measures it in nats, with the natural logarithm",
              "np.log2 gives bits: your answer is the entropy in nats divided by log 2",
              "use the natural log, np.log (or log pi from your log_softmax)"), ref / np.log(2)),
        (Hint("the entropy is in base-ten units: this notebook measures it in nats, with the natural logarithm",
              "np.log10 is the base-10 log: your answer is the entropy in nats divided by log 10",
              "the entropy in nats needs the natural log, np.log"), ref / np.log(10)),
        (Hint("the entropy comes out negative: it never is, since every log-probability is at most zero",
              "the sign is flipped: you returned sum_a pi(a) log pi(a)",
              "H = -sum_a pi(a) log pi(a) >= 0: put the minus in front"), -ref),
        (Hint("the entropy comes out too small by the number of actions: it is a total over the actions, not an "
              "average", "you averaged over the actions (a mean over the last axis)",
              "the entropy is the SUM over the actions of -pi(a) log pi(a): .sum(axis=-1), not .mean(axis=-1)"),
         ref / h.shape[-1]),
        (Hint("the log-probabilities inside the entropy are the scaled preferences themselves, which are not "
              "normalised", "log pi is not h / T: the log sum exp of the row is missing",
              "take log pi from your log_softmax(h, temperature)"), -(p * x).sum(-1)),
        (Hint("the log-probabilities inside the entropy are shifted by the largest preference but not normalised",
              "log pi is not h / T - max: the rows are shifted but not normalised, the log sum exp(x_b - max) is "
              "missing", "take log pi from your log_softmax(h, temperature)"), -(p * z).sum(-1)),
        (Hint("the probabilities inside the entropy do not sum to one: they are the exponentials of the shifted "
              "preferences, not yet divided by their total", "the probabilities are not normalised: exp(h / T - max) "
              "is not divided by its sum over the actions", "divide by the sum so that pi sums to 1, or take pi = "
              "exp(log_softmax(h, T))"), -(e * z).sum(-1)),
        (Hint("the entropy comes out zero where the exponential overflowed: a NaN was hidden instead of avoided "
              "(section 3's shifted form avoids it)", "H came out 0 where exp(h / T) overflowed: inf / inf is nan, and "
              "nansum or np.where(p > 0, ...) turned that nan into 0", f"{STABLE}; or build on your log_softmax"),
         np.nansum(-naive * np.log(naive), -1)),
    ]
    if t != 1.0:
        slips += _temperature_slips("softmax_entropy", reference_softmax_entropy(h), reference_softmax_entropy(h * t))
    if h.ndim == 2:
        slips += _entropy_axis_slips(x, p, lp)
    return slips


def _entropy_axis_slips(x: np.ndarray, p: np.ndarray, lp: np.ndarray) -> Slips:
    """A batch normalised or summed over the states, or shifted by one max for the whole batch (nansum hiding it)."""
    z0 = x - x.max(0, keepdims=True)
    p0 = np.exp(z0) / np.exp(z0).sum(0, keepdims=True)
    g = np.exp(x - x.max())
    pg = g / g.sum(-1, keepdims=True)
    return [
        (Hint("the batch is normalised across the states instead of across the actions: each state's probabilities "
              "sum to one on their own", "you normalised over axis 0 (the batch of states): the actions are the LAST "
              "axis", "axis=-1, keepdims=True in the max and the sum of the softmax"), -(p0 * np.log(p0)).sum(-1)),
        (Hint("the total runs across the states instead of across the actions of each state",
              "you summed over axis 0 (the batch of states)", "sum each state's actions, axis=-1"),
         -(p * lp).sum(0)),
        (Hint("one state far below the others comes out with entropy zero: the shift that keeps the exponential "
              "finite is chosen state by state, not once for the whole batch",
              "you subtracted one max for the whole batch (h.max()): a row far below the batch's max underflows to "
              "exp(...) = 0 for every action, 0 / 0 is nan, and nansum or np.where turned it into 0",
              "subtract the max of each row, h.max(axis=-1, keepdims=True)"), np.nansum(-pg * np.log(pg), -1)),
    ]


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
            slips.append((Hint("NaN for one state far below the others: the shift that keeps the exponential finite "
                               "is chosen state by state, not once for the whole batch",
                               "you subtracted one max for the whole batch (h.max()): a row far below the batch's max "
                               "underflows to exp(...) = 0 for every action, and 0 / 0 is nan",
                               "subtract the max of each row, h.max(axis=-1, keepdims=True)"),
                          -(pg * np.log(pg)).sum(-1)))
    return slips


def _entropy_shape_hint(arr: np.ndarray | None, h: np.ndarray, t: float, label: str) -> Hint | None:
    """The hint for the shapes the entropy is usually given by mistake, else None."""
    want = h.shape[:-1]
    if arr is None or arr.shape == want:
        return None
    one = "one number per state" if h.ndim == 2 else "one number (shape ())"
    if arr.shape == h.shape:
        return _per_action_hint(arr, h, t, label, one)
    if arr.shape == (*want, 1):
        return Hint("one entropy per state, but each wrapped in an axis of its own",
                    f"{label} has shape {arr.shape}, expected {want}: the sum over the actions kept its axis",
                    f"{one}: drop keepdims=True from the sum over the actions (or index [..., 0])")
    if h.ndim == 2 and arr.shape == ():
        return Hint("the answer is one number for the whole batch: the figure needs one entropy per state",
                    f"{label} is one number, expected shape {want}",
                    "one entropy per state; sum over the actions only (axis=-1), not over the whole array, and do not "
                    "average over the states")
    if h.ndim == 2 and arr.shape == h.shape[1:]:
        return Hint("the total runs across the states instead of across the actions of each state",
                    f"{label} has shape {arr.shape}, expected {want}: you summed over axis 0 (the batch of states)",
                    "sum each state's actions, axis=-1")
    return None


def _per_action_hint(arr: np.ndarray, h: np.ndarray, t: float, label: str, one: str) -> Hint:
    """An answer of h's shape: the per-action terms, the probabilities, log pi, or something else per action."""
    _, lp, p = _entropy_parts(h, t)

    def close(v: np.ndarray) -> bool:
        return bool(np.allclose(arr, v, atol=1e-6, rtol=1e-5))

    if close(-p * lp) or close(p * lp):
        return Hint("the answer has one value per action: a state's entropy is a single number, the total of those "
                    "values over its actions", f"{label} has shape {arr.shape}, expected {h.shape[:-1]}: you returned "
                    "-pi(a) log pi(a) for each action", "the entropy is their sum over the actions (axis=-1)")
    if close(p):
        return Hint("the answer holds the probabilities, not the entropy they have",
                    f"{label}: you returned the probabilities pi", f"the entropy is {one}, -sum_a pi(a) log pi(a)")
    if close(lp):
        return Hint("the answer holds the log-probabilities, not the entropy they have",
                    f"{label}: you returned log pi", f"the entropy is {one}, -sum_a pi(a) log pi(a)")
    return Hint("the answer has one value per action, not one per state", f"{label} has shape {arr.shape}, the shape "
                f"of h, expected {h.shape[:-1]}", f"the entropy is {one}, a sum over the actions (axis=-1)")


def _infinite_temperature_hint(arr: np.ndarray | None, h: np.ndarray) -> Hint | None:
    """For a special case of T = inf that returns one constant: one number for a batch, log of the number of states,
    log 2 whatever the number of actions, or 0 (the greedy policy's entropy); else None."""
    if arr is None or arr.size == 0 or not np.all(np.isfinite(arr)) or not np.allclose(arr, arr.reshape(-1)[0]):
        return None
    value, (b, n) = float(arr.reshape(-1)[0]), h.shape
    want = h.shape[:-1]
    if np.isclose(value, np.log(n)) and arr.shape != want:
        return Hint("your special case for an infinite temperature gives one number for the whole batch: the "
                    "entropy is still one number per state", f"at T = inf you returned log {n} = {value:.4f} once, "
                    f"shape {arr.shape}, for a batch of {b} states: expected shape {want}",
                    "return np.full(h.shape[:-1], np.log(h.shape[-1])), or drop the special case: h / np.inf is 0, "
                    "and the stable form then gives log |A| in every row")
    if np.isclose(value, np.log(b)):
        return Hint("at an infinite temperature your answer counts the states, not the actions: the uniform policy's "
                    "entropy depends on the number of actions", f"at T = inf you returned log {b} = {value:.4f}, "
                    f"the log of the number of states (len(h) or h.shape[0]); there are {n} actions",
                    "the uniform policy over |A| actions has entropy np.log(h.shape[-1]), in every row")
    if np.isclose(value, np.log(2)):
        return Hint("at an infinite temperature your answer assumes two actions: the uniform policy's entropy depends "
                    "on how many actions there are", f"at T = inf you returned log 2 = {value:.4f} for {n} actions",
                    "np.log(h.shape[-1]) in every row, not np.log(2)")
    if np.isclose(value, 0.0):
        return Hint("at an infinite temperature your answer is zero, the entropy of a greedy policy: a high "
                    "temperature flattens the distribution towards uniform, the most uncertain one",
                    "at T = inf you returned 0 for every state", "the uniform policy over |A| actions has entropy "
                    "np.log(h.shape[-1]); h / np.inf is 0, so the stable form gives it without a special case")
    return None


ENTROPY_FORM = Form(
    "softmax_entropy", ("array", "tensor", "number", "list"), result="the entropy of each state's policy, in nats",
    why="the next cell takes float of one state's entropy and np.asarray of a batch's",
    shape="one entropy per state: one number for one state, one per row for a batch", args=("h", "temperature"),
    unchanged=("h",), reversed_view=True, one_element=False, formula=ENTROPY_FIX,
    revisit="check the probabilities and their logarithms you build it from, then the total over the actions")
"""What softmax_entropy must return (one number per state, of any kind float and np.asarray take), leaving h as it
was."""


def _entropy_case(h: list, t: float, what: str, nonfinite: Hint | None = None) -> Case:
    """A case on preferences ``h`` at temperature ``t`` (always passed, even when it is 1)."""
    h_arr = np.asarray(h, dtype=np.float64)

    def case(fn: Callable[..., object]) -> str | Hint | None:
        got, changed, hint = _call(ENTROPY_FORM, fn, h_arr, t, what=what, default_t=False,
                                   reduced="x.max(axis=-1, keepdims=True) and the sum you normalise with")
        label = f"softmax_entropy(h, T={t:g}) {what}"
        hint = hint or form_hint(ENTROPY_FORM, got, None, changed)
        if hint:
            return hint
        arr = _array(got)
        hint = (_infinite_temperature_hint(arr, h_arr) if np.isinf(t) and h_arr.ndim == 2 else None) or (
            _entropy_shape_hint(arr, h_arr, t, label))
        want = reference_softmax_entropy(h_arr, t)
        return hint or diagnose(got, want, _entropy_slips(h_arr, t), label, form=ENTROPY_FORM,
                                nonfinite=_breakdown(want, _entropy_breakdowns(h_arr, t),
                                                     nonfinite or _not_finite(ENTROPY_FORM, label)))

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
                  nonfinite=Hint(OVERFLOW.symptom, f"NaN or infinity for preferences near +-1000: {OVERFLOW.where}",
                                 OVERFLOW.fix)),
    _entropy_case([2.0, 1.0, -1.0], 0.002, "near T = 0 (pi is almost greedy, H almost 0)",
                  nonfinite=Hint("the entropy is not finite near a temperature of zero: the scaled preferences are "
                                 "huge, so the exponential overflows and the smaller probabilities underflow",
                                 "NaN or infinity near T = 0: h / T is large, exp(h / T) overflows and the smaller "
                                 "probabilities underflow to 0", "shift by the max before exp and count 0 log 0 as 0 "
                                 "(your log_softmax does both)")),
    _entropy_case([[0.5, -1.0, 2.0], [3.0, 3.0, -3.0], [0.0, 1.0, 0.0], [-2.0, 0.5, 1.5]], np.inf,
                  "at T = inf (pi uniform, H = log 3, for 4 states)",
                  nonfinite=Hint("the entropy is not finite at an infinite temperature: there every scaled preference "
                                 "is zero and the softmax is uniform",
                                 "NaN or infinity at T = inf: h / T is 0 for every finite h, so H = log A",
                                 "divide h by T (do not multiply by 1 / T after something infinite)")),
]
