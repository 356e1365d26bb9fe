"""Notebook 04's study: where training starts, the paired comparison of the student's own experiment."""

from __future__ import annotations

import dataclasses

import pytest

from helpers.reinforce import train
from helpers.studies import nb04


def test_first_episode_entropies_are_those_of_the_studys_runs():
    """The entropy of one episode's run is the first episode's of a longer run of the same seed (before any update)."""
    start = nb04.first_episode_entropies(temperatures=(0.1, 10.0), seeds=(0, 1))
    longer = dataclasses.replace(nb04.config(temperature=0.1), episodes=3, test_episodes=0)
    assert start[0.1][1] == nb04.trained_entropy(train(longer, 1))[0]
    assert all(0.0 <= h <= nb04.LN2 + 1e-9 for values in start.values() for h in values)
    assert min(start[10.0]) > max(start[0.1])  # hot starts near uniform, a cold start lower


def test_own_result_counts_every_seed_paired():
    own = nb04.OwnResult("softmax, T = 3", (5, 6, 7), (500.0, 120.0, 30.0), (500.0, 200.0, 10.0))
    assert own.differences == [0.0, -80.0, 20.0]
    assert [r["difference"] for r in own.rows()] == own.differences
    text = own.summary()
    assert "ahead on 1, behind on 1, tied on 1" in text
    assert "at 500: 1 of 3 against 1 of 3" in text
    assert f"p = {nb04.sign_flip_p(own.differences):.3f}" in text and "2 / 2^3 = 0.2500" in text


@pytest.mark.parametrize("kwargs, words", [({}, "either a temperature or an epsilon"),
                                           ({"temperature": 1.0, "epsilon": 0.1}, "either a temperature"),
                                           ({"temperature": 0.0}, "temperature must be > 0"),
                                           ({"epsilon": 1.5}, "epsilon must be in")])
def test_own_config_refuses_an_unclear_choice(kwargs, words):
    with pytest.raises(ValueError, match=words):
        nb04.own_config(**kwargs)


def test_own_seeds_are_not_the_studys():
    assert not set(nb04.own_seeds()) & set(nb04.FULL_RUN_SEEDS) and not set(nb04.own_seeds()) & set(nb04.seeds())
