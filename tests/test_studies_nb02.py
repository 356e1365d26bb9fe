"""Notebook 02's studies: configs share their runs, summaries are right, every figure and table draws."""

from __future__ import annotations

from dataclasses import replace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from helpers import plotting, stats  # noqa: E402
from helpers.reinforce import ReinforceConfig  # noqa: E402
from helpers.results import TrainResult  # noqa: E402
from helpers.studies import nb02  # noqa: E402
from helpers.studies import nb02 as study  # noqa: E402

FIGURE_NAMES = ["02_no_baseline", "02_constant_baseline", "02_normalised", "02_value_baseline", "02_variants",
                "02_lr_sweep", "02_normalised_returns", "02_centre_scale", "02_baseline_sweep"]
TABLE_NAMES = ["02_test_rewards", "02_lr_sweep", "02_centre_scale"]
"""The tables that summarise runs over seeds (``02_seed_pairs`` and ``02_own_baseline`` compare arms)."""
TINY = study.Budget(episodes=6, seeds=(0, 1), test_episodes=2, lr_seeds=(0,), b_seeds=(0, 1), own_episodes=3)


def test_everything_is_registered():
    assert set(FIGURE_NAMES) <= set(nb02.FIGURES)
    assert {*TABLE_NAMES, "02_seed_pairs", "02_own_baseline"} <= set(nb02.TABLES)


def test_budgets_of_the_two_modes(monkeypatch):
    monkeypatch.setenv("PG_MODE", "full")
    full = study.default_budget()
    assert (full.episodes, len(full.seeds), full.test_episodes) == (1000, 10, 100)
    assert set(full.lr_seeds) <= set(full.seeds) and set(full.b_seeds) <= set(full.seeds)  # shared runs
    monkeypatch.setenv("PG_MODE", "fast")
    fast = study.default_budget()
    assert fast.episodes < 100 and len(fast.seeds) >= 2


def test_configs_are_the_course_template_and_shared_between_studies():
    b = study.default_budget()
    main = study.config("constant", b)
    assert replace(main, episodes=1000, test_episodes=100) == replace(ReinforceConfig(), baseline="constant")
    # the lr sweep's middle column, the b sweep's b = 20 and b = 0, and three grid cells ARE the main runs
    assert study.config("constant", b, lr=5e-3).to_dict() == main.to_dict()
    assert study.config("constant", b, baseline_value=20.0).to_dict() == main.to_dict()
    assert {study.CENTRE_SCALE[("0 (none)", False)], study.CENTRE_SCALE[("b = 20", False)],
            study.CENTRE_SCALE[("episode mean", True)]} == {"none", "constant", "normalised"}
    assert 5e-3 in study.LRS and 0.0 in study.BASELINE_VALUES and 20.0 in study.BASELINE_VALUES


def fake_runs(test_returns):
    return [TrainResult(steps=40, seconds=1.0, returns=[1.0, 2.0], lengths=[10, 30], test_returns=[t],
                        extras={"grad_norms": [1.0, 3.0]}) for t in test_returns]


def test_summaries_and_the_course_columns():
    s = study.summarise(fake_runs([10.0, 20.0, 30.0]))
    assert {k: s[k] for k in ("mean", "std", "n", "min", "max")} == {"mean": 20.0, "std": 10.0, "n": 3, "min": 10.0,
                                                                    "max": 30.0}
    # one seed far out: the mean moves, the median and the IQM (the middle two of four) do not
    s = study.summarise(fake_runs([10.0, 20.0, 30.0, 100.0]))
    assert s["mean"] == 40.0 and s["median"] == 25.0 and s["iqm"] == 25.0
    assert (s["iqm_ci95_low"], s["iqm_ci95_high"]) == stats.bootstrap_ci([10.0, 20.0, 30.0, 100.0])
    assert 10.0 <= s["iqm_ci95_low"] < 25.0 < s["iqm_ci95_high"] <= 100.0
    results = {v: fake_runs([1.0, 3.0]) for v in study.VARIANTS}
    rows = study.test_rewards_rows(results, before=fake_runs([0.0, 2.0]))
    assert [r["variant"] for r in rows] == [study.UNTRAINED_LABEL, *study.VARIANTS.values()]
    assert rows[2]["course report (1000 ep)"] == "205.95" and rows[4]["course report (1000 ep)"] == "-"
    assert rows[0]["course report (1000 ep)"] == "-" and rows[0]["mean"] == 1.0
    assert all(r["n"] == 2 and r["mean"] == 2.0 for r in rows[1:])
    sweep = {v: {lr: fake_runs([5.0]) for lr in study.LRS} for v in study.VARIANTS}
    lr_rows = study.lr_sweep_rows(sweep)
    assert len(lr_rows) == 12 and lr_rows[0]["median grad norm"] == 2.0


def test_per_seed_columns_and_the_two_halves():
    runs = fake_runs([10.0, 20.0, 30.0, 100.0, 50.0])
    assert study.per_seed(runs, (3, 4, 5, 6, 7)) == {"seed 3": 10.0, "seed 4": 20.0, "seed 5": 30.0, "seed 6": 100.0,
                                                     "seed 7": 50.0}
    with pytest.raises(ValueError, match="seeds"):
        study.per_seed(runs, (0, 1))
    # five seeds: the first half is the first two (as section 5's cell splits them), the second the other three
    assert study.halves(runs) == {study.HALVES[0]: 15.0, study.HALVES[1]: 60.0}
    with pytest.raises(ValueError, match="2 seeds"):
        study.halves(fake_runs([1.0]))


def test_paired_comparison_is_the_exact_signed_rank_test():
    # five seeds all ahead: the most extreme of the 2^5 sign patterns, on both sides
    c = study.paired_comparison([2, 3, 4, 5, 6], [1, 1, 1, 1, 1])
    assert (c["seeds"], c["first ahead"], c["ties"]) == (5, 5, 0) and c["p"] == pytest.approx(2 / 32)
    # the same seeds the other way round: the same p, nobody ahead
    c = study.paired_comparison([1, 1, 1, 1, 1], [2, 3, 4, 5, 6])
    assert c["first ahead"] == 0 and c["p"] == pytest.approx(2 / 32)
    # differences +1, -2, +3, +4 (and a tie, dropped): W- = 2, so 2 P(W <= 2) = 2 * 3/16 over four seeds
    c = study.paired_comparison([2, 0, 4, 5, 7], [1, 2, 1, 1, 7])
    assert (c["first ahead"], c["ties"]) == (3, 1) and c["p"] == pytest.approx(2 * 3 / 16)
    assert study.paired_comparison([1.0, 2.0], [1.0, 2.0])["p"] == 1.0  # every seed tied
    # paired, not unpaired: one arm ahead on every seed by a little, with a large spread between the seeds
    x = np.array([10.0, 200.0, 30.0, 400.0, 50.0, 160.0])
    paired, (_, p_unpaired) = study.paired_comparison(x + 1, x), study.superiority(x + 1, x)
    assert paired["p"] == pytest.approx(2 / 64) and p_unpaired > 0.5
    with pytest.raises(ValueError, match="same seeds"):
        study.paired_comparison([1.0, 2.0], [1.0])


def test_comparison_rows_carry_both_designs():
    results = {v: fake_runs(t) for v, t in zip(study.VARIANTS, ([1, 2, 3], [4, 5, 6], [2, 6, 1], [9, 8, 7]),
                                                 strict=True)}
    rows = study.variant_pair_rows(results)
    assert [r["comparison"] for r in rows] == [f"{study.VARIANTS[x]} vs {study.VARIANTS[y]}" for x, y in study.PAIRS]
    first = rows[0]  # (b) [4, 5, 6] against (c) [2, 6, 1]
    assert first["seeds where the first is ahead"] == 2 and first["n seeds"] == 3
    assert first["design"] == study.PAIRED_DESIGN
    assert first["share of seed pairs the first wins"] == study.superiority([4, 5, 6], [2, 6, 1])[0]
    assert set(study.PAIR_COLUMNS) <= first.keys()
    grid = {key: fake_runs([float(i), float(i + 1)]) for i, key in enumerate(study.CENTRE_SCALE)}
    rows = study.grid_pair_rows(grid)
    assert len(rows) == len(study.GRID_PAIRS) + 2
    pooled = rows[-1]  # unscaled (cells 0, 2, 4) against / std G (1, 3, 5): behind on both seeds
    assert pooled["seeds where the first is ahead"] == 0 and pooled["tied seeds"] == 0


def test_own_baseline_takes_a_choice_and_says_what_is_wrong():
    with pytest.raises(ValueError, match="only"):
        study.own_baseline({"baseline": "constant", "lr": 1.0})
    with pytest.raises(ValueError, match="needs a"):
        study.own_baseline({"baseline_value": 30.0})
    with pytest.raises(ValueError, match="number"):
        study.own_baseline({"baseline": "constant", "baseline_value": "30"})
    with pytest.raises(ValueError, match="baseline must be one of"):
        study.own_baseline({"baseline": "median"})
    assert not set(study.OWN_SEEDS) & (set(study.default_budget().lr_seeds) | set(study.default_budget().b_seeds))


def test_own_baseline_rows_compare_on_the_same_seeds():
    rows = study.own_baseline_rows(fake_runs([30.0, 10.0, 50.0]), fake_runs([20.0, 20.0, 20.0]), seeds=(5, 6, 7))
    assert [r["arm"] for r in rows] == ["your baseline", "(b) constant b = 20"]
    assert rows[0]["seed 6"] == 10.0 and rows[0]["mean"] == 30.0 and rows[0]["seeds ahead of (b)"] == 2
    assert rows[0]["paired p (sign-flip, exact)"] == study.paired_comparison([30, 10, 50], [20, 20, 20])["p"]
    assert rows[1]["seeds ahead of (b)"] == "-"


def test_the_test_axis_names_the_episodes_the_runs_were_tested_on():
    assert study.test_axis_label(fake_runs([1.0, 2.0])) == "test reward (1 deterministic episode)"
    runs = [TrainResult(steps=1, seconds=1.0, returns=[1.0], lengths=[1], test_returns=[5.0] * 20)]
    assert study.test_axis_label(runs) == "test reward (20 deterministic episodes)"
    with pytest.raises(ValueError, match="different numbers"):
        study.test_axis_label(runs + fake_runs([1.0]))


def test_notes_and_columns_read_the_committed_tables(monkeypatch):
    means = (1.0, 4.0, 3.0, 2.0)  # (a), (b), (c), (d) in the committed table, at both rates
    full = [{"variant": study.VARIANTS[v], "lr": f"{lr:g}", "mean": str(m), "seed 0": "1", "seed 2": "2"}
            for lr in (5e-3, 2e-2) for v, m in zip(study.VARIANTS, means, strict=True)]
    monkeypatch.setattr(plotting, "read_full_run", lambda name: full)
    assert study.seed_columns("02_lr_sweep") == ["seed 0", "seed 2"]
    same = {v: {5e-3: fake_runs([m])} for v, m in zip(study.VARIANTS, means, strict=True)}
    (note,) = study.lr_sweep_fast_vs_full(same)
    assert "as the committed full run does" in note.data
    swapped = {v: {5e-3: fake_runs([m]), 2e-2: fake_runs([m])}
               for v, m in zip(study.VARIANTS, (1.0, 3.0, 4.0, 2.0), strict=True)}
    notes = study.lr_sweep_fast_vs_full(swapped)
    assert len(notes) == 2 and all("differently" in n.data for n in notes)
    assert "lr = 0.005" in notes[0].data and "(b) constant b = 20 > (c) normalised returns" in notes[0].data
    # a table whose rows name their cell in one column (``arm``, as the table writer adds it) reads the same
    cells = [(lr, v) for lr in (5e-3, 2e-2) for v in study.VARIANTS]  # the order of ``full``'s rows
    by_arm = [{**r, "arm": study.lr_arm(v, lr), "variant": "?"} for r, (lr, v) in zip(full, cells, strict=True)]
    monkeypatch.setattr(plotting, "read_full_run", lambda name: by_arm)
    assert "as the committed full run does" in study.lr_sweep_fast_vs_full(same)[0].data
    with pytest.raises(KeyError, match="no row"):
        study.lr_sweep_fast_vs_full({v: {1e-3: fake_runs([1.0])} for v in study.VARIANTS})
    monkeypatch.setattr(plotting, "read_full_run", lambda name: [{"arm": "x", "mean": "1"}])
    with pytest.raises(KeyError, match="per-seed"):
        study.seed_columns("02_lr_sweep")


def test_superiority_is_the_stats_modules():
    """The study reuses helpers.stats (scipy's Mann-Whitney); tests/test_stats.py checks it against brute force."""
    share, p = study.superiority([6, 7, 8, 9, 10], [1, 2, 3, 4, 5])
    assert share == 1.0 and p == pytest.approx(2 / 252)  # the two most extreme of C(10, 5) splits
    share, p = study.superiority([1, 2], [1, 2])
    assert share == 0.5 and p == 1.0
    share, p = study.superiority([1.0, 1.0], [1.0])
    assert share == 0.5 and np.isnan(p)  # ties count half; one seed on a side: no test
    with pytest.raises(ValueError):
        study.superiority([], [1.0])


def test_weights_of_real_episode_lengths():
    w = study.episode_weights_of_lengths([3, 2], "none", gamma=0.5)
    np.testing.assert_allclose(w, [1.75, 1.5, 1.0, 1.5, 1.0])
    assert study.episode_weights_of_lengths([], "constant").shape == (0,)
    norm = study.episode_weights_of_lengths([500], "normalised")
    assert abs(norm.mean()) < 1e-9 and norm.min() < -1  # standardised, not confined to [-1, 1]
    with pytest.raises(ValueError, match="V"):
        study.episode_weights_of_lengths([10], "value")


def test_negative_fraction_of_b20_is_the_last_25_steps():
    T = np.array([10, 25, 26, 100, 500])
    np.testing.assert_allclose(study.negative_fraction(T, "constant"), [1.0, 1.0, 25 / 26, 0.25, 0.05])
    assert np.all(study.negative_fraction(T, "none") == 0)
    frac = study.negative_fraction(T, "normalised")
    assert np.all((frac > 0.1) & (frac < 0.6))


def test_bad_input():
    with pytest.raises(ValueError, match="variant"):
        study.variant_figure("mean", results={})
    with pytest.raises(ValueError, match="shape"):
        study.episode_weights_figure(np.ones((3, 2)))


@pytest.fixture(scope="module")
def tiny_cache(tmp_path_factory: pytest.TempPathFactory):
    mp = pytest.MonkeyPatch()
    mp.setenv("PG_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
    mp.setattr(study, "default_budget", lambda: TINY)
    yield
    mp.undo()


def test_studies_run_on_a_tiny_budget(tiny_cache):
    res = study.variants()
    assert list(res) == list(study.VARIANTS)
    assert all(len(runs) == 2 and len(runs[0].returns) == 6 for runs in res.values())
    sweep = study.lr_sweep()
    assert sweep["constant"][5e-3][0] == res["constant"][0]  # the same cached run
    grid = study.centre_and_scale()
    assert grid[("episode mean", True)] == res["normalised"]
    bs = study.baseline_sweep()
    assert bs[0.0] == res["none"] and bs[20.0] == res["constant"]
    before = study.untrained()
    assert len(before) == 2 and all(len(r.returns) == 1 for r in before)
    reference = study.own_reference()
    assert len(reference) == len(study.OWN_SEEDS) and all(len(r.returns) == 3 for r in reference)
    assert study.own_baseline({"baseline": "constant", "baseline_value": 20.0}) == reference  # the same runs


@pytest.mark.parametrize("name", FIGURE_NAMES)
def test_every_figure_draws_with_labelled_axes(tiny_cache, name):
    fig = nb02.FIGURES[name]()
    try:
        axes = [ax for ax in fig.axes if ax.has_data()]
        assert axes
        for ax in axes:
            assert ax.get_xlabel() and ax.get_ylabel()
    finally:
        plt.close(fig)


@pytest.mark.parametrize("name", TABLE_NAMES)
def test_every_table_has_mean_spread_n_and_every_seed(tiny_cache, name):
    rows = nb02.TABLES[name]()
    assert rows and all({"mean", "std", "n"} <= r.keys() for r in rows)
    for r in rows:  # the per-seed columns are the seeds' values: their mean is the row's mean
        seeds = [v for k, v in r.items() if k.startswith("seed ")]
        assert len(seeds) == r["n"] and np.mean(seeds) == pytest.approx(r["mean"])
        if name == "02_test_rewards":
            half = len(seeds) // 2
            assert r[study.HALVES[0]] == pytest.approx(np.mean(seeds[:half]))
            assert r[study.HALVES[1]] == pytest.approx(np.mean(seeds[half:]))


def test_the_comparison_tables(tiny_cache):
    rows = nb02.TABLES["02_seed_pairs"]()
    assert len(rows) == len(study.PAIRS) + len(study.GRID_PAIRS) + 2  # the notebook's nine comparisons
    assert len({r["comparison"] for r in rows}) == len(rows)  # a key for the prose and the notes
    assert all(r["n seeds"] == len(TINY.seeds) for r in rows)
    own = nb02.TABLES["02_own_baseline"]()
    assert [r["arm"] for r in own] == ["worked example: b = 30", "(b) constant b = 20"]
    assert all(f"seed {s}" in own[0] for s in study.OWN_SEEDS)
