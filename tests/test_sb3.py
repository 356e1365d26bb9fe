"""helpers.sb3 on tiny budgets: fields, JSON, seeding, early stop, settings, truncation, bad input."""

from __future__ import annotations

import dataclasses
import inspect
import json
import math

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from helpers import seeds
from helpers.envs import make
from helpers.plotting import markdown_table
from helpers.results import TrainResult
from helpers.rollout import linear_controller
from helpers.sb3 import (
    EVAL_ENVS,
    SETTINGS,
    TUNING,
    PPOConfig,
    SACConfig,
    field_docs,
    get_config,
    make_eval_env,
    make_model,
    seeded_copies,
    settings_table,
    summary,
    train,
)

pytestmark = pytest.mark.xdist_group("sb3")  # one worker: its module fixtures are set up once

# Small PPO rollouts so a few hundred steps hold several updates.
SMALL_PPO = {"n_steps": 64, "batch_size": 32, "n_epochs": 2}


def tiny(algo: str, seed: int = 0, **kwargs) -> TrainResult:
    args = {
        "settings": "default",
        "seed": seed,
        "total_timesteps": 256,
        "eval_every": 64,
        "n_eval_episodes": 2,
        "n_test_episodes": 3,
    }
    if algo == "ppo":
        args["overrides"] = SMALL_PPO
    args.update(kwargs)
    return train(algo, **args)


@pytest.fixture(scope="module", params=["ppo", "sac"])
def run(request) -> TrainResult:
    return tiny(request.param)


# ------------------------------------------------------------------------- fields
def test_curve_fields_have_consistent_lengths(run: TrainResult):
    ev = run.evaluations
    n = len(ev.steps)
    assert n >= 2
    assert len(ev.seconds) == len(ev.mean) == len(ev.std) == n
    assert ev.steps[0] == 0 and 0.0 <= ev.seconds[0] < 0.5
    assert all(b > a for a, b in zip(ev.steps, ev.steps[1:], strict=False))
    assert all(b >= a for a, b in zip(ev.seconds, ev.seconds[1:], strict=False))
    assert ev.steps[-1] == run.steps
    m = len(run.returns)
    assert m >= 1
    ends = run.extras["episode_end_steps"]
    assert len(run.lengths) == len(ends) == len(run.extras["episode_end_seconds"]) == m
    assert all(b >= a for a, b in zip(ends, ends[1:], strict=False))


def test_evaluations_every_eval_every_steps(run: TrainResult):
    # one env, so evaluations land exactly on multiples of eval_every
    assert run.evaluations.steps == list(range(0, run.steps + 1, run.extras["eval_every"]))


def test_values_make_sense_for_this_env(run: TrainResult):
    # reward 1 per step: a return is a length, the Monitor's and the test's alike
    x = run.extras
    assert run.returns == [float(n) for n in run.lengths]
    assert sum(run.lengths) <= run.steps
    assert all(1 <= n <= 500 for n in run.lengths)
    assert all(1 <= m <= 500 for m in run.evaluations.mean)
    assert len(run.test_returns) == len(x["test_lengths"]) == 3
    assert run.test_returns == [float(n) for n in x["test_lengths"]]
    assert run.test_return == pytest.approx(np.mean(run.test_returns))
    assert run.seconds > 0 and x["eval_wall_seconds"] > 0
    assert x["stop_reason"] == "budget" and run.solved_step is None
    assert x["settings"] == ("custom" if x["algo"] == "ppo" else "default")
    assert "Average test reward" in summary(run) and f"({run.steps} steps" in summary(run)


def test_train_steps_match_the_budget():
    assert tiny("sac").steps == 256
    # PPO finishes its rollout: the budget rounded up to a multiple of n_steps * n_envs
    assert tiny("ppo", overrides={**SMALL_PPO, "n_steps": 96}).steps == 288


# ---------------------------------------------------------------------- plain data
def test_json_round_trip(run: TrainResult):
    text = json.dumps(run.to_dict())
    back = TrainResult.from_dict(json.loads(text))
    assert back == run
    assert back.test_return == run.test_return


def test_from_dict_rejects_damaged_data(run: TrainResult):
    data = run.to_dict()
    with pytest.raises(ValueError, match="missing"):
        TrainResult.from_dict({k: v for k, v in data.items() if k != "evaluations"})
    with pytest.raises(ValueError, match="unknown"):
        TrainResult.from_dict({**data, "extra": 1})
    ev = data["evaluations"]
    with pytest.raises(ValueError, match="different lengths"):
        TrainResult.from_dict({**data, "evaluations": {**ev, "mean": ev["mean"][:-1]}})
    with pytest.raises(ValueError, match="needs a dict"):
        TrainResult.from_dict([1, 2])  # type: ignore[arg-type]


# -------------------------------------------------------------------------- seeding
@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_same_seed_same_curve(algo: str):
    a, b, c = tiny(algo, seed=3), tiny(algo, seed=3), tiny(algo, seed=4)
    assert a.evaluations.mean == b.evaluations.mean and a.evaluations.std == b.evaluations.std
    assert a.returns == b.returns
    assert a.test_returns == b.test_returns
    assert (a.returns, a.evaluations.mean) != (c.returns, c.evaluations.mean)


@pytest.mark.parametrize("algo", ["ppo", "sac"])
@pytest.mark.parametrize("eval_envs", [1, 2])
def test_first_evaluation_is_the_deterministic_initial_policy(algo: str, eval_envs: int):
    """Step 0 of the curve: evaluate_policy(deterministic=True) of the seeded model on ``eval_envs`` copies
    of the env, copy i seeded seeds.evaluation(seed, i) (test_copies_start_from_their_streams)."""
    r = tiny(algo, seed=5, eval_envs=eval_envs)
    assert r.extras["eval_envs"] == eval_envs
    model = make_model(algo, get_config(algo, "default", r.extras["config"]), seed=5)  # it rebuilds the config

    def eval_env():
        return make_eval_env(5, eval_envs, "evaluation")

    n = r.extras["n_eval_episodes"]
    mean, std = evaluate_policy(model, eval_env(), n_eval_episodes=n, deterministic=True)
    assert (r.evaluations.mean[0], r.evaluations.std[0]) == (mean, std)
    stochastic = evaluate_policy(model, eval_env(), n_eval_episodes=n, deterministic=False)
    assert stochastic != (mean, std)


def first_observations(vec_env) -> np.ndarray:
    obs = vec_env.reset()
    vec_env.close()
    return obs


def by_hand(env_seeds) -> np.ndarray:
    """Each copy's first observation, from a fresh env reset with its seed."""
    return np.stack([make().reset(seed=s)[0] for s in env_seeds])


def test_copies_start_from_their_streams():
    """Training copy i of run s starts from seeds.training(s, i), evaluation and test copies from their streams:
    not from SB3's s + i, under which copy 1 of seed 0 was copy 0 of seed 1."""
    ppo = make_model("ppo", get_config("ppo", "default", {"n_envs": 3, **SMALL_PPO}), seed=2)
    np.testing.assert_array_equal(first_observations(ppo.get_env()), by_hand([seeds.training(2, i) for i in range(3)]))
    sac = make_model("sac", get_config("sac", "default"), seed=2)
    np.testing.assert_array_equal(first_observations(sac.get_env()), by_hand([2]))
    for stream in ("evaluation", "test"):
        want = by_hand(seeds.first(stream, 2, 4))
        np.testing.assert_array_equal(first_observations(make_eval_env(2, 4, stream)), want)
    sb3_way = make().reset(seed=2 + 1)[0]  # what make_vec_env(seed=2) would give copy 1
    assert not np.array_equal(first_observations(make_model("ppo", get_config("ppo", "default", {"n_envs": 2}),
                                                            seed=2).get_env())[1], sb3_way)


def test_first_reset_seed_wrapper_seeds_once():
    """The first reset uses the wrapper's seed, whatever it is passed; the next ones run on (or take a new seed)."""
    env = seeded_copies([7]).envs[0]
    first = env.reset(seed=123)[0]
    np.testing.assert_array_equal(first, make().reset(seed=7)[0])
    np.testing.assert_array_equal(env.reset(seed=123)[0], make().reset(seed=123)[0])
    with pytest.raises(ValueError, match="at least one seed"):
        seeded_copies([])
    with pytest.raises(ValueError, match="seed must be in"):
        train("sac", seed=100, total_timesteps=10)


def test_test_episodes_shared_between_the_copies():
    """100 test episodes on 10 copies (the default), or a number the copies do not divide: exactly as many
    returns as asked, and more copies than episodes is allowed (one per episode)."""
    r = tiny("sac", n_test_episodes=7, eval_envs=3)
    assert len(r.test_returns) == len(r.extras["test_lengths"]) == 7
    assert len(tiny("sac", n_test_episodes=2, eval_envs=10).test_returns) == 2
    assert train.__kwdefaults__["eval_envs"] == EVAL_ENVS == 10


def test_training_changes_the_policy():
    """The evaluations after updates differ from the one before: training did something."""
    r = tiny("sac", total_timesteps=400, eval_every=200)
    assert len(set(r.evaluations.mean)) > 1


# ----------------------------------------------------------------------- stopping
@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_early_stop_at_a_low_target(algo: str):
    r = tiny(algo, target=1.0, stop_on_target=True, total_timesteps=2000)
    assert r.extras["stop_reason"] == "target"
    assert r.solved_step == 0 and r.solved_seconds is not None and r.solved_seconds < 0.5
    assert r.steps < 2000


def test_no_stop_without_asking():
    r = tiny("sac", target=1.0, stop_on_target=False)
    assert r.solved_step == 0 and r.extras["stop_reason"] == "budget" and r.steps == 256


def test_unreachable_target_is_not_solved():
    r = tiny("sac", target=501.0, stop_on_target=True)
    assert r.extras["stop_reason"] == "budget" and r.solved_step is None and r.solved_seconds is None


def test_time_cap_stops_training():
    r = tiny("sac", max_seconds=1e-9, total_timesteps=5000)
    assert r.extras["stop_reason"] == "time" and r.steps < 5000


# ------------------------------------------------------------------------ settings
def test_default_configs_are_sb3_defaults():
    for cls, algo in ((PPOConfig, PPO), (SACConfig, SAC)):
        params = inspect.signature(algo.__init__).parameters
        config = cls()
        for name, value in config.sb3_kwargs().items():
            if name != "policy_kwargs":
                assert params[name].default == value, (cls.__name__, name)


@pytest.mark.parametrize("algo, cls", [("ppo", PPO), ("sac", SAC)])
def test_default_networks_are_sb3_defaults(algo, cls):
    ours = make_model(algo, get_config(algo, "default"), seed=0)
    theirs = cls("MlpPolicy", make(), seed=0, device="cpu")
    shapes = {k: v.shape for k, v in ours.policy.state_dict().items()}
    assert shapes == {k: v.shape for k, v in theirs.policy.state_dict().items()}
    act = {type(m) for m in ours.policy.modules() if isinstance(m, (torch.nn.Tanh, torch.nn.ReLU))}
    assert act == {type(m) for m in theirs.policy.modules() if isinstance(m, (torch.nn.Tanh, torch.nn.ReLU))}
    if algo == "ppo":
        assert torch.equal(ours.policy.log_std, theirs.policy.log_std)


def test_tuned_configs_build_as_asked():
    ppo = make_model("ppo", SETTINGS["ppo"]["tuned"], seed=0)
    assert ppo.n_envs == SETTINGS["ppo"]["tuned"].n_envs
    sac = make_model("sac", SETTINGS["sac"]["tuned"], seed=0)
    assert sac.replay_buffer.handle_timeout_termination
    assert sac.policy.actor.latent_pi[0].out_features == SETTINGS["sac"]["tuned"].net_arch[0]


def test_every_field_has_a_doc_and_a_row():
    """Each config field documents itself in its metadata (one line), and the table shows that text."""
    for algo, cls in (("ppo", PPOConfig), ("sac", SACConfig)):
        names = [f.name for f in dataclasses.fields(cls)]
        docs = field_docs(cls)
        assert list(docs) == names
        assert all(docs[n] and "\n" not in docs[n] for n in names)
        assert docs == {f.name: f.metadata["doc"] for f in dataclasses.fields(cls)}
        rows = settings_table(algo)  # type: ignore[arg-type]
        assert [r["setting"] for r in rows] == names
        assert [r["meaning"] for r in rows] == [docs[n] for n in names]
        default, tuned = SETTINGS[algo]["default"], SETTINGS[algo]["tuned"]
        changed = {n for n in names if getattr(default, n) != getattr(tuned, n)}
        assert changed and {r["setting"] for r in rows if r["changed"]} == changed
    assert len(settings_table()) == len(dataclasses.fields(PPOConfig)) + len(dataclasses.fields(SACConfig))
    table = markdown_table(settings_table("sac"), columns=("setting", "default", "tuned"))
    assert table.splitlines()[0] == "| setting | default | tuned |"
    assert "| net_arch | [256, 256] | [64, 64] |" in table


def test_tuning_record_matches_the_settings():
    """Each tuned setting says how it was found: seeds 0-2, 20k steps at most, stopped at 475 over 5 episodes."""
    assert set(TUNING) == set(SETTINGS)
    for tuning in TUNING.values():
        assert tuning.seeds == (0, 1, 2) and tuning.max_steps == 20_000
        assert (tuning.stop_return, tuning.stop_episodes) == (475.0, 5)
        assert tuning.trials and all(tuning.trials)


def test_overrides_and_custom_configs():
    c = get_config("sac", "tuned", {"learning_rate": 5e-4, "net_arch": [32]})
    assert c.learning_rate == 5e-4 and c.net_arch == (32,) and c.gamma == SETTINGS["sac"]["tuned"].gamma
    assert get_config("ppo", PPOConfig(n_steps=128)).n_steps == 128
    r = tiny("sac", settings=SACConfig(net_arch=(16,), learning_starts=50), total_timesteps=100, eval_every=50)
    assert r.extras["settings"] == "custom" and r.extras["config"]["net_arch"] == [16]
    json.dumps(r.extras["config"])


# ---------------------------------------------------------------------- truncation
def test_sb3_sees_step_500_as_a_time_limit_not_a_fall():
    """DummyVecEnv keeps truncation apart from termination, as notebook 05 (section 6) says."""
    env = DummyVecEnv([lambda: Monitor(make())])
    env.seed(0)
    obs = env.reset()
    policy = linear_controller()
    for t in range(1, 501):
        obs, _, dones, infos = env.step(policy(obs[0])[None, :])
        assert dones[0] == (t == 500)
    assert infos[0]["TimeLimit.truncated"] is True
    assert infos[0]["episode"]["l"] == 500
    assert infos[0]["terminal_observation"].shape == (4,)
    assert not np.array_equal(infos[0]["terminal_observation"], obs[0])  # obs is already the next reset


@pytest.mark.parametrize("settings", ["default", "tuned"])  # one-step and n-step buffers
def test_sac_buffer_bootstraps_after_truncation_only(settings):
    model = make_model("sac", get_config("sac", settings), seed=0)
    buf = model.replay_buffer
    obs = np.zeros((1, 4))
    act = np.zeros((1, 1), dtype=np.float32)
    for truncated in (True, False):  # two one-step episodes: a time limit, then a fall
        buf.add(obs, obs, act, np.ones(1), np.ones(1), [{"TimeLimit.truncated": truncated}])
    samples = buf._get_samples(np.array([0, 1]))
    assert samples.dones.flatten().tolist() == [0.0, 1.0]


# ----------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"algo": "a2c"}, "algo must be one of"),
        ({"settings": "fast"}, "settings must be one of"),
        ({"algo": "sac", "settings": PPOConfig()}, "needs a SACConfig"),
        ({"seed": -1}, "seed must be"),
        ({"seed": 1.5}, "seed must be"),
        ({"total_timesteps": 0}, "total_timesteps must be a positive integer"),
        ({"total_timesteps": 100.0}, "total_timesteps must be a positive integer"),
        ({"eval_every": 0}, "eval_every must be a positive integer"),
        ({"n_eval_episodes": 0}, "n_eval_episodes must be a positive integer"),
        ({"n_test_episodes": -1}, "n_test_episodes must be"),
        ({"eval_envs": 0}, "eval_envs must be a positive integer"),
        ({"target": math.nan}, "target must be a finite number"),
        ({"max_seconds": 0}, "max_seconds must be a positive"),
        ({"overrides": {"lr": 1e-3}}, r"unknown SACConfig field\(s\) \['lr'\]"),
        ({"overrides": {"gamma": 1.5}}, "gamma must be in"),
        ({"overrides": {"net_arch": (64, 0)}}, "net_arch must be a tuple of positive"),
        ({"overrides": {"activation": "gelu"}}, "activation must be one of"),
        ({"overrides": {"ent_coef": "automatic"}, "settings": "default"}, "ent_coef must be"),
        ({"verbose": 3}, "verbose must be"),
    ],
)
def test_bad_arguments_raise_clear_errors(kwargs, match):
    args = {"algo": "sac", "settings": "tuned", "total_timesteps": 10}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        train(args.pop("algo"), args.pop("settings"), **args)


@pytest.mark.parametrize(
    "cls, kwargs, match",
    [
        (PPOConfig, {"n_steps": 0}, "n_steps must be a positive integer"),
        (PPOConfig, {"batch_size": True}, "batch_size must be a positive integer"),
        (PPOConfig, {"learning_rate": -1.0}, "learning_rate must be a positive"),
        (PPOConfig, {"gae_lambda": 1.1}, "gae_lambda must be in"),
        (PPOConfig, {"net_arch": [64, 64]}, "net_arch must be a tuple"),
        (SACConfig, {"learning_starts": -1}, "learning_starts must be a non-negative"),
        (SACConfig, {"tau": 0.0}, "tau must be in"),
        (SACConfig, {"ent_coef": -0.1}, "ent_coef must be a non-negative"),
        (SACConfig, {"ent_coef": "auto_x"}, "ent_coef must be a number, 'auto'"),
        (SACConfig, {"n_steps": 0}, "n_steps must be a positive integer"),
    ],
)
def test_bad_config_values(cls, kwargs, match):
    with pytest.raises(ValueError, match=match):
        cls(**kwargs)


def test_training_leaves_no_folder_in_the_temporary_directory(tmp_path, monkeypatch):
    """SB3's default logger makes an empty ``SB3-<time>`` folder in the temporary directory at every ``learn``;
    the models of ``helpers.sb3`` log to the standard output (verbose) or nowhere."""
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    train("ppo", "tuned", seed=0, total_timesteps=64, eval_every=64, n_eval_episodes=1, n_test_episodes=1,
          overrides={"n_steps": 16, "batch_size": 16, "n_epochs": 1})
    assert not list(tmp_path.iterdir()), f"left in the temporary directory: {list(tmp_path.iterdir())}"
