"""Notebook 03's tables: one row per arm and run seed (``03_bounding_seeds``), and the summary (``03_bounding``)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from IPython.display import Markdown

from helpers import plotting
from helpers.reinforce import ReinforceConfig
from helpers.results import TrainResult
from helpers.stats import median_ci, share_ci
from helpers.studies import nb03

SEED_COLUMNS = ["arm", "seed", "test reward", "stochastic test reward", "mean abs(F) in test (N)",
                "work per test episode (J)", "mean power in test (W)", "largest test force (N)", "training steps",
                "clipped share of training steps", "largest request in training (N)",
                "sigma at the end of training (N)"]


def fake_run(seed: int, test: list[float], lengths: list[int], clip: list[float], peaks: list[float],
             sigma: float | None = 2.0, stochastic: list[float] | None = None) -> TrainResult:
    """A run of the study written by hand: every number the tables read, none trained."""
    n = len(test)
    return TrainResult(
        steps=sum(lengths), seconds=1.0, returns=[float(t) for t in lengths], lengths=lengths, test_returns=test,
        stochastic_test_returns=stochastic if stochastic is not None else [t / 2 for t in test],
        extras={"seed": seed, "clip_fraction": clip, "training_largest_request": peaks, "snapshots": [],
                "test_mean_abs_force": [0.5] * n, "test_max_abs_force": [1.0] * n, "test_work": [0.2] * n,
                "final_sigma": sigma})


# ----------------------------------------------------------------------------------------------- the per-seed table
def test_the_clipped_share_is_of_all_training_steps_not_a_mean_of_episode_shares():
    # a short episode all clipped, a long one never: 10 of 110 steps, while the mean of the two shares is a half
    r = fake_run(0, [500.0], lengths=[10, 100], clip=[1.0, 0.0], peaks=[3.0, 7.5])
    m = nb03.seed_metrics(r)
    assert m["clipped share of training steps"] == pytest.approx(10 / 110)
    assert m["training steps"] == 110
    assert m["largest request in training (N)"] == 7.5  # the maximum over every episode, not the last one's


def test_seed_metrics_read_the_test_and_the_stochastic_test():
    r = fake_run(3, [100.0, 300.0], lengths=[20], clip=[0.5], peaks=[2.0], sigma=None, stochastic=[50.0, 10.0])
    m = nb03.seed_metrics(r)
    assert m["test reward"] == 200.0 and m["stochastic test reward"] == 30.0
    assert m["mean power in test (W)"] == pytest.approx(0.4 / (400 * nb03.TAU))  # all the work over all the time
    assert math.isnan(m["sigma at the end of training (N)"])  # the Beta has no sigma


def test_seed_rows_are_long_one_row_per_arm_and_run_seed():
    runs = {"clip_1N": [fake_run(s, [float(10 * s)], [5], [0.2], [1.5]) for s in (4, 7)],
            "beta_1N": [fake_run(s, [1.0], [5], [0.0], [1.0], sigma=None) for s in (4, 7)]}
    rows = nb03.seed_rows(runs)
    assert [list(r) for r in rows] == [SEED_COLUMNS] * 4
    assert [(r["arm"], r["seed"]) for r in rows] == [(nb03.arm(k).label, s) for k in runs for s in (4, 7)]
    assert [r["test reward"] for r in rows[:2]] == [40.0, 70.0]
    summary = {r["method"] for r in nb03.summary_rows(runs)}
    assert {r["arm"] for r in rows} == summary  # the same labels key both tables


def test_run_bounds_records_what_the_per_seed_table_reads():
    spec = nb03.BoundsRun(ReinforceConfig(baseline="value", episodes=5, policy_kwargs={"hidden": 8}), test_episodes=3,
                          record_every=2)
    r = nb03.run_bounds(spec, seed=2)
    x = r.extras
    assert x["seed"] == 2
    assert len(x["training_largest_request"]) == len(r.lengths) == 5  # every training episode, not the snapshots
    # an episode's largest request is at least its mean request, and the snapshots are no training episodes
    assert all(p >= m - 1e-12 for p, m in zip(x["training_largest_request"], x["mean_abs_requested_force"],
                                              strict=True))
    assert len(r.stochastic_test_returns) == 3 and r.stochastic_test_returns != r.test_returns
    assert set(nb03.seed_metrics(r)) == set(SEED_COLUMNS) - {"arm", "seed"}
    again = nb03.run_bounds(replace(spec, stochastic_test=False), seed=2)
    assert again.stochastic_test_returns == [] and again.test_returns == r.test_returns


# ------------------------------------------------------------------------------------------------ the summary table
def test_summary_gives_the_median_with_its_exact_interval_and_the_ceiling_count():
    tests = [500.0, 120.0, 500.0, 40.0, 300.0]
    runs = {"clip_10N": [fake_run(s, [t], [10 * (s + 1)], [0.1 * s], [1.0 + s], sigma=2.0 - 0.1 * s)
                         for s, t in enumerate(tests)]}
    (row,) = nb03.summary_rows(runs)
    lo, hi, coverage = median_ci(tests)
    assert (row["test reward median"], row["median CI low"], row["median CI high"]) == (300.0, lo, hi) == (
        300.0, 40.0, 500.0)
    assert row["median CI coverage"] == pytest.approx(0.9375) == coverage  # [min, max] at 5 seeds
    assert row["seeds at 500"] == 2 and row["n seeds"] == 5
    assert (row["share at 500 CI low"], row["share at 500 CI high"]) == pytest.approx(share_ci(2, 5))
    assert row["test reward"] == pytest.approx(np.mean(tests)) and row["test reward std"] == pytest.approx(
        np.std(tests, ddof=1))
    lengths, shares = np.arange(1, 6) * 10, 0.1 * np.arange(5)
    assert row["clipped share of training steps"] == pytest.approx(np.sum(lengths * shares) / lengths.sum())
    assert row["clipped share of training steps"] != pytest.approx(np.mean(shares))  # pooled, not a mean of shares
    assert (row["largest request in training, median (N)"], row["largest request in training, smallest (N)"],
            row["largest request in training, largest (N)"]) == (3.0, 1.0, 5.0)
    assert (row["sigma at the end, median (N)"], row["sigma at the end, smallest (N)"],
            row["sigma at the end, largest (N)"]) == pytest.approx((1.8, 1.6, 2.0))
    assert row["stochastic test reward median"] == 150.0


def test_summary_has_no_bootstrap_and_no_joined_seed_column():
    runs = {"beta_1N": [fake_run(s, [float(s + 1)], [5], [0.0], [1.0], sigma=None) for s in range(3)]}
    (row,) = nb03.summary_rows(runs)
    assert not [k for k in row if "IQM" in k or "per seed" in k or k.startswith("seed ")]
    assert not any(isinstance(v, str) and " / " in v for v in row.values())
    assert row["median CI coverage"] == pytest.approx(0.75)  # 3 seeds: [min, max] covers 75 %
    assert all(math.isnan(row[k]) for k in row if k.startswith("sigma at the end"))  # the Beta's: none


# ----------------------------------------------------------------------------------------------- seeds and arms
def test_every_arm_under_the_1N_bound_runs_on_twenty_seeds_in_full_mode(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("PG_MODE", "full")
    b = nb03.default_budget()
    one_n = [a.key for a in nb03.ARMS if nb03.GROUPS[a.group].bound == "1 N"]
    assert "untrained_1N" in one_n and len(one_n) == 7
    for key in one_n:
        assert len(nb03.arm_seeds(key, b)) >= 20 and nb03.arm_seeds(key, b) == list(b.seeds_1N)
    for key in (a.key for a in nb03.ARMS if a.key not in one_n):
        assert nb03.arm_seeds(key, b) == list(b.seeds) and len(b.seeds) >= 5
    assert set(b.seeds) <= set(b.seeds_1N)  # the arms of one bound share their seeds: paired
    monkeypatch.setenv("PG_MODE", "fast")
    assert nb03.arm_seeds("clip_1N") == nb03.seeds_1N() and nb03.arm_seeds("clip_10N") == nb03.seeds()


def test_study_runs_each_arm_on_its_own_seeds(monkeypatch: pytest.MonkeyPatch):
    calls = []

    def fake(fn, configs, seeds, name, parse):
        calls.append((len(configs), list(seeds), name))
        return [[fake_run(s, [1.0], [5], [0.0], [1.0]) for s in seeds] for _ in configs]

    budget = replace(nb03.default_budget(), seeds=(0, 1), seeds_1N=(0, 1, 2, 3))
    monkeypatch.setattr(nb03, "run", fake)
    monkeypatch.setattr(nb03, "default_budget", lambda: budget)
    res = nb03.study(["clip_10N", "clip_1N", "untrained_10N", "tanh_1N"], n_episodes=3)
    assert list(res) == ["clip_1N", "tanh_1N", "clip_10N", "untrained_10N"]  # the order of ARMS
    assert sorted(calls) == sorted([(2, [0, 1, 2, 3], nb03.CACHE_NAME), (2, [0, 1], nb03.CACHE_NAME)])
    assert [r.extras["seed"] for r in res["tanh_1N"]] == [0, 1, 2, 3]
    assert [r.extras["seed"] for r in res["untrained_10N"]] == [0, 1]


def test_each_bound_has_an_untrained_floor_in_its_own_env():
    specs = nb03.specs(10)
    for floor, trained in (("untrained_1N", "clip_1N"), ("untrained_10N", "clip_10N")):
        a, b = specs[floor].reinforce, specs[trained].reinforce
        assert a.episodes == 1 and replace(a, episodes=b.episodes) == b  # the same arm, one update
        assert nb03.GROUPS[nb03.arm(floor).group].bound == nb03.GROUPS[nb03.arm(trained).group].bound
        assert nb03.GROUPS[nb03.arm(floor).group].title is None  # no learning curve of one episode
    assert nb03.arm("untrained_10N").label != nb03.arm("untrained_1N").label


def test_the_own_experiment_seeds_are_fresh_in_both_modes(monkeypatch: pytest.MonkeyPatch):
    for mode in ("fast", "full"):
        monkeypatch.setenv("PG_MODE", mode)
        b = nb03.default_budget()
        assert not set(nb03.own_budget().seeds) & (set(b.seeds) | set(b.seeds_1N)), mode


# ---------------------------------------------------------------------------------------------- the report's entries
def test_the_report_writes_both_tables_from_the_same_runs(monkeypatch: pytest.MonkeyPatch):
    runs = {"clip_1N": [fake_run(s, [float(s + 1)], [5], [0.0], [1.0]) for s in range(4)],
            "clip_10N": [fake_run(s, [500.0], [5], [0.0], [1.0]) for s in range(2)]}
    monkeypatch.setattr(nb03, "study", lambda *a, **k: runs)
    assert {"03_bounding", "03_bounding_seeds"} <= set(nb03.TABLES)
    seeds = nb03.TABLES["03_bounding_seeds"]()
    summary = nb03.TABLES["03_bounding"]()
    assert len(seeds) == 6 and len(summary) == 2
    for row in summary:
        mine = [r for r in seeds if r["arm"] == row["method"]]
        assert len(mine) == row["n seeds"]
        assert row["test reward median"] == pytest.approx(np.median([r["test reward"] for r in mine]))


def test_pivot_reads_seed_by_seed_and_leaves_seeds_not_run_empty():
    rows = [{"arm": "a", "seed": 0, "test reward": 1.0}, {"arm": "a", "seed": 1, "test reward": 2.0},
            {"arm": "b", "seed": 1, "test reward": "3.5"}]  # a committed CSV's cell is a string
    assert nb03.pivot_seeds(rows, "test reward") == [{"arm": "a", "seed 0": 1.0, "seed 1": 2.0},
                                                     {"arm": "b", "seed 0": "", "seed 1": 3.5}]
    with pytest.raises(KeyError, match="no column 'steps'"):
        nb03.pivot_seeds(rows, "steps")


def test_full_run_seeds_shows_the_committed_table_labelled(monkeypatch: pytest.MonkeyPatch):
    committed = [{"arm": "a", "seed": "0", "test reward": "402.0"}, {"arm": "a", "seed": "1", "test reward": "81.0"}]
    monkeypatch.setattr(plotting, "read_full_run", lambda name: committed if name == "03_bounding_seeds" else [])
    note = nb03.full_run_seeds("test reward")
    assert isinstance(note, Markdown) and "committed full run" in note.data and "03_bounding_seeds.csv" in note.data
    assert "| a | 402 | 81 |" in note.data
