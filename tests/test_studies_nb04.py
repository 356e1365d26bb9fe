"""Notebook 04's study: its arms, the off-policy trainer, the per-seed and summary tables, the own experiment."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from helpers import stats
from helpers.reinforce import train
from helpers.results import TrainResult
from helpers.studies import nb04


def test_first_episode_entropies_are_those_of_the_studys_runs():
    """The entropy of one episode's run is the first episode's of a longer run of the same seed (before any update)."""
    start = nb04.first_episode_entropies(temperatures=(0.1, 10.0), seeds=(0, 1))
    longer = dataclasses.replace(nb04.config(temperature=0.1), episodes=3, test_episodes=0)
    assert start[0.1][1] == nb04.trained_entropy(train(longer, 1))[0]
    assert all(0.0 <= h <= nb04.LN2 + 1e-9 for values in start.values() for h in values)
    assert min(start[10.0]) > max(start[0.1])  # hot starts near uniform, a cold start lower


# ------------------------------------------------------------------ the arms, named once
def test_the_arms_table_derives_groups_labels_and_jobs():
    assert nb04.labels() == [a.label for a in nb04.ARMS] and len(set(nb04.labels())) == len(nb04.ARMS)
    assert nb04.temperature_labels() == ["softmax, T = 0.1", "softmax, T = 1", "softmax, T = 10"]
    assert nb04.comparison_labels()[0] == nb04.SOFTMAX_T1
    assert all(k.startswith("eps-greedy") for k in nb04.comparison_labels()[1:])
    assert nb04.TEMPERATURES == (0.1, 1.0, 10.0) and nb04.epsilons() == [0.05, 0.2]
    jobs = nb04.jobs(nb04.FULL)
    assert list(jobs) == nb04.labels()
    assert {k: j.correction for k, j in jobs.items() if j.correction} == {
        "eps-greedy, eps = 0.05, rho-weighted": "importance", "eps-greedy, eps = 0.2, rho-weighted": "importance",
        "eps-greedy, eps = 0.2, uncorrected": "none"}
    assert all(j.config.episodes == 500 and j.config.test_episodes == 100 for j in jobs.values())
    assert len({str(j.to_dict()) for j in jobs.values()}) == len(jobs)  # every arm its own cache key
    with pytest.raises(KeyError, match="no group"):
        nb04.labels("epsilons")


def test_check_arms_refuses_a_label_twice_an_unknown_group_or_no_reference():
    a = nb04.ARMS[0]
    with pytest.raises(ValueError, match="same label"):
        nb04.check_arms((a, dataclasses.replace(a, short="other")))
    with pytest.raises(ValueError, match="GROUPS does not have"):
        nb04.check_arms((dataclasses.replace(a, groups=("colder",)),))
    with pytest.raises(ValueError, match="reference"):
        nb04.check_arms((a,))


@pytest.mark.parametrize("kwargs, words", [
    ({"config": nb04.config("egreedy", epsilon=0.1)}, "needs a correction"),
    ({"config": nb04.config(), "correction": "importance"}, "needs a correction, and only it"),
    ({"config": nb04.config("egreedy", epsilon=0.1), "correction": "clip"}, "correction must be"),
    ({"config": nb04.config(), "probe_episodes": 5}, "probe_episodes"),
])
def test_a_job_refuses_what_it_cannot_run(kwargs, words):
    with pytest.raises(ValueError, match=words):
        nb04.Job(**kwargs)


# ------------------------------------------------------------------ the off-policy trainer
def test_off_policy_trainer_without_rho_is_train_itself():
    """With rho = 1 the importance-weighted loop is helpers.reinforce.train on the same config: the same episodes,
    the same gradient norms (to float32 rounding), the same test. The two loops cannot drift apart."""
    cfg = dataclasses.replace(nb04.config("egreedy", epsilon=0.2), episodes=6, test_episodes=2)
    plain = train(cfg, 3)
    ours, policy = nb04.train_off_policy(cfg, 3, "none")
    assert ours.returns == plain.returns and ours.test_returns == plain.test_returns
    assert ours.stochastic_test_returns == plain.stochastic_test_returns
    np.testing.assert_allclose(ours.extras["grad_norms"], plain.extras["grad_norms"], rtol=1e-5)
    assert ours.extras.keys() == plain.extras.keys() and ours.steps == plain.steps
    assert policy.epsilon == 0.2


def test_off_policy_trainer_multiplies_rho_into_the_weights(monkeypatch):
    """correction='importance' hands the loss rho_t = pi(a_t|s_t) / b(a_t|s_t) (within its bounds, not all 1),
    'none' hands it ones; and the two updates differ."""
    seen = []
    loss = nb04.D.importance_weighted_loss

    def spy(log_probs, weights, rho):
        seen.append(rho.clone())
        return loss(log_probs, weights, rho)

    monkeypatch.setattr(nb04.D, "importance_weighted_loss", spy)
    cfg = dataclasses.replace(nb04.config("egreedy", epsilon=0.2), episodes=4, test_episodes=0)
    weighted, _ = nb04.train_off_policy(cfg, 1, "importance")
    rho = [r.clone() for r in seen]
    seen.clear()
    plain, _ = nb04.train_off_policy(cfg, 1, "none")
    assert all(bool((r == 1).all()) for r in seen) and len(seen) == len(rho) == 4
    everything = np.concatenate([r.numpy() for r in rho])
    assert not np.allclose(everything, 1.0)
    assert everything.min() > 0 and everything.max() <= 1 / 0.1 + 1e-6  # pi / b <= 1 / (eps / |A|)
    assert weighted.extras["grad_norms"] != plain.extras["grad_norms"]


def test_off_policy_trainer_refuses_what_it_does_not_train():
    with pytest.raises(ValueError, match="epsilon-greedy"):
        nb04.train_off_policy(dataclasses.replace(nb04.config(), episodes=1), 0)
    with pytest.raises(ValueError, match="correction"):
        nb04.train_off_policy(nb04.config("egreedy", epsilon=0.1), 0, "clip")
    with pytest.raises(ValueError, match="critic"):
        nb04.train_off_policy(dataclasses.replace(nb04.config("egreedy", epsilon=0.1), baseline="value"), 0)


def test_run_job_records_the_whole_episode_ess_of_the_trained_policy():
    b = dataclasses.replace(nb04.FAST, episodes=3, test_episodes=1, probe_episodes=4)
    r = nb04.run_job(nb04.egreedy_job(0.2, "importance", b), 0)
    assert r.extras["probe_episodes"] == 4 and 1.0 - 1e-9 <= r.extras["whole_episode_ess"] <= 4.0 + 1e-9
    soft = nb04.run_job(nb04.softmax_job(1.0, b), 0)
    assert "whole_episode_ess" not in soft.extras and soft.returns == train(nb04.softmax_job(1.0, b).config, 0).returns


# ------------------------------------------------------------------ the tables
def _result(test: float, stochastic: float, returns: list[float], entropy: list[float],
            egreedy: bool = False) -> TrainResult:
    extras: dict = {"entropy": [0.3] * len(returns) if egreedy else entropy}
    if egreedy:
        extras |= {"softmax_entropy": entropy, "rho_ess_share": [0.5] * (len(returns) - 1) + [0.9],
                   "exploratory_rho_share": [0.4] * len(returns), "whole_episode_ess": 2.5, "probe_episodes": 7}
    return TrainResult(steps=int(sum(returns)), seconds=1.0, returns=returns, lengths=[int(x) for x in returns],
                       test_returns=[test], stochastic_test_returns=[stochastic], extras=extras)


def test_seed_rows_hold_every_seeds_values():
    results = {"softmax, T = 1": [_result(500.0, 480.0, [10, 20, 30], [0.69, 0.6, 0.5]),
                                  _result(9.4, 9.0, [10, 9, 9], [0.68, 0.1, 0.0])],
               "eps-greedy, eps = 0.2, rho-weighted": [_result(120.0, 100.0, [10, 50, 70], [0.66, 0.6, 0.6], True),
                                                       _result(40.0, 30.0, [10, 20, 20], [0.67, 0.65, 0.6], True)]}
    rows = nb04.seed_rows(results, seeds=(4, 7))
    assert [(r["arm"], r["seed"]) for r in rows] == [("softmax, T = 1", 4), ("softmax, T = 1", 7),
                                                     ("eps-greedy, eps = 0.2, rho-weighted", 4),
                                                     ("eps-greedy, eps = 0.2, rho-weighted", 7)]
    w = nb04.window()
    first = rows[0]
    assert first["test reward"] == 500.0 and first["stochastic test reward"] == 480.0 and first["at 500"] == 1
    assert rows[1]["at 500"] == 0
    assert first["entropy of pi, first episode (nats)"] == 0.69
    assert first[f"training return, last {w} ep."] == pytest.approx(np.mean([10, 20, 30][-w:]))
    assert "whole-episode ESS" not in first
    eg = rows[2]
    assert eg["entropy of pi, first episode (nats)"] == 0.66  # the softmax's, not the behaviour's 0.3
    assert eg["whole-episode ESS"] == 2.5 and eg["probe episodes"] == 7
    assert eg[f"ESS share of rho, last {w} ep."] == pytest.approx(np.mean(([0.5, 0.5, 0.9])[-w:]))
    with pytest.raises(ValueError):
        nb04.seed_rows(results, seeds=(4,))  # one seed for two results


def test_summary_row_takes_its_intervals_from_helpers_stats():
    tests = [500.0, 500.0, 9.4, 300.0, 500.0, 120.0, 60.0]
    rs = [_result(t, t - 5, [10, 20], [0.6, 0.5]) for t in tests]
    row = nb04.summary_row("softmax, T = 1", rs, 2)
    low, high, coverage = stats.median_ci(tests)
    assert (row["median CI low"], row["median CI high"], row["median CI coverage"]) == (low, high, coverage)
    assert row["test reward median"] == 300.0 and row["n seeds"] == 7 and row["seeds at 500"] == 3
    assert (row["share at 500 CI low"], row["share at 500 CI high"]) == stats.share_ci(3, 7)
    assert row["stochastic test reward median"] == 295.0
    assert "whole-episode ESS median" not in row


# ------------------------------------------------------------------ the student's own experiment
def test_own_result_counts_every_seed_paired():
    own = nb04.OwnResult("softmax, T = 3", (5, 6, 7), (500.0, 120.0, 30.0), (500.0, 200.0, 10.0))
    assert own.differences == [0.0, -80.0, 20.0]
    assert [r["difference"] for r in own.rows()] == own.differences
    text = own.summary()
    assert "ahead on 1, behind on 1, tied on 1" in text
    assert "at 500: 1 of 3 against 1 of 3" in text
    assert f"p = {stats.sign_flip_p(own.differences):.3f}" in text and "2 / 2^3 = 0.2500" in text


@pytest.mark.parametrize("kwargs, words", [({}, "either a temperature or an epsilon"),
                                           ({"temperature": 1.0, "epsilon": 0.1}, "either a temperature"),
                                           ({"temperature": 0.0}, "temperature must be > 0"),
                                           ({"epsilon": 1.5}, "epsilon must be in")])
def test_own_job_refuses_an_unclear_choice(kwargs, words):
    with pytest.raises(ValueError, match=words):
        nb04.own_job(**kwargs)


def test_own_job_is_the_chosen_arm_at_the_own_budget():
    mine = nb04.own_job(epsilon=0.1, b=nb04.FULL)
    assert mine.correction == "importance" and mine.config.policy_kwargs["epsilon"] == 0.1
    assert mine.config.episodes == nb04.FULL.own_episodes and mine.probe_episodes == 0
    assert nb04.own_job(temperature=3.0, b=nb04.FAST).config.policy_kwargs["temperature"] == 3.0


def test_own_seeds_are_not_the_studys():
    for b in (nb04.FAST, nb04.FULL):
        assert not set(b.own_seeds) & set(nb04.FULL_RUN_SEEDS) and not set(b.own_seeds) & set(b.seeds)


# ------------------------------------------------------------------ figures
def _fake_study(n_seeds: int = 3, episodes: int = 60) -> dict[str, list[TrainResult]]:
    rng = np.random.default_rng(0)
    out = {}
    for a in nb04.ARMS:
        egreedy = a.label.startswith("eps-greedy")
        out[a.label] = [_result(float(rng.uniform(9, 500)), 100.0, list(rng.uniform(10, 500, episodes)),
                                list(rng.uniform(0, 0.69, episodes)), egreedy) for _ in range(n_seeds)]
    return out


@pytest.mark.parametrize("draw", [nb04.figure_entropy, nb04.figure_softmax_vs_egreedy])
def test_the_legends_sit_below_the_panels_not_over_the_curves(draw):
    import matplotlib.pyplot as plt

    fig = draw(_fake_study())
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        assert all(ax.get_legend() is None for ax in fig.axes)
        (legend,) = fig.legends
        box = legend.get_window_extent(renderer)
        for ax in fig.axes:
            assert not box.overlaps(ax.get_window_extent(renderer)), ax.get_title()
    finally:
        plt.close(fig)


# ------------------------------------------------------------------ the prose's claims
def test_every_claim_evaluates_on_the_committed_tables():
    """Each claim of CLAIMS names arms of ARMS and a column of the per-seed table, and its paired test runs on the
    committed 04_discrete_seeds (every seed of both arms); what the verdict is, is the report's to print."""
    from helpers.claims import evaluate, read_tables
    from helpers.config import REPO_ROOT

    assert nb04.CLAIMS and all(c.notebook == "04" and c.design == "paired" for c in nb04.CLAIMS)
    assert {a for c in nb04.CLAIMS for a in (c.first, c.second)} <= set(nb04.labels())
    tables = read_tables([c.table for c in nb04.CLAIMS], REPO_ROOT / "figures")
    verdicts = evaluate(nb04.CLAIMS, tables, strict=True)
    n_seeds = len(nb04.FULL.seeds)
    for v in verdicts:
        assert v.test is not None and v.test.n_first == n_seeds, v.line()
        assert 0.0 < v.test.p <= v.p_adjusted <= 1.0, v.line()


def test_the_claims_read_columns_the_seed_rows_write():
    """A claim's metric is a column that seed_row writes for both of its arms (an epsilon-greedy metric only on
    epsilon-greedy arms), so a new full run's table can be checked too."""
    def columns(egreedy: bool) -> set[str]:
        result = _result(500.0, 480.0, [20.0] * 60, [0.6] * 60, egreedy=egreedy)
        return set(nb04.seed_row("any", 0, result, nb04.FULL.window))

    egreedy_arms = set(nb04.comparison_labels()[1:])
    for c in nb04.CLAIMS:
        assert c.metric in columns(egreedy={c.first, c.second} <= egreedy_arms), c.where
