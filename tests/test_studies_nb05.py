"""Notebook 05's study helpers: the REINFORCE evaluation wrapper, the SB3 job, and the summaries on known data."""

from __future__ import annotations

import json
import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from helpers import sb3  # noqa: E402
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
    assert sac["seeds_solved"] == "1/2" and sac["steps_to_475_mean"] == 10
    assert sac["test_mean"] == 345.0 and sac["test_min"] == 200.0
    assert sac["evals_still_solved"] == "100%"
    assert rows[0]["steps_to_475_std"] == 0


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
