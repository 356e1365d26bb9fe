"""One way to write a check: compare the answer with the reference, then name the slip it equals.

A hidden case computes, on inputs the student cannot see, the reference's output
and the outputs of the usual slips (the same computation with one thing wrong,
each paired with its one-line hint in the student's words), and returns

    diagnose(got, want, slips, "delta with a fall at t = 2")

which is ``None`` when ``got`` is right and otherwise one line, found in this order:

1. the form: ``None``, not numbers, the wrong shape, NaN or infinity (``compare``'s
   words, or the case's own ``nonfinite`` hint, which may scan slips of its own);
2. the slips: the hint of the first slip whose output the answer equals (a slip
   whose output equals the reference's on these inputs cannot be told from the
   right answer and is passed over);
3. the difference: ``compare``'s "at index i got x, expected y", or the case's
   own ``otherwise`` hint.

``diagnose_behaviour`` does steps 2 and 3 for what is compared with ``==`` rather
than as numbers (when a callback stopped training). Where a slip must also explain
the answer on other inputs before it is named, the case leaves it out of ``slips``,
which may be a generator: it is run only once the answer is found wrong.
``helpers/checks/GUIDE.md`` shows a case written with it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from helpers.checks import Hint, as_array, compare

__all__ = ["diagnose", "diagnose_behaviour", "first_slip"]

T = TypeVar("T")
Slips = Iterable[tuple[str | Hint, object]]
"""(hint: a ``Hint`` in three steps or one line; the output of the slip on the case's inputs: a tensor, an array, a
list or a number)."""
Match = Callable[[np.ndarray, np.ndarray], bool]
"""``match(answer, slip_output)``: does the answer equal this slip's output (both float64 arrays)?"""


def first_slip(
    got: T, want: T, slips: Iterable[tuple[str | Hint, T]], same: Callable[[T, T], bool]
) -> str | Hint | None:
    """The hint of the first slip whose output is ``same`` as ``got`` and not as ``want``, else None."""
    for hint, output in slips:
        if not same(want, output) and same(got, output):
            return hint
    return None


def diagnose(
    got: object,
    want: npt.ArrayLike,
    slips: Slips,
    what: str,
    *,
    atol: float = 1e-6,
    rtol: float = 1e-5,
    match: Match | None = None,
    nonfinite: str | Hint | Callable[[np.ndarray], str | Hint | None] | None = None,
    otherwise: Callable[[np.ndarray], str | Hint | None] | None = None,
) -> str | Hint | None:
    """None if ``got`` equals ``want`` (to ``atol``, ``rtol``); else the one-line hint that says why not.

    ``what`` names the answer in ``compare``'s hints ("delta with a fall at t = 2 has shape ...").
    ``match`` replaces "same shape and ``allclose`` to ``atol``, ``rtol``" as the test of a slip
    (to compare only where the reference is finite, say). ``nonfinite`` is the hint for an answer of
    the right shape with NaN or infinity in it, or a function of the answer returning it (None: say
    "contains NaN or infinity"); ``otherwise`` is a function of the answer that returns the hint when
    no slip matches (None: ``compare``'s generic difference).
    """
    if got is None:
        return f"{what} is None: did you forget to return it?"
    ref = np.asarray(want, dtype=np.float64)
    hint = compare(got, ref, what, atol=atol, rtol=rtol)
    if hint is None:
        return None
    arr = as_array(got)
    if arr is None or arr.shape != ref.shape:
        return hint
    if not np.all(np.isfinite(arr)):
        said = nonfinite(arr) if callable(nonfinite) else nonfinite
        return said or hint

    def close(a: np.ndarray, b: np.ndarray) -> bool:
        return a.shape == b.shape and bool(np.allclose(a, b, atol=atol, rtol=rtol))

    outputs = ((text, out) for text, value in slips if (out := as_array(value)) is not None)
    return first_slip(arr, ref, outputs, match or close) or (otherwise(arr) if otherwise else None) or hint


def diagnose_behaviour(
    got: T, want: T, slips: Iterable[tuple[str | Hint, T]], otherwise: str | Hint
) -> str | Hint | None:
    """None if ``got == want``; else the hint of the first slip that behaves as ``got`` does, else ``otherwise``.

    For answers judged by what they do (the calls at which a callback stopped training), compared with ``==``.
    """
    if got == want:
        return None
    return first_slip(got, want, slips, lambda a, b: bool(a == b)) or otherwise
