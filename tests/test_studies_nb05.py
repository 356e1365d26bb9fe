"""Notebook 05's study helpers: the REINFORCE evaluation wrapper, the SB3 job, and the summaries on known data."""

from __future__ import annotations

import json
import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from helpers import sb3, stats  # noqa: E402
from helpers.actor_critic import ActorCriticConfig  # noqa: E402
from helpers.policies import ValueBaseline  # noqa: E402
from helpers.reinforce import ReinforceConfig  # noqa: E402
from helpers.results import Evaluations, TrainResult  # noqa: E402
from helpers.studies import nb05  # noqa: E402


def fake_run(steps, means, seconds=None, test=500.0, total=None, seed=0, stochastic=None):
    """A result with the fields the summaries read."""
    seconds = seconds if seconds is not None else [s / 1000 for s in steps]
    ev = Evaluations(list(steps), list(seconds), list(means), [0.0] * len(means))
    return TrainResult(steps=total or steps[-1], seconds=seconds[-1], evaluations=ev, test_returns=[test] * 4,
                       stochastic_test_returns=[test if stochastic is None else stochastic] * 4,
                       extras={"seed": seed})


def solved_run(at, total=100, seed=0, test=500.0):
    """Evaluations every 10 steps, three in a row >= 475 from ``at`` (solved at at + 20), or never (``at`` None)."""
    steps = list(range(0, total + 1, 10))
    means = [480.0 if at is not None and s >= at else 100.0 for s in steps]
    return fake_run(steps, means, total=total, seed=seed, test=test)


def test_report_registry_has_the_figures_and_tables():
    for name in ("05_ppo_sac_steps", "05_ppo_sac_seconds", "05_actor_critic_vs_reinforce", "05_time_to_solve"):
        assert name in nb05.FIGURES
    for name in ("05_comparison", "05_settings", "05_comparison_seeds", "05_truncation_seeds", "05_tests"):
        assert name in nb05.TABLES


def test_reinforce_with_evaluation_keeps_the_training_and_adds_a_curve():
    cfg = ReinforceConfig(baseline="constant", episodes=6, test_episodes=2)
    job = nb05.ReinforceEval(cfg, eval_every=50, eval_episodes=1)
    out = nb05.train_reinforce(job, seed=2)
    assert TrainResult.from_dict(json.loads(json.dumps(out.to_dict()))) == out
    from helpers.reinforce import train

    plain = train(cfg, 2)
    assert out.returns == plain.returns and out.test_returns == plain.test_returns
    assert plain.evaluations is None and out.evaluations is not None
    assert out.evaluations.steps[0] == plain.lengths[0]  # after the first episode
    assert out.evaluations.steps[-1] == plain.steps  # and after the last
    assert out.extras["episode_end_steps"] == list(np.cumsum(plain.lengths))
    assert len(out.evaluations.mean) == len(out.evaluations.seconds) == len(out.evaluations.steps)
    assert out.extras["grad_norms"] == plain.extras["grad_norms"]


def test_sb3_job_key_holds_the_resolved_settings():
    job = nb05.SB3Job("sac", "tuned", 1000, 500)
    d = job.to_dict()
    assert d["config"]["learning_rate"] == sb3.get_config("sac", "tuned").learning_rate
    assert d["config"] != nb05.SB3Job("sac", "default", 1000, 500).to_dict()["config"]


def test_stayed_solved_and_value_at():
    r = fake_run([0, 10, 20, 30, 40, 50, 60], [10, 480, 480, 490, 300, 500, 500])
    assert nb05.stayed_solved(r) == pytest.approx(3 / 4)  # from the third pass in a row (step 30) on
    assert math.isnan(nb05.stayed_solved(fake_run([0, 10], [10, 20])))
    np.testing.assert_allclose(nb05.value_at([r], 5), [245.0])
    assert math.isnan(nb05.value_at([r], 61)[0])


def test_catch_up_step():
    leader = [fake_run([0, 10, 20], [0, 300, 400]), fake_run([0, 10, 20], [0, 300, 400])]
    follower = [fake_run([0, 50, 100], [0, 200, 500])]
    step = nb05.catch_up_step(leader, follower)
    assert 83 < step < 84  # 400 is reached at x = 50 + 50 * 2/3 (on a 200-point grid)
    assert nb05.catch_up_step(leader, [fake_run([0, 100], [0, 100])]) is None


def test_comparison_rows_on_known_runs():
    results = {
        "sac_default": [solved_run(10, test=490.0), solved_run(None, test=200.0, seed=1)],
        "ac": [solved_run(0)],
    }
    rows = nb05.comparison_rows(results)
    assert [r["method"] for r in rows] == [nb05.METHODS["ac"], nb05.METHODS["sac_default"]]  # ARMS order
    sac = rows[1]
    assert sac["seeds_solved"] == "1/2" and sac["seeds_at_500"] == "0/2"
    assert (sac["seeds_solved_ci_low"], sac["seeds_solved_ci_high"]) == tuple(round(v, 2) for v in stats.share_ci(1, 2))
    assert sac["test_mean"] == 345.0 and sac["test_min"] == 200.0
    assert sac["evals_still_solved"] == "100%"
    assert rows[0]["seeds_at_500"] == "1/1"
    assert not any("iqm" in c or "per_seed" in c for c in sac)  # no bootstrap, no slash-joined seeds


def test_claims_evidence_names_the_numbers():
    ppo = [fake_run([0, 25, 50, 100], [20, 100, 480, 500], total=100), fake_run([0, 25, 50, 100],
                                                                                [20, 150, 400, 500], total=100)]
    sac = [fake_run([0, 10, 25], [20, 300, 450], seconds=[0, 50, 125], total=25)] * 2
    lines = nb05.claims_evidence({"ppo_default": ppo, "sac_default": sac})
    assert len(lines) == 3
    assert "450" in lines[1] and "steps" in lines[1]
    assert "SAC after 25 steps" in lines[2]


def test_figures_draw_on_known_runs():
    runs = [solved_run(10), solved_run(None, seed=1)]
    results = {"ppo_default": runs, "sac_default": runs}
    for x in ("steps", "seconds"):
        fig = nb05.curves_figure(results, ["ppo_default", "sac_default"], x, "t", course=True)
        assert fig.axes[0].get_legend() is not None
    assert len(nb05.time_to_solve_figure(results).axes) == 2
    with pytest.raises(ValueError, match="steps"):
        nb05.curve(runs, "episodes")


def test_reinforce_ac_differs_from_the_actor_critic_only_in_the_documented_ways():
    b = nb05.default_budget()
    ac, rf = nb05.ac_config(b), nb05.reinforce_ac_config(b)
    assert ac.policy_kwargs == ActorCriticConfig().policy_kwargs and ac.gamma == ActorCriticConfig().gamma
    assert rf.baseline == "value"
    assert (rf.policy, rf.policy_kwargs) == (ac.policy, ac.policy_kwargs)
    assert rf.policy_kwargs == {"hidden": 64, "sigma2": 1.0, "init": "default", "learn_sigma": True}
    assert (rf.gamma, rf.lr, rf.value_lr) == (ac.gamma, ac.lr, ac.critic_lr) == (0.99, 1e-3, 5e-3)
    assert (rf.env_id, rf.env_kwargs, rf.wrappers) == (ac.env_id, ac.env_kwargs, ac.wrappers)
    assert rf.total_steps == ac.total_steps == b.steps["ac"]
    assert rf.episodes >= rf.total_steps  # the episode cap never binds before the env-step budget
    assert rf.test_episodes == ac.test_episodes
    # the baseline's network is the critic's: ValueBaseline's default hidden size is critic_hidden
    assert ValueBaseline().net[0].out_features == ac.critic_hidden
    # what is left is the advantage: the course template's settings are all replaced
    template = ReinforceConfig()
    for name in ("gamma", "lr", "policy_kwargs", "baseline"):
        assert getattr(rf, name) != getattr(template, name), name
    assert nb05.ReinforceEval(rf, b.eval_every).to_dict()["reinforce"]["total_steps"] == b.steps["ac"]


def test_reinforce_evaluation_ends_with_the_episode_that_reaches_total_steps():
    cfg = ReinforceConfig(baseline="value", episodes=10**6, total_steps=150, test_episodes=0)
    out = nb05.train_reinforce(nb05.ReinforceEval(cfg, eval_every=10**6, eval_episodes=1), seed=0)
    assert out.steps >= 150 and out.steps - out.lengths[-1] < 150
    assert out.evaluations.steps == [out.lengths[0], out.steps]  # the first episode, and the last one


@pytest.mark.parametrize("mode", ["fast", "full"])
def test_sb3_seeds_were_never_used_for_tuning(monkeypatch, mode):
    from helpers.sb3.settings import TUNING

    monkeypatch.setenv("PG_MODE", mode)
    b = nb05.default_budget()
    tuned_on = {s for t in TUNING.values() for s in t.seeds}
    assert tuned_on and b.sb3_seeds and not set(b.sb3_seeds) & tuned_on
    if mode == "full":
        assert b.sb3_seeds == (5, 6, 7, 8, 9)
    rows = [r for r in nb05.table_settings() if r["setting"] == "seeds (this study)"]
    assert len(rows) == 2  # each arm's own seeds: the first ones of the SB3 family (SAC's defaults: fewer)
    for r in rows:
        for kind in ("default", "tuned"):
            assert r[kind] == nb05.seed_list(nb05.seeds_of(f"{r['algo'].lower()}_{kind}", b))


def test_comparison_columns_are_helpers_stats_and_not_the_survivors_mean():
    # two seeds solve fast, three never do within 100 steps: the Kaplan-Meier median with the three censored at
    # their budgets is "not by half", where a mean over the two that did would say 25
    tests = [490.0, 480.0, 9.0, 9.0, 292.0]
    ats = (0, 10, None, None, None)
    runs = [solved_run(at, seed=i, test=t) for i, (at, t) in enumerate(zip(ats, tests, strict=True))]
    row = nb05.comparison_rows({"ppo_default": runs})[0]
    lo, hi, coverage = stats.median_ci(tests)
    assert row["test_median"] == 292.0
    assert (row["test_median_ci_low"], row["test_median_ci_high"]) == (9.0, 490.0) == (lo, hi)  # [min, max] at n = 5
    assert row["test_median_ci_coverage"] == 0.9375 == coverage
    km = stats.time_to_threshold([20, 30, None, None, None], [100] * 5)
    assert km["median"] is None and row["steps_to_solve_km_median"] == "not by half"
    assert row["seeds_solved"] == "2/5"
    # three of five solved: the median is the third solved time, each unsolved seed censored at its own budget
    runs = [solved_run(0), solved_run(10), solved_run(20, total=60), solved_run(None, total=70),
            solved_run(None, total=90)]
    row = nb05.comparison_rows({"ppo_default": runs})[0]
    want = stats.time_to_threshold([20, 30, 40, None, None], [100, 100, 60, 70, 90])
    assert row["steps_to_solve_km_median"] == round(want["median"]) == 40
    secs = stats.time_to_threshold([nb05.solved_seconds(r) for r in runs], [r.seconds for r in runs])
    assert row["seconds_to_solve_km_median"] == round(secs["median"], 1)


def test_returns_at_rows_give_median_and_iqr():
    runs = [fake_run([0, 100], [0, v]) for v in (0.0, 100.0, 200.0, 300.0, 1000.0)]
    row = nb05.returns_at_rows({"ppo_default": runs}, steps=[100], seconds=[0.05, 0.2])[0]
    assert row["at 0k steps"] == "200.0 [100.0, 300.0]"  # 100 // 1000 == 0
    assert row["at 0.2 s"] == "n/a"  # past the runs' end
    assert row["at 0.05 s"] == "100.0 [50.0, 150.0]"
    assert nb05.median_iqr([1.0, float("nan")]) == "n/a"


def test_time_to_solve_marks_each_unsolved_seed_at_its_own_budget():
    results = {
        "ppo_default": [solved_run(10, total=80), solved_run(None, total=80, seed=1)],
        "sac_default": [fake_run([0, 5, 15], [0, 100, 200], seconds=[0, 50, 150]),
                        fake_run([0, 5, 16], [0, 100, 200], seconds=[0, 60, 170], seed=1)],
    }
    fig = nb05.time_to_solve_figure(results)
    steps_ax, seconds_ax = fig.axes
    for ax, field in ((steps_ax, "steps"), (seconds_ax, "seconds")):
        marks = {c.get_gid(): c.get_offsets()[:, 0].tolist() for c in ax.collections if c.get_gid()}
        assert marks["censored:ppo_default"] == [getattr(results["ppo_default"][1], field)]
        assert marks["censored:sac_default"] == [getattr(r, field) for r in results["sac_default"]]
    assert "own budget" in fig.get_suptitle()
    with pytest.raises(ValueError, match="field"):
        nb05.budget_of(results["ppo_default"][0], "steps")


def test_claims_evidence_gives_evidence_not_the_verdict():
    """The verdict on each claim is the written question's: the printed evidence holds no "not tested" or
    "supported"."""
    ppo = [fake_run([0, 25, 50, 100], [20, 100, 480, 500], total=100)] * 2
    sac = [fake_run([0, 10, 25], [20, 300, 450], seconds=[0, 50, 125], total=25)] * 2
    text = " ".join(nb05.claims_evidence({"ppo_default": ppo, "sac_default": sac})).lower()
    for verdict in ("not tested", "cannot be observed", "supported", "contradict"):
        assert verdict not in text, verdict


def test_settings_table_says_how_many_seeds_then_which(monkeypatch):
    monkeypatch.setenv("PG_MODE", "fast")
    rows = [r for r in nb05.table_settings() if r["setting"] == "seeds (this study)"]
    assert rows[0]["default"] == "1 seed: 5"
    assert nb05.seed_list((5, 6, 7, 8, 9)) == "5 seeds: 5, 6, 7, 8, 9"


def test_sb3_job_without_overrides_keeps_its_key_and_with_them_resolves_them():
    plain = nb05.SB3Job("ppo", "default", 1000, 500)
    assert "overrides" not in plain.to_dict()
    changed = nb05.SB3Job("ppo", "default", 1000, 500, overrides=(("n_steps", 256),))
    assert changed.to_dict()["config"]["n_steps"] == 256 and plain.to_dict()["config"]["n_steps"] == 2048
    assert changed.to_dict() != plain.to_dict()


def test_experiment_rejects_a_default_value_and_an_unknown_setting():
    with pytest.raises(ValueError, match="default"):
        nb05.Experiment("ppo", "n_steps", 2048)
    with pytest.raises(ValueError, match="unknown"):
        nb05.Experiment("ppo", "n_step", 256)
    assert nb05.Experiment("sac", "tau", 0.02).label == "SAC, tau = 0.02"


def test_experiment_seeds_are_fresh(monkeypatch):
    """No other run of this notebook, and no tuning run, used the experiment's seeds; fast mode takes some of them."""
    from helpers.sb3.settings import TUNING

    tuned_on = {s for t in TUNING.values() for s in t.seeds}
    for mode in ("fast", "full"):
        monkeypatch.setenv("PG_MODE", mode)
        b = nb05.default_budget()
        assert not set(nb05.EXPERIMENT_SEEDS) & (tuned_on | set(b.sb3_seeds) | set(b.seeds))
        assert set(nb05.experiment_seeds()) <= set(nb05.EXPERIMENT_SEEDS)
    assert len(nb05.experiment_seeds()) == 5  # full mode, the last one set


def test_experiment_rows_pair_by_seed():
    exp = nb05.Experiment("ppo", "n_steps", 256)

    def runs(tests):
        out = []
        for seed, t in zip((50, 51), tests, strict=True):
            r = fake_run([0, 10], [0, 100], test=t)
            out.append(TrainResult(**{**r.__dict__, "extras": {"seed": seed}}))
        return out

    rows = nb05.experiment_rows(runs([100.0, 300.0]), runs([150.0, 250.0]), exp)
    assert [r["difference"] for r in rows[:2]] == [50.0, -50.0]
    assert rows[-1]["seeds ahead"] == "1/2" and rows[-1]["sign-flip p"] == 1.0
    with pytest.raises(ValueError, match="same seeds"):
        nb05.experiment_rows(runs([1.0, 2.0]), runs([1.0, 2.0])[::-1], exp)


def test_course_marks_beyond_a_short_run_are_noted_not_drawn():
    short = [fake_run([0, 1000, 2048], [20, 40, 60], total=2048)] * 2
    fig = nb05.curves_figure({"ppo_default": short}, ["ppo_default"], "steps", "t", course=True)
    ax = fig.axes[0]
    assert ax.get_xlim()[1] < 3000
    assert any("beyond this run" in t.get_text() for t in ax.texts)
    long = [fake_run([0, 40_000, 81_920], [20, 300, 500], total=81_920)] * 2
    ax = nb05.curves_figure({"ppo_default": long}, ["ppo_default"], "steps", "t", course=True).axes[0]
    assert ax.get_xlim()[1] >= 100_000 and not any("beyond this run" in t.get_text() for t in ax.texts)


def test_legend_of_the_curves_sits_outside_the_axes():
    runs = [fake_run([0, 10, 20], [0, 480, 490])] * 2
    fig = nb05.curves_figure({"ppo_default": runs}, ["ppo_default"], "seconds", "t")
    fig.canvas.draw()
    legend, axes = fig.axes[0].get_legend().get_window_extent(), fig.axes[0].get_window_extent()
    assert legend.x0 >= axes.x1


def test_time_to_solve_tick_labels_are_horizontal_apart_and_inside_the_figure():
    """Every arm's label is written horizontally, neighbouring labels further apart than a line is high, and none
    is cut at the figure's edge."""
    runs = [solved_run(10), solved_run(None, seed=1)]
    fig = nb05.time_to_solve_figure({k: runs for k in nb05.METHODS})
    fig.canvas.draw()
    ax = fig.axes[0]
    labels = [t for t in ax.get_yticklabels() if t.get_text()]
    assert len(labels) == len(nb05.METHODS) and all(t.get_rotation() == 0 for t in labels)
    boxes = [t.get_window_extent() for t in labels]
    assert all(b.x0 >= 0 for b in boxes)
    centres = sorted((b.y0 + b.y1) / 2 for b in boxes)
    line_height = labels[0].get_fontsize() * fig.dpi / 72 * 1.2
    assert min(np.diff(centres)) > line_height


def test_every_table_a_prompt_of_notebook_05_names_is_displayed():
    """A prompt or written question that names a committed table (05_truncation ...) has a cell that shows it with
    show_full_run_table, so the evidence it asks for is on the page in both modes."""
    import re

    import nbformat

    from helpers.config import REPO_ROOT

    nb = nbformat.read(REPO_ROOT / "notebooks" / "solutions" / "05_actor_critic.ipynb", as_version=4)
    prompts = " ".join(c.source for c in nb.cells if c.cell_type == "markdown"
                       and not (c.metadata.get("nbgrader") or {}).get("solution"))
    named = {n for n in re.findall(r"\b05_[a-z_]+\b", prompts) if n in nb05.TABLES}
    shown = set(re.findall(r'show_full_run_table\("(05_[a-z_]+)"', " ".join(
        c.source for c in nb.cells if c.cell_type == "code")))
    assert {"05_truncation", "05_comparison", "05_claims"} <= named
    assert named <= shown, f"named in a prompt but never displayed: {sorted(named - shown)}"


def test_experiment_runs_only_on_the_experiments_seeds():
    exp = nb05.Experiment("ppo", "n_steps", 256)
    for bad in ((), (5,), (3, 9)):
        with pytest.raises(ValueError, match="experiment's seeds"):
            nb05.experiment_runs(exp, seeds=bad)


def test_solved_needs_k_consecutive_evaluations():
    k = nb05.SOLVED_EVALUATIONS
    assert k == 3
    # passes at 10 and 20, a dip at 30, then three in a row from 40: solved at the third of them, 60
    r = fake_run([0, 10, 20, 30, 40, 50, 60, 70], [0, 480, 490, 300, 480, 480, 476, 480], seconds=list(range(8)))
    assert nb05.solved_at(r) == (60, 6.0)
    assert nb05.solved_at(r, k=1) == (10, 1.0)
    # two passes in a row at the end of the budget are not enough: censored
    assert nb05.solved_at(fake_run([0, 10, 20], [0, 480, 480])) is None
    assert nb05.solved_step(fake_run([0, 10, 20], [0, 480, 480])) is None


def test_run_probability_backs_the_choice_of_k():
    p = 0.38
    assert nb05.run_probability(p, 3, 3) == pytest.approx(p ** 3)
    assert nb05.run_probability(p, 1, 5) == pytest.approx(1 - (1 - p) ** 5)  # one of five: 0.91
    assert nb05.run_probability(p, 1, 5) == pytest.approx(0.91, abs=0.005)
    rng = np.random.default_rng(0)
    hits = rng.random((20_000, 10)) < p
    runs = np.array([any(all(row[i:i + 3]) for i in range(8)) for row in hits])
    assert nb05.run_probability(p, 3, 10) == pytest.approx(runs.mean(), abs=0.01)
    assert nb05.run_probability(p, 3, 10) < nb05.run_probability(p, 2, 10)
    with pytest.raises(ValueError, match="p="):
        nb05.run_probability(1.5, 3, 10)


def test_one_table_of_arms_gives_labels_orders_and_budgets(monkeypatch):
    assert list(nb05.METHODS) == [a.key for a in nb05.ARMS if a.compared]
    assert nb05.SB3_ORDER == [a.key for a in nb05.ARMS if a.sb3 is not None]
    assert set(nb05.SHORT) == {a.key for a in nb05.ARMS}
    for mode, i in (("fast", 0), ("full", 1)):
        monkeypatch.setenv("PG_MODE", mode)
        assert nb05.default_budget().steps == {a.key: a.steps[i] for a in nb05.ARMS}
    with pytest.raises(KeyError, match="no arm"):
        nb05.arm("ppo")


def test_every_arm_trains_for_env_steps_on_the_same_grid(monkeypatch):
    """No arm has a budget in episodes (which censors poor seeds early), and every arm is evaluated at the same
    env steps with the same number of episodes."""
    monkeypatch.setenv("PG_MODE", "full")
    b = nb05.default_budget()
    calls = []
    monkeypatch.setattr(nb05, "run", lambda fn, configs, seeds, **kw: calls.append((configs, seeds)) or
                        [[] for _ in configs])
    nb05.actor_critic(b), nb05.reinforce(b), nb05.sb3(b)
    jobs = [c for configs, _ in calls for c in configs]
    assert len(jobs) == 2 + 3 + 4
    for job in jobs:
        if isinstance(job, ActorCriticConfig):
            assert (job.total_steps, job.eval_every, job.eval_episodes) == (b.steps["ac"], b.eval_every, 10)
        elif isinstance(job, nb05.ReinforceEval):
            assert job.config.total_steps == 100_000 and job.config.episodes >= job.config.total_steps
            assert (job.eval_every, job.eval_episodes) == (b.eval_every, 10)
        else:
            assert (job.eval_every, job.n_eval_episodes, job.eval_envs) == (b.eval_every, 10, 10)
    # the truncation study has at least 10 paired seeds; SB3's seeds are among them
    assert len(calls[0][1]) >= 10 and set(b.sb3_seeds) <= set(b.seeds)


def test_seed_rows_are_long_and_censor_at_each_runs_budget():
    results = {"ac": [solved_run(0, seed=5, test=500.0), solved_run(None, total=70, seed=6, test=300.0)]}
    rows = nb05.seed_rows(results)
    label = nb05.METHODS["ac"]
    assert [(r["arm"], r["seed"], r["solved"]) for r in rows] == [(label, 5, 1), (label, 6, 0)]
    assert rows[0]["steps to solve"] == 20 and rows[1]["steps to solve"] == 70  # censored at its own budget
    assert rows[1]["test reward"] == 300.0 and "stochastic test reward" in rows[1]
    with pytest.raises(ValueError, match="seed"):
        no_seed = TrainResult(steps=10, seconds=1.0, evaluations=Evaluations([0], [0.0], [1.0], [0.0]))
        nb05.seed_rows({"ac": [no_seed]})


def test_family_rows_pair_test_rewards_and_logrank_the_censored_times():
    ten = range(5, 15)
    first = [solved_run(0, seed=s, test=500.0) for s in ten]
    second = [solved_run(None, seed=s, test=300.0 + s) for s in ten]
    rows = nb05.family_rows({"ac": first, "ac_fall": second},
                            [nb05.Comparison("ac", "ac_fall", "test reward"),
                             nb05.Comparison("ac", "ac_fall", "steps to solve")])
    reward, times = rows
    assert reward["first ahead"] == 10 and reward["p"] == float(f"{2 / 2**10:.3g}")
    assert "paired" in reward["design"] and "logrank" in times["design"] and "ignores" in times["design"]
    want = stats_logrank([20] * 10, [], [], [100] * 10)
    assert times["p"] == float(f"{want:.3g}") > 0 and times["first ahead"] == 10  # 3 significant digits, never 0
    raw = [2 / 2**10, want]
    assert [reward["Holm p"], times["Holm p"]] == [float(f"{p:.3g}") for p in stats.holm(raw)]
    assert reward["verdict"] == f"{nb05.METHODS['ac']} scores more"
    assert times["verdict"] == f"{nb05.METHODS['ac']} is solved sooner"
    # two seeds each way: not settled, whatever the direction
    few = nb05.family_rows({"ac": first[:2], "ac_fall": second[:2]}, [nb05.Comparison("ac", "ac_fall", "test reward")])
    assert few[0]["verdict"] == "not settled" and few[0]["p"] == 0.5


def stats_logrank(solved_a, censored_a, solved_b, censored_b):
    from scipy import stats as st

    return float(st.logrank(st.CensoredData(uncensored=solved_a, right=censored_a),
                            st.CensoredData(uncensored=solved_b, right=censored_b)).pvalue)


def test_family_rows_order_pairs_only_when_censoring_allows():
    a = [solved_run(50, seed=0), solved_run(None, total=30, seed=1), solved_run(None, seed=2)]
    b = [solved_run(None, total=100, seed=0), solved_run(10, seed=1), solved_run(None, seed=2)]
    # seed 0: a solved at 70, b not by its 100; seed 1: b solved at 30, when a stopped unsolved; seed 2: neither
    assert nb05._ordered_pairs(a, b, "solved_step") == (1, 1, 1)


def test_family_rows_with_one_shared_seed_do_not_test():
    rows = nb05.family_rows({"sac_tuned": [solved_run(0, seed=5, test=500.0)],
                             "ppo_tuned": [solved_run(None, seed=5, test=400.0)]},
                            [nb05.Comparison("sac_tuned", "ppo_tuned", "test reward")])
    assert rows[0]["p"] == 1.0 and rows[0]["first ahead"] == 1 and rows[0]["verdict"] == "not settled"


def test_legend_of_the_actor_critic_figure_sits_below_both_panels():
    runs = [solved_run(10), solved_run(None, seed=1)]
    fig = nb05.ac_vs_reinforce_figure({"ac": runs, "reinforce_ac": runs})
    fig.canvas.draw()
    (legend,) = fig.legends
    box = legend.get_window_extent()
    assert all(box.y1 <= ax.get_window_extent().y0 for ax in fig.axes)


def test_every_claim_evaluates_on_the_committed_tables_and_matches_the_family_of_tests():
    from pathlib import Path

    from helpers import claims

    folder = Path(__file__).resolve().parents[1] / "figures"
    verdicts = claims.check(nb05.CLAIMS, folder)
    assert [v.verdict for v in verdicts if v.verdict == claims.ERROR] == []
    assert len(nb05.CLAIMS) == len(nb05.COMPARISONS)  # the same family, so the same Holm adjustment
    truncation_labels = {"ac": "bootstrap", "ac_fall": "truncation as a fall"}  # 05_truncation_seeds' arms
    for claim, comp in zip(nb05.CLAIMS, nb05.COMPARISONS, strict=True):
        labels = truncation_labels if claim.table == "05_truncation_seeds" else {}
        assert claim.metric == comp.metric, claim.id
        assert {claim.first, claim.second} == {labels.get(k, nb05.arm(k).label) for k in (comp.first, comp.second)}
        assert claim.design == ("paired" if comp.metric == "test reward" else "censored")
