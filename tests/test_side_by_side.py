"""helpers.side_by_side: several REINFORCE runs at once with train's numbers, bit for bit; the runner's use of it."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import cast

import numpy as np
import pytest

from helpers import experiments
from helpers.envs import ContinuousCartPoleEnv, make
from helpers.experiments import Job, cache_path, run
from helpers.reinforce import BASELINES, ReinforceConfig, train
from helpers.results import TrainResult
from helpers.side_by_side import _Physics, batch_key, supports, train_many, train_seeds


def plain(result: TrainResult) -> dict:
    """A result as the cache holds it, but for its training seconds (a clock)."""
    d = json.loads(json.dumps(result.to_dict()))
    d.pop("seconds")
    return d


SHORT = ReinforceConfig(episodes=25, test_episodes=4)


@pytest.mark.parametrize("baseline", BASELINES)
def test_every_baseline_gives_trains_numbers_bit_for_bit(baseline: str):
    config = replace(SHORT, baseline=baseline)
    seeds = [0, 3, 11]
    assert [plain(r) for r in train_seeds(config, seeds)] == [plain(train(config, s)) for s in seeds]


def test_mixed_configs_any_width_and_a_row_handed_on_give_trains_numbers():
    """Runs of other baselines, rates, budgets and tests share the rows; a finished run's row goes to the next."""
    jobs = [(replace(SHORT, baseline="value", lr=0.01, episodes=12), 4), (replace(SHORT, baseline="constant",
                                                                                   baseline_value=30.0), 5),
            (replace(SHORT, total_steps=300, episodes=100, test_episodes=0), 6),
            (replace(SHORT, gamma=0.9, test_episodes=7), 7), (replace(SHORT, baseline="normalised"), 8)]
    want = [plain(train(config, seed)) for config, seed in jobs]
    for width in (1, 2, 32):
        assert [plain(r) for r in train_many(jobs, width=width)] == want, width


@pytest.mark.parametrize("bound", [None, 10.0])
def test_other_force_bounds_give_trains_numbers(bound):
    config = replace(SHORT, env_kwargs={"force_bound": bound}, policy_kwargs={"hidden": 16, "sigma2": 5.0})
    assert [plain(r) for r in train_seeds(config, [1, 2])] == [plain(train(config, s)) for s in (1, 2)]


def test_each_runs_seconds_is_its_share_of_the_clock():
    results = train_seeds(SHORT, [0, 1])
    steps = np.array([r.steps for r in results], dtype=float)
    seconds = np.array([r.seconds for r in results])
    assert (seconds > 0).all()
    assert seconds[0] / seconds[1] == pytest.approx(steps[0] / steps[1])


def test_which_configs_it_takes():
    assert supports(SHORT) and supports(replace(SHORT, baseline="value", env_kwargs={"force_bound": 10.0}))
    assert not supports(replace(SHORT, policy="tanh_gaussian", policy_kwargs={"bound": 1.0}))
    assert not supports(replace(SHORT, policy_kwargs={"hidden": 64, "sigma2": 5.0, "learn_sigma": True}))
    assert not supports(replace(SHORT, wrappers=(("action_penalty", {"coef": 0.1}),)))
    assert not supports(replace(SHORT, env_id="CartPole-v1", policy="softmax", policy_kwargs={}))
    assert not supports(replace(SHORT, env_kwargs={"force_bound": 1.0, "on_out_of_bound": "raise"}))
    assert not supports({"baseline": "none"})
    assert batch_key(SHORT) != batch_key(replace(SHORT, env_kwargs={"force_bound": 10.0}))


def test_bad_input_gets_a_clear_error():
    with pytest.raises(ValueError, match="use helpers.reinforce.train for this config"):
        train_many([(replace(SHORT, wrappers=(("action_penalty", {"coef": 0.1}),)), 0)])
    with pytest.raises(ValueError, match=r"same force bound and hidden size.*\(1\.0, 64\), \(10\.0, 64\)"):
        train_many([(SHORT, 0), (replace(SHORT, env_kwargs={"force_bound": 10.0}), 1)])
    with pytest.raises(ValueError, match="at least one"):
        train_many([])
    with pytest.raises(ValueError, match="width must be a positive integer"):
        train_seeds(SHORT, [0], width=0)
    with pytest.raises(ValueError, match="seed"):
        train_seeds(SHORT, [100])


def test_a_non_finite_force_is_refused_as_the_env_refuses_it():
    physics = _Physics(cast(ContinuousCartPoleEnv, make().unwrapped))
    with pytest.raises(ValueError, match="finite force in newtons, got nan"):
        physics.applied(np.array([0.5, np.nan]))
    env = make()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite force in newtons, got nan"):
        env.step(np.array([np.nan]))
    assert physics.applied(np.array([-3.0, 0.25, 2.0])).tolist() == [-1.0, 0.25, 1.0]


def test_the_step_is_the_envs_step(tmp_path: Path):
    """From the same states and forces, the array step gives the env's next states and ends, bit for bit."""
    rng = np.random.default_rng(0)
    env = make()
    physics = _Physics(cast(ContinuousCartPoleEnv, env.unwrapped))
    X = rng.uniform(-0.3, 0.3, size=(50, 4)) * np.array([10, 1, 1, 1])
    F = rng.uniform(-1, 1, size=50)
    new, ended = physics.step(X, F)
    for x, f, y, e in zip(X, F, new, ended, strict=True):
        env.reset(options={"state": x})
        obs, _, terminated, _, _ = env.step(np.array([f]))
        assert obs.tolist() == y.tolist() and terminated == e


# ------------------------------------------------------------------- the runner's use of it
def test_the_runner_computes_trains_jobs_side_by_side_under_trains_keys(tmp_path: Path, monkeypatch):
    calls: list[int] = []
    real = experiments._run_side_by_side

    def counted(jobs, *args):
        calls.append(len(jobs))
        return real(jobs, *args)

    monkeypatch.setattr(experiments, "_run_side_by_side", counted)
    configs = [SHORT, replace(SHORT, baseline="value")]
    got = run(train, configs, seeds=[0, 1, 2], root=tmp_path, n_jobs=1, progress=False, parse=TrainResult.from_dict)
    assert calls == [6], "the six runs in one group"
    for config, row in zip(configs, got, strict=True):
        for seed, result in zip([0, 1, 2], row, strict=True):
            assert plain(result) == plain(train(config, seed))
            assert cache_path(Job(train, config, seed), "runs", tmp_path).exists()
    assert not list(tmp_path.rglob("*.lock"))


def test_through_workers_each_worker_gets_a_group(tmp_path: Path):
    got = run(train, [SHORT], seeds=[0, 1, 2, 3], root=tmp_path, n_jobs=2, progress=False,
              parse=TrainResult.from_dict)
    assert [plain(r) for r in got[0]] == [plain(train(SHORT, s)) for s in range(4)]
    tasks = experiments._tasks([Job(train, SHORT, s) for s in range(4)], [0, 1, 2, 3], 2)
    assert tasks == [[0, 1], [2, 3]]


def test_groups_keep_other_jobs_alone_and_respect_their_size():
    jobs = [Job(train, SHORT, 0), Job(train, replace(SHORT, policy="beta", policy_kwargs={"bound": 1.0}), 0),
            Job(train, SHORT, 1), Job(train, replace(SHORT, env_kwargs={"force_bound": 10.0}), 0),
            Job(train, SHORT, 2)]
    assert experiments._tasks(jobs, [0, 1, 2, 3, 4], 2) == [[0, 2], [1], [3], [4]]
    assert experiments._tasks(jobs, [0, 1, 2, 3, 4], 1) == [[0], [1], [2], [3], [4]]
