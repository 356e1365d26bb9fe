"""Notebook 02's studies: configs share their runs, summaries are right, every figure and table draws."""

from __future__ import annotations

from dataclasses import replace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from helpers import stats  # noqa: E402
from helpers.reinforce import ReinforceConfig  # noqa: E402
from helpers.results import TrainResult  # noqa: E402
from helpers.studies import nb02  # noqa: E402
from helpers.studies import nb02 as study  # noqa: E402

FIGURE_NAMES = ["02_no_baseline", "02_constant_baseline", "02_normalised", "02_value_baseline", "02_variants",
                "02_lr_sweep", "02_normalised_returns", "02_centre_scale", "02_baseline_sweep"]
TABLE_NAMES = ["02_test_rewards", "02_lr_sweep", "02_centre_scale"]
TINY = study.Budget(episodes=6, seeds=(0, 1), test_episodes=2, lr_seeds=(0,), b_seeds=(0, 1))


def test_everything_is_registered():
    assert set(FIGURE_NAMES) <= set(nb02.FIGURES)
    assert set(TABLE_NAMES) <= set(nb02.TABLES)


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
def test_every_table_has_mean_spread_and_n(tiny_cache, name):
    rows = nb02.TABLES[name]()
    assert rows and all({"mean", "std", "n"} <= r.keys() for r in rows)
