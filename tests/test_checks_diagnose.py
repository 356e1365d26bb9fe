"""helpers.checks.diagnose: the order in which a check explains a wrong answer, and the slips it passes over."""

from __future__ import annotations

import importlib
import warnings

import numpy as np
import pytest
import torch
from hint_levels import fix_in_where

from helpers.checks import EXERCISES, Hint, as_array, evaluate, lookup, nb00
from helpers.checks.diagnose import Form, diagnose, diagnose_behaviour, first_slip, form_hint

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


# ------------------------------------------------------------ forms
ARRAY = Form("g", "array", result="the returns, one per step", why="the next cell computes G.mean() on it",
             shape="one per step", unchanged=("rewards",), formula="G_t = r_t + gamma G_{t+1}")
LOSS = Form("loss", "tensor", result="the loss", why="backward() must reach the policy", grad="log_probs")
ROWS = Form("rows", "list", result="one return per episode", why="the next cell slices it", dtype="real")


def steps(hint):
    assert isinstance(hint, Hint), hint
    return hint.levels


@pytest.mark.parametrize("got, words", [
    (None, "gives back nothing"),
    ("1.5", "gives back text"),
    ([1.0, 2.0, 3.0], "gives back a Python list"),
    (torch.tensor(WANT), "gives back a torch tensor"),
    (2.0, "gives back one number"),
    (WANT[:, None], "shape (3, 1), expected (3,)"),
    (np.array([1, 2, 3]), "rounds its results to whole numbers"),
    (WANT.astype(str), "other than numbers"),
    (WANT[::-1].copy()[::-1], "reversed view"),
])
def test_a_form_names_what_the_answer_is_instead(got, words):
    hint = form_hint(ARRAY, got, (3,))
    assert words in str(hint), hint
    assert diagnose(got, WANT, SLIPS, "G", form=ARRAY) == hint  # diagnose reads the form first


def test_a_right_answer_has_the_form():
    for got in (WANT, WANT.astype(np.float32)):
        assert form_hint(ARRAY, got, (3,)) is None and diagnose(got, WANT, SLIPS, "G", form=ARRAY) is None


def test_an_input_changed_in_place_comes_before_everything():
    hint = form_hint(ARRAY, None, (3,), changed=("rewards",))
    assert "changes the rewards it was given" in steps(hint)[0]
    assert "changes the rewards" in str(diagnose(WANT, WANT, SLIPS, "G", form=ARRAY, changed=("rewards",)))


def test_a_tensor_form_wants_a_tensor_with_a_gradient():
    lp = torch.ones(3, requires_grad=True)
    assert form_hint(LOSS, (lp * 2).mean(), ()) is None
    assert form_hint(LOSS, (lp * 2).mean().reshape(1), ()) is None  # one element backward()s as well
    assert "no gradient can flow back" in steps(form_hint(LOSS, 2.0, ()))[0]
    assert "no gradient flows back" in steps(form_hint(LOSS, (lp * 2).detach().mean(), ()))[0]
    assert "reduce it to one number" in steps(form_hint(LOSS, lp * 2, ()))[2]
    assert diagnose((lp * 2).mean(), 2.0, [("doubled", 4.0)], "the loss", form=LOSS) is None


def test_a_list_form_wants_plain_numbers():
    assert form_hint(ROWS, [1.0, 2, np.float32(3)], None) is None
    assert form_hint(ROWS, np.array([1.0, 2.0]), None) is None
    assert "are torch tensors" in str(form_hint(ROWS, [torch.tensor(1.0)], None))
    assert "gives back a dict" in str(form_hint(ROWS, {"a": 1.0}, None))
    assert "gives back a torch tensor" in str(form_hint(ROWS, torch.ones(2), None))


def test_with_a_form_the_generic_hints_come_in_three_steps_with_the_formula_as_the_fix():
    symptom, where, fix = steps(diagnose(WANT + 6, WANT, SLIPS, "G", form=ARRAY))
    assert "none of the usual slips" in symptom and "at index 0 got 7, expected 1" in where
    assert "G_t = r_t + gamma G_{t+1}" in fix
    assert "NaN" in steps(diagnose(np.array([1.0, np.nan, 3.0]), WANT, SLIPS, "G", form=ARRAY))[0]


def test_a_form_refuses_what_it_cannot_be():
    with pytest.raises(ValueError, match="kind"):
        Form("g", "matrix", result="r", why="w")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="dtype"):
        Form("g", "array", result="r", why="w", dtype="int")  # type: ignore[arg-type]


# ------------------------------------------------------------ every check's second step
def _walk(x: object, seen: dict, depth: int = 0) -> None:
    """Put every ``Hint`` in ``x`` (a module's globals, its tables of slips) into ``seen``."""
    if isinstance(x, Hint):
        seen[x.levels] = None
    elif depth < 4 and isinstance(x, (list, tuple)):
        for y in x:
            _walk(y, seen, depth + 1)
    elif depth < 4 and isinstance(x, dict):
        for y in x.values():
            _walk(y, seen, depth + 1)


def _wrong_answers(reference):
    """Answers of every usual kind of wrong: wrong numbers, nothing, text, an extra axis."""
    def scaled(*args):
        return 1.5 * as_array(reference(*args)) + 0.1

    yield scaled
    yield lambda *args: None
    yield lambda *args: "text"
    yield lambda *args: as_array(reference(*args))[None]


def hints_of_every_check(monkeypatch) -> list[tuple[str, ...]]:
    """The steps of every hint the checks hold: their modules' tables, and every hint built while each check judges
    wrong answers of each kind (a slip's hint is built with the case's numbers; the training loop's and the
    callback's are in their modules' tables)."""
    seen: dict[tuple[str, ...], None] = {}
    original = Hint.__post_init__

    def record(self):
        original(self)
        seen[self.levels] = None

    monkeypatch.setattr(Hint, "__post_init__", record)
    for module in sorted({m for m, _, _ in EXERCISES.values()} | {"loop_slips", "diagnose"}):
        _walk(vars(importlib.import_module(f"helpers.checks.{module}")), seen)
    for name in EXERCISES:
        if name in ("reinforce", "StopAtMeanReturn"):
            continue
        reference, cases = lookup(name)
        for wrong in _wrong_answers(reference):
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                evaluate(name, wrong, cases)
    return list(seen)


def early_fixes(hints: list[tuple[str, ...]]) -> list[str]:
    return [f"{levels[1]!r}: {found}" for levels in hints if (found := fix_in_where(levels[1]))]


def test_no_check_gives_the_fix_in_the_second_step(monkeypatch):
    """Step 2 says where the mistake is (with the case's values); the code of the fix waits for step 3."""
    hints = hints_of_every_check(monkeypatch)
    assert len(hints) > 200  # the collection sees the checks' hints
    assert early_fixes(hints) == []


def test_a_planted_second_step_that_gives_the_fix_is_found(monkeypatch):
    planted = Hint("the score does not grow as the Gaussian narrows", "divide by sigma**2, not by sigma",
                   "the score is (a - mu) / sigma**2")
    monkeypatch.setattr(nb00, "SLIPS", [({"clip": "none"}, planted), *nb00.SLIPS[1:]])
    assert any("divide by sigma**2" in found for found in early_fixes(hints_of_every_check(monkeypatch)))


@pytest.mark.parametrize("where, flagged", [
    ("divide by sigma**2, not by sigma", True),
    ("the quadratic term: square the distance", True),
    ("the quadratic term: it is (a - mu)**2, not (a + mu)**2", True),
    ("the weights: use torch.log(sigma)", True),
    ("the quadratic term: you squared a + mu", False),
    ("at index 0 got 7, expected 1", False),
    ("np.log10 is the base-10 log, in the log of the sum of exponentials", False),
    ("you used values[t + 1] as V(s_{t+1})", False),
    ("the end of the function: no return statement", False),
])
def test_fix_in_where_tells_a_fix_from_a_place(where, flagged):
    assert bool(fix_in_where(where)) is flagged, fix_in_where(where)
