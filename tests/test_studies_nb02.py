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
from helpers.studies import nb02, registry  # noqa: E402
from helpers.studies import nb02 as study  # noqa: E402

FIGURE_NAMES = ["02_no_baseline", "02_constant_baseline", "02_normalised", "02_value_baseline", "02_variants",
                "02_lr_sweep", "02_normalised_returns", "02_centre_scale", "02_baseline_sweep"]
SUMMARY_TABLES = ["02_test_rewards", "02_lr_sweep", "02_centre_scale", "02_baseline_sweep", "02_b_choice",
                  "02_own_baseline"]
"""The tables that summarise runs over seeds, each with its per-seed companion ``<name>_seeds``."""
KEY_COLUMN = {"02_test_rewards": "variant"}
"""The column that names a summary row's arm, where it is not ``arm``."""
TINY = study.Budget(episodes=6, seeds=(0, 1), test_episodes=2, lr_seeds=(0,), b_seeds=(0, 1), pick_seeds=(30, 31),
                    own_episodes=3)


def test_everything_is_registered():
    assert set(FIGURE_NAMES) <= set(nb02.FIGURES)
    assert {*SUMMARY_TABLES, *(f"{n}_seeds" for n in SUMMARY_TABLES), "02_seed_pairs"} <= set(nb02.TABLES)
    _, tables = registry()
    assert {name: tables[name] for name in nb02.TABLES} == nb02.TABLES


def test_budgets_of_the_two_modes(monkeypatch):
    monkeypatch.setenv("PG_MODE", "full")
    full = study.default_budget()
    assert (full.episodes, full.seeds, full.test_episodes) == (1000, tuple(range(30)), 100)
    assert len(full.lr_seeds) >= 5 and len(full.b_seeds) >= 5 and len(full.pick_seeds) >= 10
    assert set(full.lr_seeds) <= set(full.seeds) and set(full.b_seeds) <= set(full.seeds)  # shared runs
    for b in (full, TINY):  # the pick and the student's experiment on seeds no other study uses
        assert not set(b.pick_seeds) & (set(b.seeds) | set(b.lr_seeds) | set(b.b_seeds) | set(study.OWN_SEEDS))
        assert not set(study.OWN_SEEDS) & (set(b.seeds) | set(b.lr_seeds) | set(b.b_seeds))
    assert max(full.pick_seeds + study.OWN_SEEDS) <= 99  # run seeds go 0-99 (helpers.seeds)
    monkeypatch.setenv("PG_MODE", "fast")
    fast = study.default_budget()
    assert fast.episodes < 100 and len(fast.seeds) >= 2
    assert not set(fast.pick_seeds) & (set(fast.seeds) | set(study.OWN_SEEDS))


def test_the_lr_sweep_has_a_rate_on_both_sides_of_1e3_and_the_template_rate():
    assert min(study.LRS) < 1e-3 < 5e-3 < max(study.LRS) and 5e-3 in study.LRS


def test_configs_are_the_course_template_and_shared_between_studies():
    b = study.default_budget()
    main = study.config("constant", b)
    assert replace(main, episodes=1000, test_episodes=100) == replace(ReinforceConfig(), baseline="constant")
    # the lr sweep's middle column, the b sweep's b = 20 and b = 0, and three grid cells ARE the main runs
    by = {(a.group, a.key): study.arm_config(a, b).to_dict() for a in study.ARMS}
    assert by[("lr", ("constant", 5e-3))] == main.to_dict() == by[("variants", "constant")] == by[("b", 20.0)]
    assert by[("b", 0.0)] == by[("variants", "none")] == by[("grid", ("0 (none)", False))]
    assert by[("grid", ("episode mean", True))] == by[("variants", "normalised")]
    assert by[("b fresh", 30.0)] == by[("b", 30.0)]  # the same config, on other seeds
    assert by[("untrained", "untrained")]["episodes"] == 1
    assert by[("own", "worked example")]["baseline_value"] == 30.0
    assert by[("own", "reference")]["episodes"] == b.own_episodes


def test_the_arms_table_names_each_arm_once_and_says_what_is_wrong():
    assert list(study.VARIANTS) == [a.key for a in study.arms("variants")]
    assert all(a.short for a in study.ARMS)
    twice = (study.Arm("x", "same", "x", "variants", {"baseline": "none"}),
             study.Arm("y", "same", "y", "variants", {"baseline": "none"}))
    with pytest.raises(ValueError, match="same label"):
        study.check_arms(twice)
    with pytest.raises(ValueError, match="GROUPS"):
        study.check_arms((study.Arm("x", "x", "x", "nowhere", {"baseline": "none"}),))
    with pytest.raises(ValueError, match="without a baseline"):
        study.check_arms((study.Arm("x", "x", "x", "variants", {}),))
    with pytest.raises(KeyError, match="no group"):
        study.arms("nowhere")
    with pytest.raises(KeyError, match="no arm"):
        study.run_arms("b", TINY, [25.0])


def fake_runs(test_returns):
    return [TrainResult(steps=40, seconds=1.0, returns=[1.0, 2.0], lengths=[10, 30], test_returns=[t],
                        stochastic_test_returns=[t / 2], extras={"grad_norms": [1.0, 3.0]}) for t in test_returns]


def test_summaries_and_the_course_columns():
    s = study.summarise(fake_runs([10.0, 20.0, 30.0]))
    assert {k: s[k] for k in ("mean", "std", "n", "min", "max", "median")} == {
        "mean": 20.0, "std": 10.0, "n": 3, "min": 10.0, "max": 30.0, "median": 20.0}
    # three seeds: the widest interval [min, max], which covers the median 75 % of the time; no IQM
    assert (s["median CI low"], s["median CI high"], s["median CI coverage"]) == (10.0, 30.0, 0.75)
    assert "iqm" not in s and s["stochastic median"] == 10.0
    s = study.summarise(fake_runs([500.0, 500.0, 20.0, 499.0]))
    assert s["seeds at 500"] == 2 and (s["share at 500 CI low"], s["share at 500 CI high"]) == stats.share_ci(2, 4)
    # ten seeds, one far out: the IQM averages the middle 6 and does not move with it
    ten = [float(v) for v in range(10)]
    s, far = study.summarise(fake_runs(ten)), study.summarise(fake_runs(ten[:-1] + [1000.0]))
    assert s["iqm seeds"] == 6 and s["iqm"] == pytest.approx(4.5) == far["iqm"] and far["mean"] > 90
    assert (s["median CI low"], s["median CI high"], s["median CI coverage"]) == stats.median_ci(ten)
    results = {v: fake_runs([1.0, 3.0]) for v in study.VARIANTS}
    rows = study.test_rewards_rows(results, before=fake_runs([0.0, 2.0]))
    assert [r["variant"] for r in rows] == [study.UNTRAINED_LABEL, *study.VARIANTS.values()]
    assert rows[2]["course report (1000 ep)"] == "205.95" and rows[4]["course report (1000 ep)"] == "-"
    assert rows[0]["course report (1000 ep)"] == "-" and rows[0]["mean"] == 1.0
    assert all(r["n"] == 2 and r["mean"] == 2.0 for r in rows[1:])
    assert set(study.SUMMARY_COLUMNS) - {"iqm", "iqm seeds"} <= rows[0].keys()


def test_the_lr_rows_name_each_variants_best_rate_and_whether_it_is_bracketed():
    medians = {"none": (1, 5, 3, 2), "constant": (1, 2, 3, 4), "normalised": (9, 5, 3, 2), "value": (1, 5, 5, 2)}
    sweep = {v: {lr: fake_runs([m, m]) for lr, m in zip(study.LRS, ms, strict=True)} for v, ms in medians.items()}
    best = study.best_lrs(sweep)
    assert best == {"none": (1e-3, True), "constant": (2e-2, False), "normalised": (3e-4, False),
                    "value": (1e-3, True)}  # a tie: the smaller rate
    rows = study.lr_sweep_rows(sweep)
    assert len(rows) == 16 and rows[0]["median grad norm"] == 2.0 and rows[0]["arm"] == study.lr_arm("none", 3e-4)
    assert {r["best lr inside the grid"] for r in rows if r["variant"] == study.VARIANTS["constant"]} == {"no"}


def test_the_b_pick_is_the_best_other_b_by_the_median():
    sweep = {0.0: fake_runs([5, 5]), 10.0: fake_runs([9, 1]), 20.0: fake_runs([50, 50]), 30.0: fake_runs([20, 30]),
             40.0: fake_runs([25, 25])}
    assert study.b_pick(sweep) == 30.0  # b = 20 itself is never the pick: it is what the pick is judged against
    sweep[10.0] = fake_runs([25, 25])
    assert study.b_pick(sweep) == 10.0  # 10, 30 and 40 tie at 25: 10 and 30 are nearer 20, and 10 is the smaller
    sweep[10.0] = fake_runs([24, 24])
    assert study.b_pick(sweep) == 30.0
    rows = study.baseline_sweep_rows(sweep)
    assert [r["picked for the fresh seeds"] for r in rows] == ["no", "no", "no", "yes", "no"]
    with pytest.raises(ValueError, match="other than"):
        study.b_pick({20.0: fake_runs([1.0])})


def test_seed_rows_are_long_and_the_two_halves():
    runs = fake_runs([10.0, 20.0, 30.0, 100.0, 50.0])
    rows = study.seed_rows({"x": runs, "y": fake_runs([1.0] * 5)}, (3, 4, 5, 6, 7), extra=study.grad_norm)
    assert [(r["arm"], r["seed"]) for r in rows[:2]] == [("x", 3), ("x", 4)] and len(rows) == 10
    assert rows[3] == {"arm": "x", "seed": 6, "test reward": 100.0, "stochastic test reward": 50.0,
                       "median grad norm": 2.0}
    with pytest.raises(ValueError, match="seeds"):
        study.seed_rows({"x": runs}, (0, 1))
    # five seeds: the first half is the first two (as section 5's cell splits them), the second the other three
    assert study.halves(runs) == {study.HALVES[0]: 15.0, study.HALVES[1]: 60.0}
    with pytest.raises(ValueError, match="2 seeds"):
        study.halves(fake_runs([1.0]))


def test_paired_comparison_is_the_exact_sign_flip_test():
    # five seeds all ahead: the most extreme of the 2^5 sign patterns, on both sides
    c = study.paired_comparison([2, 3, 4, 5, 6], [1, 1, 1, 1, 1])
    assert (c["seeds"], c["first ahead"], c["ties"], c["median difference"]) == (5, 5, 0, 3.0)
    assert c["p"] == pytest.approx(2 / 32)
    # the same seeds the other way round: the same p, nobody ahead
    c = study.paired_comparison([1, 1, 1, 1, 1], [2, 3, 4, 5, 6])
    assert c["first ahead"] == 0 and c["p"] == pytest.approx(2 / 32)
    c = study.paired_comparison([2, 0, 4, 5, 7], [1, 2, 1, 1, 7])
    assert (c["first ahead"], c["ties"]) == (3, 1) and c["p"] == stats.sign_flip_p([1, -2, 3, 4, 0])
    assert study.paired_comparison([1.0, 2.0], [1.0, 2.0])["p"] == 1.0  # every seed tied
    # paired, not unpaired: one arm ahead on every seed by a little, with a large spread between the seeds
    x = np.array([10.0, 200.0, 30.0, 400.0, 50.0, 160.0])
    paired, (_, p_unpaired) = study.paired_comparison(x + 1, x), study.superiority(x + 1, x)
    assert paired["p"] == pytest.approx(2 / 64) and p_unpaired > 0.5
    with pytest.raises(ValueError, match="same seeds"):
        study.paired_comparison([1.0, 2.0], [1.0])


def test_comparison_rows_are_paired_and_holm_corrected_over_the_family():
    results = {v: fake_runs(t) for v, t in zip(study.VARIANTS, ([1, 2, 3], [4, 5, 6], [2, 6, 1], [9, 8, 7]),
                                                 strict=True)}
    rows = study.variant_pair_rows(results)
    assert [r["comparison"] for r in rows] == [f"{study.VARIANTS[x]} vs {study.VARIANTS[y]}" for x, y in study.PAIRS]
    first = rows[0]  # (b) [4, 5, 6] against (c) [2, 6, 1]
    assert first["seeds where the first is ahead"] == 2 and first["n seeds"] == 3
    assert first["design"] == study.PAIRED_DESIGN and "Mann-Whitney" not in " ".join(first)
    grid = {key: fake_runs([float(i), float(i + 1)]) for i, key in enumerate(study.CENTRE_SCALE)}
    rows = study.grid_pair_rows(grid)
    assert len(rows) == len(study.GRID_PAIRS) + 2
    pooled = rows[-1]  # unscaled (cells 0, 2, 4) against / std G (1, 3, 5): behind on both seeds
    assert pooled["seeds where the first is ahead"] == 0 and pooled["tied seeds"] == 0
    choice = {20.0: fake_runs([1.0, 2.0]), 30.0: fake_runs([3.0, 1.0])}
    row = study.b_choice_row(choice, (30, 31))
    assert row["comparison"] == "b = 30 (the b sweep's pick) vs b = 20" and row["seeds"] == "30-31"
    corrected = study.with_holm(rows)
    assert [r["Holm p (over the family)"] for r in corrected] == stats.holm([r["sign-flip p (paired)"]
                                                                           for r in rows])
    assert all(r["Holm p (over the family)"] >= r["sign-flip p (paired)"] for r in corrected)
    assert corrected[0]["family"].endswith(f"{len(rows)} tests")
    assert set(study.PAIR_COLUMNS) <= corrected[0].keys()


def test_own_baseline_takes_a_choice_and_says_what_is_wrong():
    with pytest.raises(ValueError, match="only"):
        study.own_baseline({"baseline": "constant", "lr": 1.0})
    with pytest.raises(ValueError, match="needs a"):
        study.own_baseline({"baseline_value": 30.0})
    with pytest.raises(ValueError, match="number"):
        study.own_baseline({"baseline": "constant", "baseline_value": "30"})
    with pytest.raises(ValueError, match="baseline must be one of"):
        study.own_baseline({"baseline": "median"})


def test_own_baseline_rows_compare_on_the_same_seeds():
    yours, reference = fake_runs([30.0, 10.0, 50.0]), fake_runs([20.0, 20.0, 20.0])
    rows = study.own_baseline_rows(yours, reference)
    assert [r["arm"] for r in rows] == ["your baseline", "(b) constant b = 20"]
    assert rows[0]["median"] == 30.0 and rows[0]["mean"] == 30.0 and rows[0]["seeds ahead of (b)"] == 2
    assert rows[0]["paired p (sign-flip)"] == study.paired_comparison([30, 10, 50], [20, 20, 20])["p"]
    assert rows[1]["seeds ahead of (b)"] == "-"
    seeds = study.own_seed_rows(yours, reference, seeds=(5, 6, 7))
    assert [(r["arm"], r["seed"], r["test reward"]) for r in seeds[:2]] == [("your baseline", 5, 30.0),
                                                                          ("your baseline", 6, 10.0)]


def test_the_test_axis_names_the_episodes_the_runs_were_tested_on():
    assert study.test_axis_label(fake_runs([1.0, 2.0])) == "test reward (1 deterministic episode)"
    runs = [TrainResult(steps=1, seconds=1.0, returns=[1.0], lengths=[1], test_returns=[5.0] * 20)]
    assert study.test_axis_label(runs) == "test reward (20 deterministic episodes)"
    with pytest.raises(ValueError, match="different numbers"):
        study.test_axis_label(runs + fake_runs([1.0]))


def test_notes_and_columns_read_the_committed_tables(monkeypatch):
    medians = (1.0, 4.0, 3.0, 2.0)  # (a), (b), (c), (d) in the committed table, at both rates
    full = [{"variant": study.VARIANTS[v], "lr": f"{lr:g}", "median": str(m), "mean": "0", "n": "5"}
            for lr in (5e-3, 2e-2) for v, m in zip(study.VARIANTS, medians, strict=True)]
    monkeypatch.setattr(plotting, "read_full_run", lambda name: full)
    assert study.shown_columns("02_lr_sweep") == ["variant", "lr", "n", "median", "mean"]  # SHOWN's order
    with pytest.raises(KeyError, match="no shown columns"):
        study.shown_columns("02_nothing")
    same = {v: {5e-3: fake_runs([m, 10 * m, -5 * m])} for v, m in zip(study.VARIANTS, medians, strict=True)}
    (note,) = study.lr_sweep_fast_vs_full(same)  # the medians order them as the full run, the means do not
    assert "as the committed full run does" in note.data
    swapped = {v: {5e-3: fake_runs([m]), 2e-2: fake_runs([m])}
               for v, m in zip(study.VARIANTS, (1.0, 3.0, 4.0, 2.0), strict=True)}
    notes = study.lr_sweep_fast_vs_full(swapped)
    assert len(notes) == 2 and all("differently" in n.data for n in notes)
    assert "lr = 0.005" in notes[0].data and "(c) normalised returns > (b) constant b = 20" in notes[0].data
    assert "(b) constant b = 20 > (c)" not in notes[0].data  # the full run's order is for the student to read
    # a table whose rows name their cell in one column (``arm``, as the table writer adds it) reads the same
    cells = [(lr, v) for lr in (5e-3, 2e-2) for v in study.VARIANTS]  # the order of ``full``'s rows
    by_arm = [{**r, "arm": study.lr_arm(v, lr), "variant": "?"} for r, (lr, v) in zip(full, cells, strict=True)]
    monkeypatch.setattr(plotting, "read_full_run", lambda name: by_arm)
    assert "as the committed full run does" in study.lr_sweep_fast_vs_full(same)[0].data
    (absent,) = study.lr_sweep_fast_vs_full({v: {1e-3: fake_runs([1.0])} for v in study.VARIANTS})
    assert "no run at lr = 0.001" in absent.data  # a rate the committed run did not try
    monkeypatch.setattr(plotting, "read_full_run", lambda name: by_arm[1:])  # one variant's row is missing
    with pytest.raises(KeyError, match="no row"):
        study.lr_sweep_fast_vs_full(same)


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
    choice = study.b_choice()
    pick = study.b_pick(bs)
    assert list(choice) == [20.0, pick] and pick != 20.0
    assert all(len(runs) == len(TINY.pick_seeds) for runs in choice.values())
    assert choice[20.0] != bs[20.0]  # the same config on fresh seeds: other runs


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


@pytest.mark.parametrize("name", SUMMARY_TABLES)
def test_every_summary_table_is_its_per_seed_tables_summary(tiny_cache, name):
    rows, seeds = nb02.TABLES[name](), nb02.TABLES[f"{name}_seeds"]()
    key = KEY_COLUMN.get(name, "arm")
    assert [r[key] for r in rows] == list(dict.fromkeys(r["arm"] for r in seeds))  # the same arms, in order
    for r in rows:
        mine = [s for s in seeds if s["arm"] == r[key]]
        t = np.array([s["test reward"] for s in mine])
        assert all(isinstance(s["seed"], int) for s in mine) and len({s["seed"] for s in mine}) == len(mine) == r["n"]
        assert (r["median"], r["mean"], r["min"], r["max"]) == pytest.approx((np.median(t), t.mean(), t.min(),
                                                                              t.max()))
        assert (r["median CI low"], r["median CI high"], r["median CI coverage"]) == stats.median_ci(t)
        assert r["seeds at 500"] == int(np.sum(t >= 500))
        assert r["stochastic median"] == pytest.approx(np.median([s["stochastic test reward"] for s in mine]))
        assert ("iqm" in r) == (r["n"] >= study.IQM_SEEDS)
        if name == "02_test_rewards":
            half = len(t) // 2
            assert (r[study.HALVES[0]], r[study.HALVES[1]]) == pytest.approx((t[:half].mean(), t[half:].mean()))
        if name == "02_lr_sweep":
            norms = [s["median grad norm"] for s in mine]
            assert r["median grad norm"] == pytest.approx(np.median(norms))
    expected_seeds = {"02_lr_sweep": TINY.lr_seeds, "02_baseline_sweep": TINY.b_seeds,
                      "02_b_choice": TINY.pick_seeds, "02_own_baseline": study.OWN_SEEDS}.get(name, TINY.seeds)
    assert {s["seed"] for s in seeds} == set(expected_seeds)


def test_the_comparison_table(tiny_cache):
    rows = nb02.TABLES["02_seed_pairs"]()
    assert len(rows) == len(study.PAIRS) + len(study.GRID_PAIRS) + 2 + 1  # sections 5, 6.3 and 6.4
    assert len({r["comparison"] for r in rows}) == len(rows)  # a key for the prose and the notes
    assert all(r["n seeds"] == len(TINY.seeds) for r in rows)
    assert rows[-1]["seeds"] == f"{min(TINY.pick_seeds)}-{max(TINY.pick_seeds)}"
    adjusted = stats.holm([r["sign-flip p (paired)"] for r in rows])
    assert [r["Holm p (over the family)"] for r in rows] == adjusted
    own = nb02.TABLES["02_own_baseline"]()
    assert [r["arm"] for r in own] == ["worked example: b = 30", "(b) constant b = 20"]


def test_every_claim_evaluates_on_the_committed_tables():
    """Each claim of ``CLAIMS`` names arms, a metric and seeds its committed per-seed table has (strict: a missing
    arm or seed raises); whether it holds is what ``python -m helpers.report --claims`` prints."""
    from helpers import claims
    from helpers.config import REPO_ROOT

    assert study.CLAIMS and all(c.notebook == "02" for c in study.CLAIMS)
    tables = claims.read_tables([c.table for c in study.CLAIMS], REPO_ROOT / "figures")
    verdicts = claims.evaluate(study.CLAIMS, tables, strict=True)
    assert [v.claim for v in verdicts] == list(study.CLAIMS)
    assert all(v.test is not None and v.error is None for v in verdicts)
    assert all(v.test.ahead is not None for v in verdicts), "every claim of notebook 02 is paired"


def test_claims_are_the_per_seed_rows_of_the_seed_pairs_family():
    """Every claim compares two arms that one row of ``02_seed_pairs`` compares, the same way round (the prose reads
    the table's Holm family; the claims are its rows whose arms a per-seed table holds)."""
    rows = plotting.read_full_run("02_seed_pairs")
    compared = {r["comparison"] for r in rows}
    for c in study.CLAIMS:
        assert any(c.first in comp.split(" vs ")[0] and c.second in comp.split(" vs ")[1] for comp in compared), c
