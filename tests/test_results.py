"""helpers.results: the one record every trainer returns, its JSON round trip and its checks."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from helpers.actor_critic import ActorCriticConfig
from helpers.actor_critic import train as train_actor_critic
from helpers.reinforce import ReinforceConfig
from helpers.reinforce import train as train_reinforce
from helpers.results import Evaluations, TrainResult


def full_result() -> TrainResult:
    ev = Evaluations(steps=[0, 100, 200], seconds=[0.0, 0.5, 1.25], mean=[20.0, 480.0, 500.0], std=[1.0, 2.5, 0.0],
                     solved_step=100, solved_seconds=0.5)
    return TrainResult(steps=200, seconds=1.5, returns=[10.0, 30.5], lengths=[10, 31], evaluations=ev,
                       test_returns=[500.0, 490.0], extras={"grad_norms": [0.1, 0.2], "stop_reason": "budget",
                                                            "sigmas": [float("nan")], "config": {"net_arch": [64]}})


def test_round_trip_through_json():
    r = full_result()
    back = TrainResult.from_dict(json.loads(json.dumps(r.to_dict(), allow_nan=True)))
    assert isinstance(back.evaluations, Evaluations)
    assert math.isnan(back.extras.pop("sigmas")[0]) and math.isnan(r.extras.pop("sigmas")[0])
    assert back == r


def test_round_trip_without_evaluations_or_test():
    r = TrainResult(steps=3, seconds=0.01, returns=[3.0], lengths=[3])
    back = TrainResult.from_dict(json.loads(json.dumps(r.to_dict())))
    assert back == r and back.evaluations is None and back.solved_step is None and back.solved_seconds is None
    assert math.isnan(back.test_return)


def test_to_dict_is_plain_data_and_a_copy():
    r = full_result()
    d = r.to_dict()
    assert set(d) == {f.name for f in dataclasses.fields(TrainResult)}
    assert d["evaluations"] == {"steps": [0, 100, 200], "seconds": [0.0, 0.5, 1.25], "mean": [20.0, 480.0, 500.0],
                                "std": [1.0, 2.5, 0.0], "solved_step": 100, "solved_seconds": 0.5}
    d["returns"].append(1.0)
    d["extras"]["grad_norms"].append(1.0)
    assert r.returns == [10.0, 30.5] and r.extras["grad_norms"] == [0.1, 0.2]


def test_properties():
    r = full_result()
    assert r.test_return == 495.0
    assert (r.solved_step, r.solved_seconds) == (100, 0.5)


def test_from_dict_rejects_damaged_data():
    d = full_result().to_dict()
    with pytest.raises(ValueError, match="missing"):
        TrainResult.from_dict({k: v for k, v in d.items() if k != "returns"})
    with pytest.raises(ValueError, match="unknown"):
        TrainResult.from_dict({**d, "train_seconds": 1.0})
    with pytest.raises(ValueError, match="returns and lengths"):
        TrainResult.from_dict({**d, "lengths": [10]})
    with pytest.raises(ValueError, match="different lengths"):
        TrainResult.from_dict({**d, "evaluations": {**d["evaluations"], "std": [1.0]}})
    with pytest.raises(ValueError, match="missing"):
        TrainResult.from_dict({**d, "evaluations": {"steps": []}})
    with pytest.raises(ValueError, match="extras"):
        TrainResult.from_dict({**d, "extras": [1, 2]})
    with pytest.raises(ValueError, match="steps"):
        TrainResult.from_dict({**d, "steps": -1})
    with pytest.raises(ValueError, match="needs a dict"):
        TrainResult.from_dict("not a dict")  # type: ignore[arg-type]


def test_every_trainer_returns_one_with_the_same_names():
    """REINFORCE and the actor-critic (and helpers.sb3.train, tests/test_sb3.py) return a TrainResult."""
    rf = train_reinforce(ReinforceConfig(episodes=3, test_episodes=2), seed=0)
    ac = train_actor_critic(ActorCriticConfig(total_steps=64, n_steps=32, eval_every=32, eval_episodes=1,
                                              test_episodes=2), seed=0)
    for r in (rf, ac):
        assert isinstance(r, TrainResult)
        assert r.steps > 0 and r.seconds > 0 and len(r.test_returns) == 2 and len(r.returns) == len(r.lengths)
        assert TrainResult.from_dict(json.loads(json.dumps(r.to_dict()))).to_dict() == r.to_dict()
    assert rf.steps == sum(rf.lengths) and rf.evaluations is None
    assert ac.steps == 64 and ac.evaluations.steps == [0, 32, 64]
