"""What a hint's first step may not hold: code or a formula (for the tests of every notebook's checks).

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
