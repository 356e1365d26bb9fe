"""helpers.evaluation: one episode of any kind of policy, the course's test, the evaluation during training."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from helpers import evaluation
from helpers.evaluation import SOLVED_RETURN, EvalEpisodes, Evaluator, action_fn, course_test, evaluate, run_episode
from helpers.policies import GaussianPolicy
from helpers.rollout import linear_controller, rollout
from helpers.wrappers import make_env

REPO_ROOT = Path(__file__).resolve().parents[1]


def by_hand(env, act, seed):
    """The loop every module used to write for itself: (sum of rewards step by step, length)."""
    obs, _ = env.reset(seed=seed)
    total, n, done = 0.0, 0, False
    while not done:
        obs, r, terminated, truncated, _ = env.step(act(obs))
        total += float(r)
        n += 1
        done = terminated or truncated
    return total, n


def policy(seed: int = 0) -> GaussianPolicy:
    torch.manual_seed(seed)
    return GaussianPolicy()


# ------------------------------------------------------------------ one episode, each kind of policy
def test_a_function_is_called_as_it_is():
    env = make_env("ContinuousCartPole-v0")
    ep = run_episode(env, linear_controller(), seed=3)
    assert (ep.ret, ep.length) == by_hand(env, linear_controller(), 3)
    assert ep.truncated and not ep.terminated and ep.length == 500  # the controller balances


def test_a_helpers_policy_acts_with_its_deterministic_action_or_samples():
    env = make_env("ContinuousCartPole-v0")
    p = policy()
    assert run_episode(env, p, seed=1) == (*by_hand(env, p.deterministic, 1), True, False)
    got = run_episode(env, p, seed=1, deterministic=False, rng=np.random.default_rng(4))
    rng = np.random.default_rng(4)
    assert (got.ret, got.length) == by_hand(env, lambda obs: p.sample(obs, rng)[1], 1)
    with pytest.raises(ValueError, match="rng"):
        run_episode(env, p, seed=1, deterministic=False)


def test_an_sb3_model_acts_with_predict():
    from helpers.sb3 import SETTINGS, make_model

    model = make_model("ppo", SETTINGS["ppo"]["default"], seed=0)
    env = make_env("ContinuousCartPole-v0")
    ep = run_episode(env, model, seed=2)
    assert (ep.ret, ep.length) == by_hand(env, lambda obs: model.predict(obs, deterministic=True)[0], 2)
    stochastic = run_episode(env, model, seed=2, deterministic=False)
    assert stochastic.ret != ep.ret  # predict(deterministic=False) samples
    model.get_env().close()


def test_not_a_policy():
    with pytest.raises(TypeError, match="not a policy"):
        action_fn(3.0)


def test_callbacks_see_every_step_and_max_steps_stops_early():
    env = make_env("ContinuousCartPole-v0")
    seen: list = []
    ep = run_episode(env, lambda obs: np.array([0.5]), seed=0, max_steps=4,
                     on_reset=lambda obs, info: seen.append(("reset", obs.copy())),
                     on_step=lambda obs, a, r, nxt, info: seen.append((obs.copy(), r, nxt.copy(), info["force"])))
    assert ep.length == 4 and not ep.terminated and not ep.truncated and ep.ret == 4.0
    assert seen[0][0] == "reset" and len(seen) == 5
    np.testing.assert_array_equal(seen[1][0], seen[0][1])  # the first step starts from the reset's observation
    for before, after in zip(seen[1:], seen[2:], strict=False):
        np.testing.assert_array_equal(after[0], before[2])  # each step starts where the last one ended
    assert all(s[3] == 0.5 for s in seen[1:])


def test_the_return_is_added_up_step_by_step():
    """Penalised rewards: the same float as ``total += r`` in step order (not a pairwise np.sum)."""
    env = make_env("ContinuousCartPole-v0", {"force_bound": 10.0}, [("action_penalty", {"coef": 0.013})])
    rewards: list[float] = []
    ep = run_episode(env, linear_controller(), seed=0, on_step=lambda o, a, r, n, i: rewards.append(r))
    total = 0.0
    for r in rewards:
        total += r
    assert ep.ret == total and ep.ret == by_hand(env, linear_controller(), 0)[0]


def test_rollout_keeps_its_episode_record():
    env = make_env("ContinuousCartPole-v0")
    ep, stats = rollout(env, linear_controller(), seed=5), run_episode(env, linear_controller(), seed=5)
    assert ep.length == stats.length and ep.ret == stats.ret and ep.truncated == stats.truncated
    assert ep.states.shape == (ep.length + 1, 4)


# ------------------------------------------------------------------ the test, the evaluation stream
def test_the_stochastic_test_samples_on_the_same_starts_from_a_generator_of_its_own():
    env = make_env("ContinuousCartPole-v0")
    p = policy(1)
    rng = np.random.default_rng(107_000)  # seeds.test(7): the stochastic test's own generator
    by_sampling = [by_hand(env, lambda obs: p.sample(obs, rng)[1], 107_000 + i)[0] for i in range(3)]
    got = evaluate(env, p, 3, seed=7, deterministic=False)
    assert got.tolist() == by_sampling  # episode i from the test stream, actions drawn in order from that generator
    assert got.tolist() == evaluate(env, p, 3, seed=7, deterministic=False).tolist()  # reproducible
    assert got.tolist() != evaluate(env, p, 3, seed=7).tolist()  # not the deterministic mean's test


def test_evaluate_is_the_course_test_episode_i_from_the_test_stream():
    env = make_env("ContinuousCartPole-v0")
    p = policy(1)
    got = evaluate(env, p, 3, seed=7)
    assert got.tolist() == [by_hand(env, p.deterministic, 107_000 + i)[0] for i in range(3)]  # seeds.test(7, i)
    closed = []

    def fresh():
        env = make_env("ContinuousCartPole-v0")
        env.close = lambda: closed.append(True)
        return env

    np.testing.assert_array_equal(course_test(fresh, p, 3, seed=7), got)
    assert closed == [True]  # the fresh env is closed afterwards


def test_eval_episodes_seed_the_first_reset_only():
    env = make_env("ContinuousCartPole-v0")
    p = policy(2)
    stream = EvalEpisodes(env, episodes=2, seed=11)
    first, second = stream(p), stream(p)
    env2 = make_env("ContinuousCartPole-v0")
    want = [run_episode(env2, p, seed=11).ret] + [run_episode(env2, p).ret for _ in range(3)]
    assert first.tolist() + second.tolist() == want
    assert second.tolist() != first.tolist()  # the stream ran on: other start states


def test_evaluator_schedule_clock_and_end_of_the_curve():
    calls: list[int] = []

    def episodes(steps_seen):
        calls.append(steps_seen)
        return np.array([float(steps_seen), float(steps_seen) + 2.0])

    ev = Evaluator(episodes, every=100, target=101.0)
    ev.start()
    solved = [ev(s, s) for s in (0, 40, 100, 130, 250)]
    assert calls == [0, 100, 250] and ev.evaluations.steps == [0, 100, 250]
    assert ev.evaluations.mean == [1.0, 101.0, 251.0] and ev.evaluations.std == [1.0, 1.0, 1.0]
    assert solved == [False, False, True, True, True] and ev.solved
    assert (ev.evaluations.solved_step, ev.evaluations.solved_seconds) == (100, ev.evaluations.seconds[1])
    ev.finish(250, 250)
    assert len(calls) == 3  # the curve already ends there
    ev.finish(260, 260)
    assert ev.evaluations.steps[-1] == 260 and ev(261, 261, force=True) and ev.evaluations.steps[-1] == 261
    assert ev.paused >= 0.0 and ev.seconds() >= ev.evaluations.seconds[-1]


def test_the_evaluator_clock_stops_while_it_evaluates(monkeypatch: pytest.MonkeyPatch):
    """On a clock that moves 5 s per evaluation and 1 s between calls, the training clock counts the 1 s only."""
    now = [0.0]
    monkeypatch.setattr(evaluation.time, "perf_counter", lambda: now[0])

    def episodes(_policy):
        now[0] += 5.0  # an evaluation takes 5 s
        return np.zeros(1)

    ev = Evaluator(episodes, every=1)
    ev.start()
    for steps in range(3):
        now[0] += 1.0  # training between two evaluations takes 1 s
        ev(steps, None)
    assert ev.paused == 15.0 and ev.seconds() == 3.0
    assert ev.evaluations.seconds == [1.0, 2.0, 3.0]


# ------------------------------------------------------------------ one path, one threshold
def test_the_solved_threshold_is_defined_once():
    from helpers import actor_critic, sb3
    from helpers.studies import nb05

    assert SOLVED_RETURN == 475.0
    assert actor_critic.SOLVED_RETURN is sb3.SOLVED_RETURN is nb05.SOLVED_RETURN is evaluation.SOLVED_RETURN
