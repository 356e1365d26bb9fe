"""The exercise machinery of helpers.checks: the one line an error becomes, and a hint shown one step per run."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from hint_levels import code_in, three_levels

import helpers.checks as checks
from helpers.checks import evaluate, exercise, lookup
from helpers.checks.nb00 import _slipped_step


def test_an_error_inside_a_library_names_the_students_line_not_the_librarys():
    """np.log on strings raises inside numpy: the hint points at the student's own line, not numpy's."""

    def uses_numpy_badly(state, force):
        return np.log(np.array(["a"] * 4))  # the student's line

    msg = evaluate("euler_step", uses_numpy_badly, lookup("euler_step")[1]).message
    assert msg.startswith("your function raised") and "the student's line" in msg, msg
    assert "site-packages" not in msg and "numpy" not in msg.split("(line")[-1], msg


def test_a_right_answer_that_warns_passes_with_nothing_on_stderr():
    """nbgrader scores a test cell that wrote to stderr as failed: a warning must not cost a right answer its point.

    Run in a fresh interpreter, where warnings go to stderr as they do in a kernel (pytest would catch them).
    """
    code = (
        "import warnings, numpy as np\n"
        "from helpers.checks import exercise, lookup\n"
        "reference = lookup('euler_step')[0]\n"
        "def noisy(state, force):\n"
        "    warnings.warn('a warning from the student code', UserWarning, stacklevel=1)\n"
        "    np.log(np.zeros(1))  # numpy's divide-by-zero RuntimeWarning\n"
        "    return reference(state, force)\n"
        "assert exercise('euler_step', noisy) is noisy\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PG_STRICT"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "" and "[ok] euler_step" in proc.stdout, proc.stderr


# ------------------------------------------------------------------ hints in three steps
def _not_clipped(state, force):
    """euler_step with the force applied as requested (not clipped): its hint is a Hint in three steps."""
    return _slipped_step(np.asarray(state, dtype=np.float64), force, clip="none")


@pytest.fixture
def fresh_kernel(monkeypatch):
    """One kernel's count of failed runs, starting from none, with no nbgrader and no strict mode."""
    monkeypatch.setattr(checks, "_FAILED_RUNS", {})
    monkeypatch.setattr(checks, "_ANSWERS", {})
    monkeypatch.delenv("NBGRADER_EXECUTION", raising=False)
    monkeypatch.delenv("PG_STRICT", raising=False)
    return monkeypatch


def _run_check(capsys) -> str:
    assert exercise("euler_step", _not_clipped) is lookup("euler_step")[0]
    out = capsys.readouterr()
    assert out.out == ""
    return out.err


def test_each_failed_run_of_the_same_check_shows_one_more_step(fresh_kernel, capsys):
    symptom, where, fix = evaluate("euler_step", _not_clipped, lookup("euler_step")[1]).levels
    shown = [_run_check(capsys) for _ in range(4)]
    assert symptom in shown[0] and where not in shown[0] and fix not in shown[0]
    assert "run this cell again" in shown[0]
    assert symptom in shown[1] and where in shown[1] and fix not in shown[1]
    assert symptom in shown[2] and where in shown[2] and fix in shown[2] and "run this cell again" not in shown[2]
    assert shown[3] == shown[2]  # three steps, no fourth


def test_under_nbgrader_every_step_shows_at_once(fresh_kernel, capsys):
    fresh_kernel.setenv("NBGRADER_EXECUTION", "autograde")
    symptom, where, fix = evaluate("euler_step", _not_clipped, lookup("euler_step")[1]).levels
    shown = _run_check(capsys)
    assert symptom in shown and where in shown and fix in shown and "run this cell again" not in shown


def test_another_mistake_starts_again_at_the_symptom(fresh_kernel, capsys):
    _run_check(capsys)
    _run_check(capsys)
    assert exercise("euler_step", lambda s, f: None) is lookup("euler_step")[0]
    err = capsys.readouterr().err
    assert "returned nothing" in err and "where:" not in err


def test_the_check_cell_run_again_unchanged_checks_the_students_answer_again(fresh_kernel, capsys):
    """A check cell reads ``euler_step = exercise("euler_step", euler_step)``: after a failure the name holds the
    reference, so running the cell again hands the reference in. It must check the student's answer again (and
    show the next step), never pass the reference."""
    reference = lookup("euler_step")[0]
    _, where, fix = evaluate("euler_step", _not_clipped, lookup("euler_step")[1]).levels
    euler_step = exercise("euler_step", _not_clipped)
    first = capsys.readouterr()
    for _ in range(2):  # the cell run twice more, unchanged
        euler_step = exercise("euler_step", euler_step)
    again = capsys.readouterr()
    assert euler_step is reference and "[ok]" not in first.out + again.out
    assert where in again.err and fix in again.err
    fixed = exercise("euler_step", _right_step)  # the student's fix, then the cell run again: it passes
    assert "[ok] euler_step" in capsys.readouterr().out and fixed is _right_step


def _right_step(state, force):
    return _slipped_step(np.asarray(state, dtype=np.float64), force)


@pytest.mark.parametrize("text, kind", [
    ("clip it first, f = min(max(force, -1), 1)", "assignment"),
    ("use `np.clip`", "backtick"),
    ("use np.clip on the force", "library call"),
    ("torch.log of sigma", "library call"),
    ("look at state[2]", "indexing"),
    ("it is theta**2", "power"),
    ("it is theta^2", "power"),
    ("the term log(sigma) is missing", "function call"),
    ("the distance a - mu is not squared", "operator"),
    ("divide by 2 * sigma", "operator"),
    ("x_acc is wrong", "identifier"),
    ("M_POLE goes there", "identifier"),
])
def test_code_in_flags_code_and_formulas(text, kind):
    """The predicate of the hint tests can fail: each kind of code in a symptom is found."""
    assert any(kind in found for found in code_in(text)), code_in(text)


@pytest.mark.parametrize("text", [
    "the force acts as requested, even beyond the course's bound of 1 N either way: revisit the clip",
    "a position moved with the velocity after the step (semi-implicit Euler)",
    "euler_step returned nothing: a function hands back only what it returns",
])
def test_code_in_passes_plain_words_and_the_exercises_own_name(text):
    assert code_in(text, allowed={"euler_step"}) == []
    assert three_levels(checks.Verdict("x", False, "a; b; c", ("a", "b", "c")))
    assert not three_levels(checks.Verdict("x", False, "one line"))
