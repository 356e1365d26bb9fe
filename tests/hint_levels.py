"""What a hint's steps may not hold: code or a formula in the first, the fix in the second (for the tests of checks).

A hint teaches in three steps (``helpers.checks.Hint``): the symptom in words, then where, then the fix.
``code_in(symptom, allowed)`` lists the fragments of ``symptom`` that look like code or a formula, so a
test can assert that the list is empty and show what it found when it is not::

    from hint_levels import code_in, three_levels

    verdict = evaluate("euler_step", wrong, EULER_STEP_CASES)
    assert three_levels(verdict) and not code_in(verdict.levels[0], allowed={"euler_step"})

Flagged: backticks; ``=``; ``np.``, ``torch.``, ``math.``; indexing brackets (``s[0]``); ``**`` and ``^``;
a name called as a function (``log(sigma)``, ``sin(theta)``); a code identifier (a name with an underscore,
``x_acc``, ``M_POLE``) other than those ``allowed`` (the exercise's own name); an operator between two
operands (``a - mu``, ``2 * sigma``, ``r/s``; a hyphen inside a word is not one), which is a formula written out.

The second step says where the mistake is; the fix belongs to the third. ``fix_in_where(where)`` lists what in
``where`` gives the fix early: an instruction (a clause that starts with what to do, "divide by sigma**2",
"square the distance", "use torch.log") and the right expression set against the wrong one ("it is (a - mu)**2,
not (a + mu)**2"). The values the case computed ("got 0.5, expected 0.25", "shape (3, 1)") and the student's own
code named as the mistake ("you used values[t + 1]", "np.log10 is the base-10 log") are what ``where`` is for.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

PATTERNS: dict[str, re.Pattern[str]] = {
    "backtick": re.compile(r"`"),
    "assignment or equation": re.compile(r"="),
    "library call": re.compile(r"\b(?:np|numpy|torch|math)\.\w"),
    "indexing": re.compile(r"\w\s*\[[^\]]*\]"),
    "power": re.compile(r"\*\*|\^"),
    "function call": re.compile(r"\b[A-Za-z_]\w*\("),
    "operator between operands": re.compile(r"(?:\w|\))\s*[+*/]\s*(?:\w|\()|(?:\w|\))\s+-\s+(?:\w|\()"),
}
IDENTIFIER = re.compile(r"\b[A-Za-z]\w*_\w*\b")


def code_in(text: str, allowed: Iterable[str] = ()) -> list[str]:
    """The fragments of ``text`` that look like code or a formula, each as ``"kind: fragment"`` (empty: plain words)."""
    found = [f"{kind}: {m.group(0)!r}" for kind, pat in PATTERNS.items() for m in pat.finditer(text)]
    names = set(allowed)
    found += [f"code identifier: {m.group(0)!r}" for m in IDENTIFIER.finditer(text) if m.group(0) not in names]
    return found


MARKS = re.compile(r"`|=|\bnp\.|\btorch\.|\[[^\]]*\]|\*\*|\^")
"""The marks of code every notebook's first steps avoid: backticks, '=', numpy or torch names, brackets, powers."""


def code_free(text: str) -> bool:
    """True if ``text`` holds none of ``MARKS`` (the rule of notebooks 02-05's tests; ``code_in`` is stricter)."""
    return MARKS.search(text) is None


def in_three_steps(levels: tuple[str, ...]) -> str | None:
    """None if ``levels`` are three steps with a first one free of ``MARKS``; else what is wrong with them."""
    if len(levels) != 3:
        return f"{len(levels)} step(s), not 3: {levels}"
    if not code_free(levels[0]):
        return f"the first step holds code ({', '.join(MARKS.findall(levels[0]))}): {levels[0]!r}"
    return None


def three_levels(verdict: object) -> bool:
    """True if a failed ``Verdict`` carries a hint in three non-empty steps (symptom, where, fix)."""
    levels = getattr(verdict, "levels", ())
    return len(levels) == 3 and all(isinstance(s, str) and s.strip() for s in levels)


FIX_VERBS = ("use|write|return|divide|multiply|subtract|add|square|compute|take|pick|put|replace|normalise|drop|keep|"
             "reduce|call|append|store|index|sum|centre|loop|move|set")
INSTRUCTION = re.compile(rf"(?:^|[:;(]\s*|\band\s+|\bthen\s+)(?:{FIX_VERBS})\b(?!\()[^;:)]*", re.IGNORECASE)
"""A clause that starts with what to do (a verb, not a function such as sum(...)): the fix, said in the second step."""
RIGHT_FORM = re.compile(r"\b(?:is|are|goes|uses|has)\s+([^;:]*?),\s*not\b")
""""X is <the right expression>, not <the wrong one>": the fix, if the right expression is code or a formula."""
CODE_MARK = re.compile(r"\*\*|[=*/^()\[\]]|\b(?:np|torch|math|F)\.")


def fix_in_where(where: str) -> list[str]:
    """What in a hint's second step gives the fix early, each as ``"kind: fragment"`` (empty: it only says where)."""
    found = [f"instruction: {m.group(0)!r}" for m in INSTRUCTION.finditer(where)]
    found += [f"right expression: {m.group(1)!r}" for m in RIGHT_FORM.finditer(where) if CODE_MARK.search(m.group(1))]
    return found
