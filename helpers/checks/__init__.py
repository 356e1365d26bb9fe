"""Exercise checks: hidden test cases, a one-line hint, and a visible fallback.

A check cell calls ``exercise(name, student_fn, reference, cases)``:

* every case calls the student's function on an input the student cannot
  see and returns ``None`` when the answer is right, or a one-line hint
  ("the first return should not be discounted...") when it is wrong;
* an exception raised inside the student's code becomes one line too
  (``NotImplementedError`` means "not done yet"), never a traceback;
* if all cases pass, the student's function is returned and used from then
  on; otherwise the reference is returned, and the notebook says so;
* under ``PG_STRICT=1`` (the solved notebooks under test) a failing check
  raises ``ExerciseFailed`` instead, so a broken solution fails the run.

Each notebook's cases live in their own module (``helpers.checks.nb02`` ...).
"""

from __future__ import annotations

import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from helpers.config import strict

F = TypeVar("F", bound=Callable[..., Any])
Case = Callable[[Callable[..., Any]], str | None]


class ExerciseFailed(AssertionError):
    """A check failed while ``PG_STRICT`` is set."""


@dataclass
class Verdict:
    name: str
    passed: bool
    message: str


def _exception_line(exc: BaseException) -> str:
    """One line naming the exception and where in the student's code it came from."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = ""
    for fr in reversed(frames):
        if "helpers" not in fr.filename.replace("\\", "/").split("/"):
            where = f" (line {fr.lineno}: {fr.line.strip()})" if fr.line else f" (line {fr.lineno})"
            break
    return f"your function raised {type(exc).__name__}: {exc}{where}"


def evaluate(name: str, fn: Callable[..., Any], cases: Sequence[Case]) -> Verdict:
    """Run the hidden cases; stop at the first wrong one."""
    for case in cases:
        try:
            hint = case(fn)
        except NotImplementedError:
            return Verdict(name, False, "not done yet (it still raises NotImplementedError)")
        except Exception as exc:  # noqa: BLE001 - the student's error becomes a hint
            return Verdict(name, False, _exception_line(exc))
        if hint:
            return Verdict(name, False, hint)
    return Verdict(name, True, f"all {len(cases)} hidden cases pass")


def exercise(name: str, student_fn: F, reference: F, cases: Sequence[Case]) -> F:
    """Check ``student_fn``; return it if right, else print why and return ``reference``."""
    verdict = evaluate(name, student_fn, cases)
    if verdict.passed:
        print(f"[ok] {name}: {verdict.message}.")
        return student_fn
    if strict():
        raise ExerciseFailed(f"{name}: {verdict.message}")
    print(f"[not yet] {name}: {verdict.message}.")
    print(f"          The rest of the notebook uses the reference {name} for now.")
    return reference


# ----------------------------------------------------------------- case tools
def as_array(x: object) -> np.ndarray | None:
    """``x`` (a tensor, array, list or number) as a float64 array, or None if it is not numbers."""
    try:
        if hasattr(x, "detach"):
            x = x.detach().cpu().numpy()  # type: ignore[union-attr]
        return np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        return None


def compare(
    got: Any, want: np.ndarray, what: str, atol: float = 1e-6, rtol: float = 1e-5
) -> str | None:
    """A hint if ``got`` differs from ``want`` in type, shape, finiteness or value."""
    arr = as_array(got)
    if arr is None:
        return f"{what} should be an array of numbers, got {type(got).__name__}"
    want = np.asarray(want, dtype=np.float64)
    if arr.shape != want.shape:
        return f"{what} has shape {arr.shape}, expected {want.shape}"
    if not np.all(np.isfinite(arr)):
        return f"{what} contains NaN or infinity"
    if not np.allclose(arr, want, atol=atol, rtol=rtol):
        i = int(np.argmax(np.abs(arr - want).reshape(-1))) if arr.ndim else 0
        return (
            f"{what} is wrong: at index {i} got {arr.reshape(-1)[i]:.6g}, expected "
            f"{want.reshape(-1)[i]:.6g}"
        )
    return None
