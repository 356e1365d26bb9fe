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


def fake_run(steps, means, seconds=None, test=500.0, total=None):
    """A result with the fields the summaries read."""
    seconds = seconds if seconds is not None else [s / 1000 for s in steps]
    solved = next((i for i, m in enumerate(means) if m >= 475), None)
    ev = Evaluations(list(steps), list(seconds), list(means), [0.0] * len(means),
                     solved_step=None if solved is None else steps[solved],
                     solved_seconds=None if solved is None else seconds[solved])
    return TrainResult(steps=total or steps[-1], seconds=seconds[-1], evaluations=ev, test_returns=[test] * 4)


def test_report_registry_has_the_figures_and_tables():
    for name in ("05_ppo_sac_steps", "05_ppo_sac_seconds", "05_actor_critic_vs_reinforce", "05_time_to_solve"):
        assert name in nb05.FIGURES
    for name in ("05_comparison", "05_settings"):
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
    r = fake_run([0, 10, 20, 30, 40], [10, 480, 300, 490, 500])
    assert nb05.stayed_solved(r) == pytest.approx(3 / 4)
    assert math.isnan(nb05.stayed_solved(fake_run([0, 10], [10, 20])))
    np.testing.assert_allclose(nb05.value_at([r], 5), [245.0])
    assert math.isnan(nb05.value_at([r], 41)[0])


def test_catch_up_step():
    leader = [fake_run([0, 10, 20], [0, 300, 400]), fake_run([0, 10, 20], [0, 300, 400])]
    follower = [fake_run([0, 50, 100], [0, 200, 500])]
    step = nb05.catch_up_step(leader, follower)
    assert 83 < step < 84  # 400 is reached at x = 50 + 50 * 2/3 (on a 200-point grid)
    assert nb05.catch_up_step(leader, [fake_run([0, 100], [0, 100])]) is None


def test_comparison_rows_on_known_runs():
    results = {
        "sac_default": [fake_run([0, 10, 20], [0, 480, 490], test=490.0), fake_run([0, 10, 20], [0, 100, 200],
                                                                                  test=200.0)],
        "ac": [fake_run([0, 10, 20], [0, 480, 500])],
    }
    rows = nb05.comparison_rows(results)
    assert [r["method"] for r in rows] == [nb05.METHODS["ac"], nb05.METHODS["sac_default"]]  # METHODS order
    sac = rows[1]
    assert sac["seeds_solved"] == "1/2" and sac["steps_to_475_mean_solved_only"] == 10
    assert sac["test_mean"] == 345.0 and sac["test_min"] == 200.0
    assert sac["evals_still_solved"] == "100%"
    assert rows[0]["steps_to_475_std_solved_only"] == 0


def test_claims_evidence_names_the_numbers():
    ppo = [fake_run([0, 25, 50, 100], [20, 100, 480, 500], total=100), fake_run([0, 25, 50, 100],
                                                                                [20, 150, 400, 500], total=100)]
    sac = [fake_run([0, 10, 25], [20, 300, 450], seconds=[0, 50, 125], total=25)] * 2
    lines = nb05.claims_evidence({"ppo_default": ppo, "sac_default": sac})
    assert len(lines) == 3
    assert "450" in lines[1] and "steps" in lines[1]
    assert "SAC after 25 steps" in lines[2]


def test_figures_draw_on_known_runs():
    runs = [fake_run([0, 10, 20], [0, 480, 490]), fake_run([0, 10, 20], [0, 300, 400])]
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
    assert rf.total_steps == ac.total_steps == b.ac_steps
    assert rf.episodes >= rf.total_steps  # the episode cap never binds before the env-step budget
    assert rf.test_episodes == ac.test_episodes
    # the baseline's network is the critic's: ValueBaseline's default hidden size is critic_hidden
    assert ValueBaseline().net[0].out_features == ac.critic_hidden
    # what is left is the advantage: the course template's settings are all replaced
    template = ReinforceConfig()
    for name in ("gamma", "lr", "policy_kwargs", "baseline"):
        assert getattr(rf, name) != getattr(template, name), name
    assert nb05.ReinforceEval(rf, b.eval_every).to_dict()["reinforce"]["total_steps"] == b.ac_steps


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
    assert len(rows) == 2 and all(r["default"] == r["tuned"] for r in rows)


def test_comparison_columns_are_helpers_stats_and_not_the_survivors_mean():
    # two seeds solve fast (10 and 20 steps), three never do within 1000 steps: the survivors' mean says 15,
    # while the Kaplan-Meier median with the three censored at their budgets is "not by half"
    fast = [fake_run([0, 10, 1000], [0, 480, 490], test=490.0), fake_run([0, 20, 1000], [0, 480, 500], test=480.0)]
    slow = [fake_run([0, 500, 1000], [0, 100, 200], test=t) for t in (9.0, 9.0, 292.0)]
    rows = nb05.comparison_rows({"ppo_default": fast + slow})
    row = rows[0]
    tests = [490.0, 480.0, 9.0, 9.0, 292.0]
    want = stats.summarise(tests)
    assert row["test_median"] == round(want["median"], 1) == 292.0
    assert row["test_iqm"] == round(want["iqm"], 1)
    assert (row["test_iqm_ci95_low"], row["test_iqm_ci95_high"]) == (round(want["iqm_lo"], 1),
                                                                     round(want["iqm_hi"], 1))
    assert row["test_per_seed"] == "490.0 480.0 9.0 9.0 292.0"
    assert row["steps_to_475_mean_solved_only"] == 15  # the survivors' mean: misleading
    km = stats.time_to_threshold([10, 20, None, None, None], [1000] * 5)
    assert km["median"] is None and row["steps_to_475_km_median"] == "not by half"
    assert row["seeds_solved"] == "2/5"
    # three of five solved: the median is the third solved time, each unsolved seed censored at its own budget
    runs = fast + [fake_run([0, 30, 400], [0, 480, 480]), fake_run([0, 500], [0, 10], total=600),
                   fake_run([0, 900], [0, 10])]
    row = nb05.comparison_rows({"ppo_default": runs})[0]
    want = stats.time_to_threshold([10, 20, 30, None, None], [1000, 1000, 400, 600, 900])
    assert row["steps_to_475_km_median"] == round(want["median"]) == 30
    secs = stats.time_to_threshold([r.solved_seconds for r in runs], [r.seconds for r in runs])
    assert row["seconds_to_475_km_median"] == round(secs["median"], 1)


def test_returns_at_rows_give_median_and_iqr():
    runs = [fake_run([0, 100], [0, v]) for v in (0.0, 100.0, 200.0, 300.0, 1000.0)]
    row = nb05.returns_at_rows({"ppo_default": runs}, steps=[100], seconds=[0.05, 0.2])[0]
    assert row["at 0k steps"] == "200.0 [100.0, 300.0]"  # 100 // 1000 == 0
    assert row["at 0.2 s"] == "n/a"  # past the runs' end
    assert row["at 0.05 s"] == "100.0 [50.0, 150.0]"
    assert nb05.median_iqr([1.0, float("nan")]) == "n/a"


def test_time_to_solve_marks_each_unsolved_seed_at_its_own_budget():
    results = {
        "ppo_default": [fake_run([0, 10, 80], [0, 480, 490]), fake_run([0, 40, 80], [0, 100, 200])],
        "sac_default": [fake_run([0, 5, 15], [0, 100, 200], seconds=[0, 50, 150]),
                        fake_run([0, 5, 16], [0, 100, 200], seconds=[0, 60, 170])],
    }
    fig = nb05.time_to_solve_figure(results)
    steps_ax, seconds_ax = fig.axes
    for ax, field in ((steps_ax, "steps"), (seconds_ax, "seconds")):
        marks = {c.get_gid(): c.get_offsets()[:, 1].tolist() for c in ax.collections if c.get_gid()}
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


def test_experiment_seeds_are_fresh_for_sb3(monkeypatch):
    from helpers.sb3.settings import TUNING

    tuned_on = {s for t in TUNING.values() for s in t.seeds}
    for mode in ("fast", "full"):
        monkeypatch.setenv("PG_MODE", mode)
        assert not set(nb05.EXPERIMENT_SEEDS) & (tuned_on | set(nb05.default_budget().sb3_seeds))


def test_experiment_rows_pair_by_seed():
    exp = nb05.Experiment("ppo", "n_steps", 256)

    def runs(tests):
        out = []
        for seed, t in zip((3, 4), tests, strict=True):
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


def test_time_to_solve_tick_labels_do_not_overlap():
    """Neighbouring tick labels, slanted and parallel, lie further apart across their direction than a line is high."""
    runs = [fake_run([0, 10, 20], [0, 480, 490])] * 2
    fig = nb05.time_to_solve_figure({k: runs for k in nb05.METHODS})
    fig.canvas.draw()
    for ax in fig.axes:
        labels = [t for t in ax.get_xticklabels() if t.get_text()]
        assert len(labels) == len(nb05.METHODS) and all("\n" not in t.get_text() for t in labels)
        angle = np.radians(labels[0].get_rotation())
        across = np.array([-np.sin(angle), np.cos(angle)])
        anchors = [ax.transData.transform((x, 0))[0] for x in ax.get_xticks()]
        line_height = labels[0].get_fontsize() * fig.dpi / 72 * 1.2
        gaps = [abs((b - a) * across[0]) for a, b in zip(anchors, anchors[1:], strict=False)]
        assert min(gaps) > line_height, (min(gaps), line_height)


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
