"""The one-step actor-critic: the TD advantage, truncation versus termination, the update, the trainer."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from helpers.actor_critic import (
    ActorCriticConfig,
    Batch,
    Collector,
    losses,
    td_advantage,
    train,
)
from helpers.evaluation import EvalEpisodes, Evaluator
from helpers.policies import GaussianPolicy, Policy, ValueBaseline
from helpers.reinforce import ReinforceConfig
from helpers.reinforce import train as reinforce_train
from helpers.results import TrainResult
from helpers.wrappers import make_env


# ------------------------------------------------------------------- td_advantage
def test_td_advantage_by_hand():
    r = np.array([1.0, 1.0, 1.0])
    v = np.array([10.0, 20.0, 30.0])
    v_next = np.array([20.0, 30.0, 40.0])
    no = np.zeros(3, dtype=bool)
    np.testing.assert_allclose(td_advantage(r, v, v_next, no, no, 0.5), [1 + 10 - 10, 1 + 15 - 20, 1 + 20 - 30])


def test_termination_stops_the_bootstrap():
    r, v, v_next = np.ones(2), np.array([5.0, 5.0]), np.array([7.0, 7.0])
    term = np.array([False, True])
    no = np.zeros(2, dtype=bool)
    np.testing.assert_allclose(td_advantage(r, v, v_next, term, no, 0.9), [1 + 0.9 * 7 - 5, 1 - 5])


def test_truncation_bootstraps():
    """The time limit is not a failure: the target keeps gamma V(s') (the brief's explicit test)."""
    r, v, v_next = np.ones(2), np.array([5.0, 5.0]), np.array([7.0, 7.0])
    no = np.zeros(2, dtype=bool)
    trunc = np.array([False, True])
    got = td_advantage(r, v, v_next, no, trunc, 0.9)
    np.testing.assert_allclose(got, [1 + 0.9 * 7 - 5, 1 + 0.9 * 7 - 5])
    # a fall on the last allowed step is still a fall
    both = td_advantage(r, v, v_next, trunc, trunc, 0.9)
    np.testing.assert_allclose(both, [1 + 0.9 * 7 - 5, 1 - 5])


def test_td_advantage_bad_input():
    one = np.ones(3)
    no = np.zeros(3, dtype=bool)
    with pytest.raises(ValueError, match="gamma"):
        td_advantage(one, one, one, no, no, 1.5)
    with pytest.raises(ValueError, match="shape"):
        td_advantage(one, one, np.ones(2), no, no, 0.9)
    with pytest.raises(ValueError, match="shape"):
        td_advantage(np.ones((3, 1)), np.ones((3, 1)), np.ones((3, 1)), no[:, None], no[:, None], 0.9)


# ---------------------------------------------------------------------- collector
class ConstantPolicy(Policy):
    """Always the same force; enough to drive the collector."""

    def __init__(self, force: float) -> None:
        super().__init__()
        self.force = force

    def sample(self, obs, rng):
        a = np.array([self.force])
        return a, a

    def deterministic(self, obs):
        return np.array([self.force])


def test_collector_keeps_the_real_last_observation_at_truncation():
    env = make_env("ContinuousCartPole-v0", {"max_episode_steps": 5})
    col = Collector(env, seed=3)
    batch = col.collect(ConstantPolicy(0.0), 8, np.random.default_rng(0))
    assert batch.obs.shape == (8, 4) and batch.next_obs.shape == (8, 4) and batch.z.shape == (8, 1)
    np.testing.assert_array_equal(batch.truncated, [False] * 4 + [True] + [False] * 3)
    assert not batch.terminated.any()
    # inside an episode next_obs[t] is obs[t + 1]; at the cut it is the state step 5 reached, not the reset state
    np.testing.assert_array_equal(batch.next_obs[:4], batch.obs[1:5])
    assert not np.allclose(batch.next_obs[4], batch.obs[5])
    assert np.all(np.abs(batch.obs[5]) <= 0.05)  # a fresh start state
    assert col.finished == [(5.0, 5)]


def test_collector_marks_a_fall_as_terminated():
    env = make_env("ContinuousCartPole-v0")
    col = Collector(env, seed=0)
    batch = col.collect(ConstantPolicy(1.0), 200, np.random.default_rng(0))
    t = int(np.argmax(batch.terminated))
    assert batch.terminated[t] and not batch.truncated[:t + 1].any()
    x, _, theta, _ = batch.next_obs[t]
    assert abs(x) > 2.4 or abs(theta) > 12 * 2 * np.pi / 360  # the state the fall reached
    assert col.finished[0] == (float(t + 1), t + 1)


# ------------------------------------------------------------------------- losses
def _batch(terminated, truncated):
    rng = np.random.default_rng(1)
    n = len(terminated)
    return Batch(rng.normal(size=(n, 4)) * 0.05, rng.normal(size=(n, 1)), np.ones(n), rng.normal(size=(n, 4)) * 0.05,
                 np.asarray(terminated), np.asarray(truncated))


def test_critic_target_bootstraps_at_truncation_and_not_at_termination():
    torch.manual_seed(0)
    policy, critic = GaussianPolicy(init="default"), ValueBaseline()
    batch = _batch([False, True, False], [False, False, True])
    gamma = 0.9
    with torch.no_grad():
        v = critic(torch.as_tensor(batch.obs, dtype=torch.float32)).numpy()
        v_next = critic(torch.as_tensor(batch.next_obs, dtype=torch.float32)).numpy()
    target = np.array([1 + gamma * v_next[0], 1.0, 1 + gamma * v_next[2]])
    _, critic_loss = losses(policy, critic, batch, gamma)
    assert critic_loss.item() == pytest.approx(np.mean((target - v) ** 2), rel=1e-5)
    # the slip (truncation treated as a fall) drops the bootstrap at the cut
    slip = np.array([1 + gamma * v_next[0], 1.0, 1.0])
    _, slip_loss = losses(policy, critic, batch, gamma, bootstrap_truncation=False)
    assert slip_loss.item() == pytest.approx(np.mean((slip - v) ** 2), rel=1e-5)


def test_actor_loss_is_minus_mean_delta_log_prob_with_delta_held_fixed():
    torch.manual_seed(0)
    policy, critic = GaussianPolicy(init="default", learn_sigma=True), ValueBaseline()
    batch = _batch([False, False, True], [False, False, False])
    actor_loss, critic_loss = losses(policy, critic, batch, 0.99)
    obs = torch.as_tensor(batch.obs, dtype=torch.float32)
    with torch.no_grad():
        delta = td_advantage(batch.rewards, critic(obs).numpy(),
                             critic(torch.as_tensor(batch.next_obs, dtype=torch.float32)).numpy(),
                             batch.terminated, batch.truncated, 0.99)
    want = -(torch.as_tensor(delta, dtype=torch.float32) * policy.log_prob(obs, torch.as_tensor(
        batch.z, dtype=torch.float32))).mean()
    assert actor_loss.item() == pytest.approx(want.item(), rel=1e-5)
    actor_loss.backward()
    assert all(p.grad is None for p in critic.parameters())  # the actor's loss does not move the critic
    assert policy.log_sigma.grad is not None


# ---------------------------------------------------------------------- evaluator
def test_evaluator_schedule_and_solved_point():
    env = make_env("ContinuousCartPole-v0", {"max_episode_steps": 20})
    ev = Evaluator(EvalEpisodes(env, episodes=2, seed=5), every=100, target=20.0)
    ev.start()
    for steps in (0, 50, 100, 130, 250):
        ev(steps, ConstantPolicy(0.0))
    assert ev.evaluations.steps == [0, 100, 250]
    assert ev.evaluations.mean == [20.0, 20.0, 20.0]  # 20 balanced steps, then the time limit
    assert ev.evaluations.solved_step == 0
    env.close()


# ------------------------------------------------------------------------ trainer
TINY = ActorCriticConfig(total_steps=600, n_steps=32, eval_every=200, eval_episodes=2, test_episodes=3)


def test_train_returns_a_train_result_and_is_seeded():
    a, b = train(TINY, seed=4), train(TINY, seed=4)
    assert isinstance(a, TrainResult) and TrainResult.from_dict(json.loads(json.dumps(a.to_dict()))) == a
    assert a.steps == 600 and a.evaluations.steps[0] == 0 and a.evaluations.steps[-1] == 600
    x = a.extras
    assert len(x["critic_losses"]) == len(x["values"]) == len(x["sigmas"]) == 19  # ceil(600 / 32)
    assert len(a.returns) == len(a.lengths) == len(x["episode_end_steps"]) == len(x["episode_end_seconds"])
    assert sum(a.lengths) <= 600 and len(a.test_returns) == 3 and x["stop_reason"] == "budget"
    assert (a.returns, a.evaluations.mean, a.test_returns) == (b.returns, b.evaluations.mean, b.test_returns)
    for key in ("critic_losses", "sigmas"):
        assert x[key] == b.extras[key], key
    assert train(TINY, seed=5).returns != a.returns


def test_train_stops_on_target():
    cfg = ActorCriticConfig(total_steps=5000, n_steps=16, eval_every=100, eval_episodes=1, test_episodes=0,
                            target=1.0, stop_on_target=True)
    out = train(cfg, seed=0)
    assert out.solved_step == 0 and out.extras["stop_reason"] == "target" and out.steps == 16


def test_config_validation():
    with pytest.raises(ValueError, match="n_steps"):
        ActorCriticConfig(n_steps=0)
    with pytest.raises(ValueError, match="gamma"):
        ActorCriticConfig(gamma=1.2)
    with pytest.raises(ValueError, match="lr"):
        ActorCriticConfig(critic_lr=0.0)
    assert ActorCriticConfig().to_dict()["policy_kwargs"]["learn_sigma"] is True


# ------------------------------------------------------- REINFORCE's on_update hook
def test_reinforce_on_update_hook_sees_steps_and_policy_and_changes_nothing():
    cfg = ReinforceConfig(episodes=5, test_episodes=2)
    seen = []
    with_hook = reinforce_train(cfg, 1, on_update=lambda steps, policy: seen.append((steps, policy.deterministic(
        np.zeros(4)).copy())))
    plain = reinforce_train(cfg, 1)
    assert with_hook.returns == plain.returns and with_hook.test_returns == plain.test_returns
    assert [s for s, _ in seen] == list(np.cumsum(plain.lengths))
    assert not np.allclose(seen[0][1], seen[-1][1])  # the policy the hook sees is the one being trained


def test_evaluation_copies_start_where_sb3s_evaluation_starts():
    """Evaluation k of the actor-critic (and REINFORCE) plays its episodes from the same start states as SB3's
    evaluate_policy on helpers.sb3's evaluation copies: the same policy gets the same returns, evaluation after
    evaluation."""
    from helpers.actor_critic import EvalCopies
    from helpers.envs import make
    from helpers.sb3.training import evaluation_episodes, make_eval_env

    def controller(obs):  # a poor linear controller: episodes of different lengths, decided by the start state
        return np.clip(np.array([0.5 * obs[2] + 0.1 * obs[3]], dtype=np.float32), -1.0, 1.0)

    class AsModel:  # the same controller as an SB3 model, for evaluate_policy's batched calls
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.stack([controller(o) for o in obs]), None

    ours = EvalCopies(make, 4, seed=7)
    sb3_env = make_eval_env(7, 4)
    theirs = evaluation_episodes(sb3_env, 4)
    got = [ours(controller) for _ in range(3)]
    want = [theirs(AsModel()) for _ in range(3)]
    ours.close()
    sb3_env.close()
    assert len({tuple(g) for g in got}) > 1  # the evaluations differ from one another: the streams run on
    for g, w in zip(got, want, strict=True):
        np.testing.assert_allclose(np.sort(g), np.sort(w))
