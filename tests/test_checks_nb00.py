"""The check of notebook 00's exercise (one explicit-Euler step) accepts right answers, rejects slips."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from hint_levels import code_in, fix_in_where, three_levels

from helpers.checks import ExerciseFailed, evaluate, exercise
from helpers.checks.nb00 import EULER_STEP_CASES, SLIPS, _slipped_step, reference_euler_step


def hand_step(
    state,
    force,
    *,
    clip=lambda f: min(max(f, -1.0), 1.0),
    length=0.5,
    semi_implicit=False,
    semi_x_only=False,
    spin_term=True,
    in_place=False,
    gravity=9.8,
    dtype=np.float64,
    mc_temp=None,
    mp_spin=None,
    mp_denom=None,
    no_cos2=False,
    denom_no_total=False,
    brackets=False,
    x_acc_first=False,
    mt_x=None,
    mp_x=None,
    x_plus=False,
    trig=math.sin,
    cosine=math.cos,
    moved=False,
    tau=0.02,
):
    """The course's step written out by hand, with switches for the usual slips."""
    g, mc, mp = gravity, 1.0, 0.1
    mt = mc + mp
    f = clip(float(force))
    x, xd, th, thd = (dtype(v) for v in state)
    th_a = th + tau * thd if moved else th
    sin, cos = trig(th_a), cosine(th_a)
    spin = (mp if mp_spin is None else mp_spin) * length * thd**2 * sin if spin_term else 0.0
    temp = (f + spin) / (mt if mc_temp is None else mc_temp)
    m_d = mp if mp_denom is None else mp_denom
    if brackets:
        denom = length * 4 / 3 - m_d * cos**2 / mt
    else:
        denom = length * (4 / 3 - m_d * (1.0 if no_cos2 else cos**2) / (1.0 if denom_no_total else mt))
    thacc = (g * sin - cos * temp) / denom
    if x_acc_first:
        xacc = temp
    else:
        sign = 1.0 if x_plus else -1.0
        xacc = temp + sign * (mp if mp_x is None else mp_x) * length * thacc * cos / (mt if mt_x is None else mt_x)
    xd_new, thd_new = xd + tau * xacc, thd + tau * thacc
    if semi_implicit:
        nxt = [x + tau * xd_new, xd_new, th + tau * thd_new, thd_new]
    elif semi_x_only:
        nxt = [x + tau * xd_new, xd_new, th + tau * thd, thd_new]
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


def solution_style(state, force):
    """Unpack, clip with np.clip, build the derivative and take one step: a different but right way."""
    x, x_dot, theta, theta_dot = state
    f = float(np.clip(force, -1.0, 1.0))
    s, c = np.sin(theta), np.cos(theta)
    temp = (f + 0.05 * theta_dot**2 * s) / 1.1
    theta_acc = (9.8 * s - c * temp) / (0.5 * (4 / 3 - 0.1 * c**2 / 1.1))
    x_acc = temp - 0.05 * theta_acc * c / 1.1
    return np.asarray(state, dtype=np.float64) + 0.02 * np.array([x_dot, x_acc, theta_dot, theta_acc])


def returns_a_tuple(state, force):
    s = state.copy()  # fails on the tuple it returned the step before
    return tuple(hand_step(s, force))


RIGHT = {
    "reference": reference_euler_step,
    "hand-written": hand_step,
    "state + tau * derivative": solution_style,
    "float32": lambda s, f: hand_step(s, f, dtype=np.float32),
    "a list": lambda s, f: list(hand_step(s, f)),
    "a torch tensor": lambda s, f: torch.as_tensor(hand_step(s, f)),
}


@pytest.mark.parametrize("name", list(RIGHT))
def test_right_answers_pass(name):
    verdict = evaluate("euler_step", RIGHT[name], EULER_STEP_CASES)
    assert verdict.passed, verdict.message


WRONG = {
    # the force
    "not clipped": (lambda s, f: hand_step(s, f, clip=lambda v: v), "not clipped"),
    "clipped at 10 N": (lambda s, f: hand_step(s, f, clip=lambda v: min(max(v, -10.0), 10.0)), "clipped to +-10 N"),
    "clipped from above only": (lambda s, f: hand_step(s, f, clip=lambda v: min(v, 1.0)), "only from above"),
    "clipped from below only": (lambda s, f: hand_step(s, f, clip=lambda v: max(v, -1.0)), "only from below"),
    "clipped to [0, 1]": (lambda s, f: hand_step(s, f, clip=lambda v: min(max(v, 0.0), 1.0)), "[0, 1] N"),
    "abs of the force": (lambda s, f: hand_step(s, f, clip=lambda v: min(abs(v), 1.0)), "lost its sign"),
    "bang-bang sign": (lambda s, f: hand_step(s, f, clip=lambda v: float(np.sign(v))), "force's sign"),
    "force sign flipped": (lambda s, f: hand_step(s, f, clip=lambda v: -min(max(v, -1.0), 1.0)), "wrong sign: a "
                           "positive F"),
    # gravity
    "gravity sign": (lambda s, f: hand_step(s, f, gravity=-9.8), "gravity has the wrong sign"),
    "gravity missing": (lambda s, f: hand_step(s, f, gravity=0.0), "gravity is missing"),
    "g = 9.81": (lambda s, f: hand_step(s, f, gravity=9.81), "g = 9.81"),
    "g = 10": (lambda s, f: hand_step(s, f, gravity=10.0), "g = 10"),
    # masses and lengths
    "full length": (lambda s, f: hand_step(s, f, length=1.0), "HALF the pole's length"),
    "no spin term": (lambda s, f: hand_step(s, f, spin_term=False), "theta_dot^2 sin(theta) term is missing"),
    "cart mass in the spin term": (lambda s, f: hand_step(s, f, mp_spin=1.0), "spin term uses the pole's mass"),
    "total mass in the spin term": (lambda s, f: hand_step(s, f, mp_spin=1.1), "not the total mass"),
    "temp over the cart mass": (lambda s, f: hand_step(s, f, mc_temp=1.0), "not by M_CART alone"),
    "temp over the pole mass": (lambda s, f: hand_step(s, f, mc_temp=0.1), "not by M_POLE alone"),
    "cart mass in the denominator": (lambda s, f: hand_step(s, f, mp_denom=1.0), "pole's mass goes in theta_acc's "
                                     "denominator"),
    "no cos^2 in the denominator": (lambda s, f: hand_step(s, f, no_cos2=True), "cos^2(theta) is missing"),
    "denominator not over the total mass": (lambda s, f: hand_step(s, f, denom_no_total=True), "M_POLE "
                                            "cos^2(theta) is not divided by the total mass"),
    "denominator brackets": (lambda s, f: hand_step(s, f, brackets=True), "brackets"),
    "x_acc over the cart mass": (lambda s, f: hand_step(s, f, mt_x=1.0), "not by M_CART"),
    "cart mass in x_acc": (lambda s, f: hand_step(s, f, mp_x=1.0), "x_acc's second term has the pole's mass"),
    "x_acc sign": (lambda s, f: hand_step(s, f, x_plus=True), "sign of its second term"),
    # order and state
    "x_acc before theta_acc": (lambda s, f: hand_step(s, f, x_acc_first=True), "compute theta_acc first"),
    "accelerations from the moved pole": (lambda s, f: hand_step(s, f, moved=True), "the state you were given"),
    "degrees": (lambda s, f: hand_step(s, f, trig=lambda t: math.sin(math.radians(t)),
                                       cosine=lambda t: math.cos(math.radians(t))), "already in radians"),
    "to degrees": (lambda s, f: hand_step(s, f, trig=lambda t: math.sin(math.degrees(t)),
                                          cosine=lambda t: math.cos(math.degrees(t))), "do not convert theta"),
    "sin and cos swapped": (lambda s, f: hand_step(s, f, trig=math.cos, cosine=math.sin), "swapped"),
    # the integrator
    "semi-implicit": (lambda s, f: hand_step(s, f, semi_implicit=True), "semi-implicit Euler"),
    "semi-implicit in x only": (lambda s, f: hand_step(s, f, semi_x_only=True), "x moved with the NEW x_dot"),
    "tau = 0.01": (lambda s, f: hand_step(s, f, tau=0.01), "0.5 times as long"),
    "no tau": (lambda s, f: np.asarray(s) + (hand_step(s, f) - np.asarray(s)) / 0.02, "missing TAU"),
    "the derivative": (lambda s, f: (hand_step(s, f) - np.asarray(s)) / 0.02, "returned the derivative"),
    "state order": (lambda s, f: hand_step(s, f)[[0, 2, 1, 3]], "the order of the four numbers"),
    # the return value
    "in place": (lambda s, f: hand_step(s, f, in_place=True), "changes the state it was given"),
    "three numbers": (lambda s, f: hand_step(s, f)[:3], "shape (3,)"),
    "a batch of one": (lambda s, f: hand_step(s, f)[None, :], "shape (1, 4)"),
    "None": (lambda s, f: None, "gives back nothing"),
    "a string": (lambda s, f: "next", "gives back text"),
    "NaN": (lambda s, f: hand_step(s, f) * np.nan, "NaN"),
    "zeros": (lambda s, f: np.zeros(4), "x' and theta' are wrong"),
    "a tuple it cannot take back": (returns_a_tuple, "as the notebook's replay does"),
}


@pytest.mark.parametrize("name", list(WRONG))
def test_wrong_answers_get_their_own_hint(name):
    wrong, expected = WRONG[name]
    with np.errstate(all="ignore"):
        msg = hint_for(wrong)
    assert expected in msg, msg
    assert "check the accelerations" not in msg, msg


@pytest.mark.parametrize("name", list(WRONG))
def test_every_wrong_answer_gets_a_hint_in_three_steps_whose_first_holds_no_code(name):
    """Symptom in words first (no code, no formula), then where, then the fix."""
    with np.errstate(all="ignore"):
        verdict = evaluate("euler_step", WRONG[name][0], EULER_STEP_CASES)
    assert not verdict.passed and three_levels(verdict), verdict.levels
    assert code_in(verdict.levels[0], allowed={"euler_step"}) == [], verdict.levels[0]
    assert fix_in_where(verdict.levels[1]) == [], verdict.levels[1]


def test_every_slip_hint_is_distinct_and_reachable():
    """Each slip the check knows gives its own hint when a student makes exactly that slip."""
    hints = [str(hint) for _, hint in SLIPS]
    assert len(set(hints)) == len(hints)
    for slip, hint in SLIPS:
        verdict = evaluate("euler_step", lambda s, f, slip=slip: _slipped_step(s, f, **slip), EULER_STEP_CASES)
        assert not verdict.passed and verdict.levels[0] == hint.symptom, (slip, verdict.levels)
        assert code_in(hint.symptom, allowed={"euler_step"}) == [], hint.symptom


def test_two_slips_at_once_are_named_one_at_a_time():
    """Gravity is invisible with the pole upright, so the first case that fails names the mass slip."""
    assert "not by M_CART alone" in hint_for(lambda s, f: hand_step(s, f, gravity=-9.8, mc_temp=1.0))


def test_two_slips_in_one_case_get_the_generic_hint_with_numbers():
    msg = hint_for(lambda s, f: hand_step(s, f, length=1.0, mc_temp=1.0))
    assert "accelerations" in msg and "expected [" in msg


def test_slipped_step_without_slips_is_the_env_step():
    rng = np.random.default_rng(0)
    for _ in range(20):
        s = rng.uniform([-2, -2, -0.2, -2], [2, 2, 0.2, 2])
        f = float(rng.uniform(-3, 3))
        np.testing.assert_allclose(_slipped_step(s, f), reference_euler_step(s, f), rtol=1e-12, atol=1e-14)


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
    wrong = lambda s, f: hand_step(s, f, clip=lambda v: v)  # noqa: E731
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
