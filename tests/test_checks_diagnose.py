"""helpers.checks.diagnose: the order in which a check explains a wrong answer, and the slips it passes over."""

from __future__ import annotations

import numpy as np
import torch

from helpers.checks.diagnose import diagnose, diagnose_behaviour, first_slip

WANT = np.array([1.0, 2.0, 3.0])
SLIPS = [("you forgot the 2", WANT / 2), ("the sign is flipped", -WANT), ("the order is reversed", WANT[::-1])]


def test_a_right_answer_passes_in_any_numeric_form():
    for got in (WANT, WANT.tolist(), torch.tensor(WANT), WANT.astype(np.float32)):
        assert diagnose(got, WANT, SLIPS, "G") is None


def test_the_form_comes_first():
    assert diagnose(None, WANT, SLIPS, "G") == "G is None: did you forget to return it?"
    assert "array of numbers" in diagnose("abc", WANT, SLIPS, "G")
    assert "shape (2,)" in diagnose(WANT[:2], WANT, SLIPS, "G")  # even if a slip had that shape
    assert diagnose(np.array([1.0, np.nan, 3.0]), WANT, SLIPS, "G", nonfinite="0 log 0 is 0") == "0 log 0 is 0"
    assert "NaN" in diagnose(np.array([1.0, np.nan, 3.0]), WANT, SLIPS, "G")


def test_then_the_first_slip_the_answer_equals():
    assert diagnose(-WANT, WANT, SLIPS, "G") == "the sign is flipped"
    assert diagnose(WANT[::-1].copy(), WANT, SLIPS, "G") == "the order is reversed"


def test_a_slip_that_equals_the_reference_here_is_passed_over():
    """On symmetric inputs 'reversed' equals the right answer: it cannot explain a wrong one."""
    sym = np.array([1.0, 2.0, 1.0])
    slips = [("the order is reversed", sym[::-1]), ("the sign is flipped", -sym)]
    assert diagnose(-sym, sym, slips, "G") == "the sign is flipped"
    assert first_slip(sym * 5, sym, [("reversed", sym[::-1])], lambda a, b: np.allclose(a, b)) is None


def test_else_the_difference_or_the_cases_own_words():
    assert "at index 0 got 7, expected 1" in diagnose(WANT + 6, WANT, SLIPS, "G")
    assert diagnose(WANT + 6, WANT, SLIPS, "G", otherwise=lambda a: "off by a constant") == "off by a constant"


def test_slips_are_computed_only_for_a_wrong_answer():
    calls = []

    def lazy():
        calls.append(1)
        yield ("the sign is flipped", -WANT)

    assert diagnose(WANT, WANT, lazy(), "G") is None and not calls
    assert diagnose(-WANT, WANT, lazy(), "G") == "the sign is flipped" and calls


def test_behaviour_is_compared_with_equality():
    slips = [("you stop one episode late", 11), ("you stop before the window is full", 3)]
    assert diagnose_behaviour(10, 10, slips, "stops at the wrong time") is None
    assert diagnose_behaviour(11, 10, slips, "stops at the wrong time") == "you stop one episode late"
    assert diagnose_behaviour(7, 10, slips, "stops at the wrong time") == "stops at the wrong time"
