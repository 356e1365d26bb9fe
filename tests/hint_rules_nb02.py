"""The rule for the first step of a hint (``Verdict.levels[0]``): words only, no code and no formula."""

from __future__ import annotations

import re

CODE_MARKS = ("`", "=", "np.", "torch.", "**")
"""What code or a formula leaves in a text: backticks, an assignment or comparison, numpy or torch names, a power."""

INDEXING = re.compile(r"\[[^\]]*\]")
"""Indexing brackets: ``G[t]``, ``lp[np.arange(T), actions]``, ``[:, None]``."""


def code_in(text: str) -> list[str]:
    """The marks of code or of a formula in ``text`` (empty if it is words only)."""
    found = [mark for mark in CODE_MARKS if mark in text]
    return found + INDEXING.findall(text)


def in_three_steps(levels: tuple[str, ...]) -> str | None:
    """None if ``levels`` are three steps with a first one free of code; else what is wrong with them."""
    if len(levels) != 3:
        return f"{len(levels)} step(s), not 3: {levels}"
    if marks := code_in(levels[0]):
        return f"the first step holds code ({', '.join(marks)}): {levels[0]!r}"
    return None
