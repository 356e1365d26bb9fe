"""Notebook 03's claims (``nb03.CLAIMS``): each names arms and metrics its per-seed table has, and evaluates."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers.claims import ClaimError, evaluate, read_tables
from helpers.studies import nb03

FIGURES = Path(__file__).resolve().parents[1] / "figures"


def test_every_claim_evaluates_on_the_committed_tables() -> None:
    tables = read_tables([c.table for c in nb03.CLAIMS], FIGURES)
    verdicts = evaluate(nb03.CLAIMS, tables, strict=True)  # raises ClaimError on a missing arm, metric or seed
    assert [v.claim.id for v in verdicts] == [c.id for c in nb03.CLAIMS]
    assert all(v.test is not None and 0 < v.p_adjusted <= 1 for v in verdicts)


def test_every_claim_names_arms_of_the_study() -> None:
    labels = set(nb03.method_labels().values())
    untrained = {f"{label}, {nb03.UNTRAINED}" for label in labels}
    for c in nb03.CLAIMS:
        assert c.notebook == "03" and c.table == "03_bounding_seeds"
        assert {c.first, c.second} <= labels | untrained, c.id


def test_a_claim_on_an_arm_the_table_lacks_is_an_error() -> None:
    wrong = [nb03._claim("x", "a statement", "no such arm", nb03._CLIP)]
    with pytest.raises(ClaimError, match="no arm"):
        evaluate(wrong, read_tables(["03_bounding_seeds"], FIGURES), strict=True)


def test_the_10N_claims_are_stated_as_unsettled() -> None:
    """Five paired seeds cannot give a two-sided sign-flip p below 2 / 2^5 = 0.0625: no 10 N claim may rank."""
    tables = read_tables(["03_bounding_seeds"], FIGURES)
    for v in evaluate(nb03.CLAIMS, tables):
        if v.test is not None and v.test.n_first <= 5:
            assert v.claim.unsettled, v.claim.id
