"""Exercise checks: hidden test cases, a one-line hint, and a visible fallback.

A check cell calls ``exercise(name, student_fn)``; ``EXERCISES`` maps the
name to the reference and the hidden cases, which stay inside helpers (the
student's namespace never holds them):

* every case calls the student's function on an input the student cannot
  see and returns ``None`` when the answer is right, or a one-line hint
  ("the first return should not be discounted...") when it is wrong;
* an exception raised inside the student's code becomes one line too
  (``NotImplementedError`` means "not attempted"), never a traceback;
* a hint teaches in three steps (``Hint``): the first failed run of a check
  names the symptom and the idea to revisit, without code or formula; running
  the same failing check again in the same kernel adds where the mistake is;
  a third run gives the fix. Under ``nbgrader autograde`` (and in the
  feedback it writes) every step is shown at once;
* if all cases pass, the student's function is returned and used from then
  on; otherwise the reference is returned, and the notebook says so on
  standard error (where nbgrader's autograder reads a failed test: no
  points, the hint in the feedback). ``whose(fn)`` tells later cells which
  of the two they are running, so that they say "reference", not "yours";
* under ``PG_STRICT=1`` (the solved notebooks under test) a failing check
  raises ``ExerciseFailed`` instead, so a broken solution fails the run.

Each notebook's cases live in their own module (``helpers.checks.nb02`` ...).
"""

from __future__ import annotations

import importlib
import os
import sys
import traceback
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from helpers.config import strict

F = TypeVar("F", bound=Callable[..., Any])


@dataclass(frozen=True)
class Hint:
    """A hint in three steps, shown one more at each failed run of the same check.

    ``symptom``: what the answer does wrong and the idea of the notebook to revisit, in words (no code, no
    formula); ``where``: which part of the answer holds the mistake; ``fix``: what to write instead.
    """

    symptom: str
    where: str
    fix: str

    def __post_init__(self) -> None:
        for field in ("symptom", "where", "fix"):
            if not getattr(self, field).strip():
                raise ValueError(f"a Hint needs all three steps; {field} is empty")

    @property
    def levels(self) -> tuple[str, str, str]:
        return (self.symptom, self.where, self.fix)

    def __str__(self) -> str:
        return "; ".join(self.levels)


Case = Callable[[Callable[..., Any]], "str | Hint | None"]
"""A hidden case: None when the answer is right, else a hint (a ``Hint`` in three steps, or one line)."""


class ExerciseFailed(AssertionError):
    """A check failed while ``PG_STRICT`` is set."""


@dataclass
class Verdict:
    name: str
    passed: bool
    message: str
    """The whole hint, every step of it, on one line (what a test or the autograder reads)."""
    levels: tuple[str, ...] = ()
    """The hint's steps (``Hint.levels``), or the one line alone for a hint that has no steps."""

    def __post_init__(self) -> None:
        if not self.levels:
            self.levels = (self.message,)


def _exception_line(exc: BaseException) -> str:
    """One line naming the exception and where in the student's code it came from."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = ""
    for fr in reversed(frames):
        if _is_students(fr.filename):
            where = f" (line {fr.lineno}: {fr.line.strip()})" if fr.line else f" (line {fr.lineno})"
            break
    return f"your function raised {type(exc).__name__}: {exc}{where}"


def _is_students(filename: str) -> bool:
    """A frame of the student's code: not helpers/, not an installed library (torch, numpy), not Python's own."""
    parts = filename.replace("\\", "/").split("/")
    return "helpers" not in parts and "site-packages" not in parts and not filename.startswith(sys.prefix + "/lib")


def evaluate(name: str, fn: Callable[..., Any], cases: Sequence[Case]) -> Verdict:
    """Run the hidden cases; stop at the first wrong one."""
    for case in cases:
        try:
            hint = case(fn)
        except NotImplementedError:
            return Verdict(name, False, "not attempted yet (it still raises NotImplementedError)")
        except Exception as exc:  # noqa: BLE001 - the student's error becomes a hint
            return Verdict(name, False, _exception_line(exc))
        if isinstance(hint, Hint):
            return Verdict(name, False, str(hint), hint.levels)
        if hint:
            return Verdict(name, False, hint)
    return Verdict(name, True, f"all {len(cases)} hidden cases pass")


EXERCISES: dict[str, tuple[str, str, str]] = {
    "euler_step": ("nb00", "reference_euler_step", "EULER_STEP_CASES"),
    "gaussian_log_prob": ("nb01", "reference_log_prob", "LOG_PROB_CASES"),
    "gaussian_score_mu": ("nb01", "reference_score_mu", "SCORE_CASES"),
    "optimal_baseline": ("nb01", "reference_optimal_baseline", "BASELINE_CASES"),
    "discounted_returns": ("nb02", "reference_discounted_returns", "DISCOUNTED_RETURNS_CASES"),
    "normalise_returns": ("nb02", "reference_normalise_returns", "NORMALISE_RETURNS_CASES"),
    "reinforce_loss": ("nb02", "reference_reinforce_loss", "REINFORCE_LOSS_CASES"),
    "reinforce": ("nb02", "reference_reinforce", "REINFORCE_CASES"),
    "squashed_log_prob": ("nb03", "reference_squashed_log_prob", "SQUASH_CASES"),
    "penalised_reward": ("nb03", "reference_penalised_reward", "PENALTY_CASES"),
    "log_softmax": ("nb04", "reference_log_softmax", "LOG_SOFTMAX_CASES"),
    "categorical_log_prob": ("nb04", "reference_categorical_log_prob", "CATEGORICAL_CASES"),
    "softmax_entropy": ("nb04", "reference_softmax_entropy", "ENTROPY_CASES"),
    "td_advantage": ("nb05", "reference_td_advantage", "TD_ADVANTAGE_CASES"),
    "StopAtMeanReturn": ("nb05", "ReferenceStopAtMeanReturn", "CALLBACK_CASES"),
}
"""Each exercise's name: the module of ``helpers.checks`` that holds its reference and its hidden cases."""


def lookup(name: str) -> tuple[Any, Sequence[Case]]:
    """The reference and the hidden cases of exercise ``name``."""
    if name not in EXERCISES:
        raise KeyError(f"no exercise named {name!r}; the exercises are {', '.join(EXERCISES)}")
    module, reference, cases = EXERCISES[name]
    mod = importlib.import_module(f"helpers.checks.{module}")
    return getattr(mod, reference), getattr(mod, cases)


_FAILED_RUNS: dict[tuple[str, str], int] = {}
"""How often each (exercise, first step of its hint) has failed in this kernel: how many steps to show."""

LEVEL_NAMES = ("", "where: ", "fix: ")


def grading() -> bool:
    """True while nbgrader autogrades or validates (it sets ``NBGRADER_EXECUTION``): show every step of a hint."""
    return bool(os.environ.get("NBGRADER_EXECUTION"))


def hint_lines(name: str, verdict: Verdict) -> list[str]:
    """The lines a failed check prints: one more step of the hint at each failed run (all of them when grading)."""
    key = (name, verdict.levels[0])
    runs = _FAILED_RUNS[key] = _FAILED_RUNS.get(key, 0) + 1
    shown = len(verdict.levels) if grading() else min(runs, len(verdict.levels))
    lines = [f"[not yet] {name}: {verdict.levels[0]}."]
    lines += [f"          {LEVEL_NAMES[i]}{verdict.levels[i]}." for i in range(1, shown)]
    if shown < len(verdict.levels):
        lines.append("          (run this cell again, unchanged, for the next step of the hint)")
    return lines


_ANSWERS: dict[str, Any] = {}
"""The last answer each exercise's check was given in this kernel: what it checks again when the check cell runs a
second time after a failure (the name then holds the reference the first run handed back)."""


def exercise(name: str, student_fn: F) -> F:
    """Check ``student_fn`` against exercise ``name``; return it if right, else say why and return the reference.

    Run again with the reference it handed back (the check cell run a second time, unchanged, after a failure), it
    checks the student's last answer again and shows the next step of its hint.
    """
    reference, cases = lookup(name)
    if student_fn is reference and name in _ANSWERS:
        student_fn = _ANSWERS[name]
    else:
        _ANSWERS[name] = student_fn
    # The verdict alone speaks: a warning the student's code prints on the hidden inputs would land on stderr,
    # where nbgrader reads a failed test (no points for a right answer).
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        verdict = evaluate(name, student_fn, cases)
    if verdict.passed:
        print(f"[ok] {name}: {verdict.message}.")
        return student_fn
    if strict():
        raise ExerciseFailed(f"{name}: {verdict.message}")
    for line in hint_lines(name, verdict):
        print(line, file=sys.stderr)
    print(f"          The rest of the notebook uses the reference {name} for now.", file=sys.stderr)
    return reference


def whose(fn: Any) -> str:
    """``"reference"`` if ``fn`` is the reference a failed check handed back, else ``"yours"``."""
    for name in EXERCISES:
        if fn is lookup(name)[0]:
            return "reference"
    return "yours"


# ----------------------------------------------------------------- case tools
def as_array(x: object) -> np.ndarray | None:
    """``x`` (a tensor, array, list or number) as a float64 array, or None if it is not numbers."""
    try:
        detach = getattr(x, "detach", None)  # a tensor, without importing torch here
        if detach is not None:
            x = detach().cpu().numpy()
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
