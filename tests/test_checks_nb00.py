"""The check of notebook 00's exercise (one explicit-Euler step) accepts right answers, rejects slips."""

from __future__ import annotations

import math

import numpy as np
import pytest

from helpers.checks import ExerciseFailed, evaluate, exercise
from helpers.checks.nb00 import EULER_STEP_CASES, reference_euler_step


def hand_step(
    state,
    force,
    *,
    bound=1.0,
    length=0.5,
    sign=1.0,
    semi_implicit=False,
    spin_term=True,
    in_place=False,
    gravity=9.8,
    dtype=np.float64,
):
    """The course's step written out by hand, with switches for the usual slips."""
    g, mc, mp, tau = gravity, 1.0, 0.1, 0.02
    f = sign * (float(force) if bound is None else min(max(float(force), -bound), bound))
    x, xd, th, thd = (dtype(v) for v in state)
    spin = mp * length * thd**2 * math.sin(th) if spin_term else 0.0
    temp = (f + spin) / (mc + mp)
    thacc = (g * math.sin(th) - math.cos(th) * temp) / (length * (4 / 3 - mp * math.cos(th) ** 2 / (mc + mp)))
    xacc = temp - mp * length * thacc * math.cos(th) / (mc + mp)
    xd_new, thd_new = xd + tau * xacc, thd + tau * thacc
    if semi_implicit:
        nxt = [x + tau * xd_new, xd_new, th + tau * thd_new, thd_new]
    else:
        nxt = [x + tau * xd, xd_new, th + tau * thd, thd_new]
    if in_place:
        state[:] = nxt
        return state
    return np.array(nxt, dtype=dtype)


def hint_for(fn) -> str:
    verdict = evaluate("euler_step", fn, EULER_STEP_CASES)
    assert not verdict.passed, "the check accepted a wrong answer"
    return verdict.message


def test_reference_passes():
    assert evaluate("euler_step", reference_euler_step, EULER_STEP_CASES).passed


def test_hand_written_answer_passes():
    assert evaluate("euler_step", hand_step, EULER_STEP_CASES).passed


def test_float32_answer_passes():
    assert evaluate("euler_step", lambda s, f: hand_step(s, f, dtype=np.float32), EULER_STEP_CASES).passed


def test_answer_returning_a_list_passes():
    assert evaluate("euler_step", lambda s, f: list(hand_step(s, f)), EULER_STEP_CASES).passed


@pytest.mark.parametrize(
    "wrong, expected",
    [
        (lambda s, f: hand_step(s, f, semi_implicit=True), "semi-implicit Euler"),
        (lambda s, f: hand_step(s, f, bound=None), "not clipped"),
        (lambda s, f: hand_step(s, f, bound=10.0), "clipped to +-10 N"),
        (lambda s, f: hand_step(s, f, sign=-1.0), "wrong sign"),
        (lambda s, f: hand_step(s, f, length=1.0), "HALF the pole's length"),
        (lambda s, f: hand_step(s, f, spin_term=False), "theta_dot^2 sin(theta) term"),
        (lambda s, f: hand_step(s, f, in_place=True), "changed the state it was given"),
        (lambda s, f: hand_step(s, f)[:3], "shape (3,)"),
        (lambda s, f: hand_step(s, f)[None, :], "shape (1, 4)"),
        (lambda s, f: None, "returned None"),
        (lambda s, f: "next", "array of 4 numbers"),
        (lambda s, f: hand_step(s, f) * np.nan, "NaN"),
        (lambda s, f: np.zeros(4), "x' and theta' are wrong"),
    ],
    ids=[
        "semi-implicit",
        "no-clip",
        "clip-at-10",
        "sign",
        "full-length",
        "no-spin-term",
        "in-place",
        "three-numbers",
        "batch-shape",
        "none",
        "string",
        "nan",
        "zeros",
    ],
)
def test_wrong_answers_get_the_right_hint(wrong, expected):
    assert expected in hint_for(wrong)


@pytest.mark.parametrize("gravity", [0.0, -9.8, 9.81])
def test_wrong_gravity_gets_the_acceleration_hint_with_the_numbers(gravity):
    msg = hint_for(lambda s, f: hand_step(s, f, gravity=gravity))
    assert "theta_dot" in msg and "accelerations" in msg and "expected [" in msg


def test_unfinished_exercise_says_not_done_yet():
    def todo(s, f):
        raise NotImplementedError()

    assert "not attempted yet" in hint_for(todo)


def test_student_error_becomes_one_line():
    def broken(s, f):
        return s[7]

    msg = hint_for(broken)
    assert "IndexError" in msg and "\n" not in msg


def test_exercise_falls_back_visibly_and_strict_raises(monkeypatch, capsys):
    monkeypatch.delenv("PG_STRICT", raising=False)
    wrong = lambda s, f: hand_step(s, f, bound=None)  # noqa: E731
    assert exercise("euler_step", wrong) is reference_euler_step
    assert "reference euler_step" in capsys.readouterr().err
    monkeypatch.setenv("PG_STRICT", "1")
    with pytest.raises(ExerciseFailed, match="not clipped"):
        exercise("euler_step", wrong)
    assert exercise("euler_step", hand_step) is hand_step


def test_reference_is_the_env_step():
    np.testing.assert_allclose(
        reference_euler_step(np.zeros(4), 1.0), [0.0, 0.02 * 0.975609756097561, 0.0, -0.02 * 1.4634146341463417]
    )
    np.testing.assert_array_equal(reference_euler_step(np.zeros(4), 5.0), reference_euler_step(np.zeros(4), 1.0))
