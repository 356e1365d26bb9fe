"""Notebook 02's section on design (helpers.studies.nb02_design), on small synthetic per-seed tables."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import plotting, stats
from helpers.studies import nb02
from helpers.studies import nb02_design as design

A, B = "(b) constant b = 20", "(c) normalised returns"


def _rows(values: dict[str, dict[int, float]]) -> list[dict[str, str]]:
    """A long per-seed table as csv.DictReader gives it (strings), with a second metric the section does not read."""
    return [{"arm": arm, "seed": str(s), "test reward": repr(v), "stochastic test reward": "nan"}
            for arm, seeds in values.items() for s, v in seeds.items()]


def _shared_seed_effect(n: int = 12, shift: float = 20.0, seed: int = 0) -> design.PerSeed:
    """Two arms on the same seeds whose values share a large seed effect (sd 100) and differ by ``shift`` + noise
    of sd 10: the paired design's case."""
    rng = np.random.default_rng(seed)
    effect = rng.normal(200, 100, n)
    return design.per_seed_from_values({A: effect + shift + rng.normal(0, 10, n), B: effect}, list(range(n)))


# --------------------------------------------------------------------------------------------- the per-seed table
def test_rows_are_read_by_arm_and_seed():
    rows = [{"arm": "x", "seed": "3", "test reward": "10.5", "other": "nan"},
            {"arm": "x", "seed": "1.0", "test reward": "7", "other": ""},
            {"arm": "y", "seed": "1", "test reward": "500", "other": "1"}]
    assert design.per_seed_from_rows(rows) == {"x": {3: 10.5, 1: 7.0}, "y": {1: 500.0}}


@pytest.mark.parametrize("rows, words", [
    ([], "no rows"),
    ([{"arm": "x", "seed": "0"}], "no column 'test reward'"),
    ([{"arm": "x", "seed": "0", "test reward": "1"}, {"arm": "x", "seed": "0", "test reward": "2"}], "seed 0 twice"),
    ([{"arm": "x", "seed": "0.5", "test reward": "1"}], "whole number"),
    ([{"arm": "x", "seed": "0", "test reward": "nan"}], "finite"),
    ([{"arm": "x", "seed": "zero", "test reward": "1"}], "must be numbers"),
])
def test_a_bad_table_is_named(rows, words):
    with pytest.raises((ValueError, KeyError), match=words):
        design.per_seed_from_rows(rows)


def test_values_need_one_per_seed():
    with pytest.raises(ValueError, match="3 values for 2 seeds"):
        design.per_seed_from_values({"x": [1.0, 2.0, 3.0]}, [0, 1])


def test_the_committed_table_is_used_when_it_is_there(monkeypatch):
    committed = _shared_seed_effect(4)
    monkeypatch.setattr(plotting, "read_full_run", lambda name: _rows(committed))
    fallback = design.per_seed_from_values({A: [1.0], B: [2.0]}, [0])
    ev = design.evidence(fallback)
    assert ev.committed and ev.values == committed
    assert "committed full run" in ev.note.data and "not there" not in ev.note.data


def test_this_runs_values_stand_in_and_say_so_when_the_table_is_absent(monkeypatch):
    def absent(name):
        raise FileNotFoundError(name)

    monkeypatch.setattr(plotting, "read_full_run", absent)
    fallback = design.per_seed_from_values({A: [1.0, 3.0], B: [2.0, 2.5]}, [0, 1])
    ev = design.evidence(fallback)
    assert not ev.committed and ev.values == fallback
    assert "is not there yet" in ev.note.data and "2 seeds per arm" in ev.note.data


def test_arms_are_paired_by_seed_not_by_position():
    values = {A: {2: 30.0, 0: 10.0, 1: 20.0, 7: 99.0}, B: {0: 1.0, 1: 2.0, 2: 3.0}}
    seeds, x, y = design.shared(values, A, B)
    assert seeds == [0, 1, 2] and x.tolist() == [10.0, 20.0, 30.0] and y.tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(KeyError, match="no arm 'z'"):
        design.shared(values, A, "z")
    with pytest.raises(ValueError, match="share 0 seed"):
        design.shared({A: {0: 1.0}, B: {1: 1.0}}, A, B)
    with pytest.raises(ValueError, match="share 1 seed"):
        design.design_rows({A: {0: 1.0, 1: 2.0}, B: {1: 1.0}}, [(A, B)])


def test_section_5s_pairs_are_arms_of_its_table():
    pairs = design.section5_pairs()
    assert len(pairs) == len(nb02.PAIRS)
    assert all(a in nb02.VARIANTS.values() and b in nb02.VARIANTS.values() and a != b for a, b in pairs)


# ------------------------------------------------------------------------------------- one design, two analyses
def test_design_rows_are_the_paired_and_the_unpaired_test_of_the_same_seeds():
    values = _shared_seed_effect()
    (row,) = design.design_rows(values, [(A, B)])
    x, y = np.array(list(values[A].values())), np.array(list(values[B].values()))
    assert row["seeds"] == 12 and row["first ahead (seeds)"] == int(np.sum(x > y))
    assert row["paired p (sign-flip)"] == stats.sign_flip_p(x - y)
    assert row["unpaired p (Mann-Whitney)"] == stats.superiority(x, y)[1]
    assert row["sd of the differences"] == pytest.approx(np.std(x - y, ddof=1))
    # the shared seed effect cancels in the differences: pairing sees the shift, the unpaired test does not
    assert row["sd of the differences"] < min(row["sd of first"], row["sd of second"]) / 3
    assert row["paired p (sign-flip)"] < 0.01 < 0.3 < row["unpaired p (Mann-Whitney)"]


def test_with_no_shared_effect_the_differences_spread_as_much_as_the_arms():
    rng = np.random.default_rng(1)
    values = design.per_seed_from_values({A: rng.normal(0, 100, 40), B: rng.normal(0, 100, 40)}, list(range(40)))
    (row,) = design.design_rows(values, [(A, B)])
    assert row["sd of the differences"] > max(row["sd of first"], row["sd of second"])


# ------------------------------------------------------------------------------------------ the smallest p-value
@pytest.mark.parametrize("n", [2, 3, 5, 6, 8])
def test_the_smallest_paired_p_is_that_of_differences_all_of_one_sign(n):
    assert design.smallest_paired_p(n) == pytest.approx(stats.sign_flip_p(np.arange(1.0, n + 1)))


@pytest.mark.parametrize("n_first, n_second", [(2, 2), (3, 3), (4, 5), (5, 5)])
def test_the_smallest_unpaired_p_is_that_of_two_separated_samples(n_first, n_second):
    low, high = np.arange(n_first, dtype=float), 100.0 + np.arange(n_second)
    assert design.smallest_unpaired_p(n_first, n_second) == pytest.approx(stats.superiority(high, low)[1])


def test_smallest_p_rows_follow_n():
    rows = design.smallest_p_rows((3, 6, 8))
    assert [r["smallest paired p"] for r in rows] == [0.25, 2 / 64, 2 / 256]
    assert all(r["smallest unpaired p"] < r["smallest paired p"] for r in rows)
    with pytest.raises(ValueError, match="at least 1"):
        design.smallest_paired_p(0)
    with pytest.raises(ValueError, match="at least 1"):
        design.smallest_unpaired_p(3, 0)


# ------------------------------------------------------------------------------------------ seeds from a pilot
def test_the_power_curve_is_paired_power_and_zero_where_n_seeds_cannot_reach_alpha():
    d = np.array([30.0, -10.0, 50.0, 20.0, 5.0, 40.0])
    curve = design.power_curve(d, (5, 6, 15), simulations=60)
    assert curve[5] == 0.0  # 2 / 2^5 > 0.05: no draw can reach it
    assert stats.paired_power(d, 5, simulations=60) == 0.0
    assert curve[6] == stats.paired_power(d, 6, simulations=60)
    assert curve[15] == stats.paired_power(d, 15, simulations=60)


@pytest.mark.parametrize("shift", [5.0, 15.0, 40.0])
def test_the_seeds_needed_are_seeds_needed_at_both_levels(shift):
    rng = np.random.default_rng(2)
    d = shift + rng.normal(0, 30, 10)
    ns = (5, 15, 20, 30, 50)
    curve = design.power_curve(d, ns, simulations=60)
    assert design.needed(curve) == stats.seeds_needed(d, candidates=ns, simulations=60)
    assert design.needed_stricter(d, curve, 0.05 / 4, simulations=60) == \
        stats.seeds_needed(d, alpha=0.05 / 4, candidates=ns, simulations=60)


def test_power_rows_read_the_pilot_only():
    n = 20
    values = {A: {s: 100.0 + (50.0 + s if s < 6 else 0.0) for s in range(n)}, B: {s: 100.0 for s in range(n)}}
    (row,) = design.power_rows(values, [(A, B)], pilot=6, ns=(5, 15, 20), shown=(5, 15), simulations=40)
    assert row["pilot seeds"] == "0-5" and row["pilot median difference"] == pytest.approx(52.5)
    assert row["seeds in the table"] == n
    assert row["power, 5 seeds"] == 0.0 and row["power, 15 seeds"] == 1.0  # every pilot difference is positive
    assert row["seeds for 80% power"] == "15" and row["... at 0.05 / 1"] == "15"


def test_a_pilot_without_a_difference_needs_more_seeds_than_any_candidate():
    rng = np.random.default_rng(3)
    d = rng.normal(0, 1, 10)
    d -= d.mean()
    values = design.per_seed_from_values({A: d, B: np.zeros(10)}, list(range(10)))
    (row,) = design.power_rows(values, [(A, B)], ns=(15, 20), shown=(15,), simulations=40)
    assert row["seeds for 80% power"] == "more than 20" and row["... at 0.05 / 1"] == "more than 20"


def test_bad_power_settings_are_named():
    values = _shared_seed_effect(6)
    with pytest.raises(ValueError, match="shown n must be one of the candidates"):
        design.power_rows(values, [(A, B)], ns=(15, 20), shown=(10,))
    with pytest.raises(ValueError, match="at least 1 seed"):
        design.pilot_differences(values, A, B, pilot=0)
