"""The continuous CartPole against the course's equations, and its edges."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.classic_control.cartpole import CartPoleEnv
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import helpers
from helpers.envs import ContinuousCartPoleEnv

THETA_LIMIT = 12 * 2 * math.pi / 360


def course_step(state, action):
    """The course's step, written out by hand from its equations (float64)."""
    g, mc, mp, l, tau = 9.8, 1.0, 0.1, 0.5, 0.02
    force = min(max(float(action), -1.0), 1.0)
    x, xd, th, thd = state
    temp = (force + mp * l * thd**2 * math.sin(th)) / (mc + mp)
    thacc = (g * math.sin(th) - math.cos(th) * temp) / (l * (4 / 3 - mp * math.cos(th) ** 2 / (mc + mp)))
    xacc = temp - mp * l * thacc * math.cos(th) / (mc + mp)
    return (x + tau * xd, xd + tau * xacc, th + tau * thd, thd + tau * thacc)


def test_made_with_gym_make_and_registered_limits():
    env = gym.make("ContinuousCartPole-v0")
    assert env.spec.max_episode_steps == 500
    assert isinstance(env.unwrapped, ContinuousCartPoleEnv)
    assert env.action_space.shape == (1,)
    assert env.action_space.low[0] == -1.0 and env.action_space.high[0] == 1.0
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float64 and obs.shape == (4,)


def test_one_step_by_hand():
    """A step computed on paper: state 0, force +1 N."""
    env = ContinuousCartPoleEnv()
    env.reset(options={"state": [0.0, 0.0, 0.0, 0.0]})
    obs, reward, terminated, truncated, info = env.step(np.array([1.0]))
    # temp = 1/1.1; thetaacc = -temp / (0.5 (4/3 - 0.1/1.1)); xacc = temp - 0.05 thetaacc / 1.1
    temp = 1 / 1.1
    thetaacc = -temp / (0.5 * (4 / 3 - 0.1 / 1.1))
    xacc = temp - 0.05 * thetaacc / 1.1
    np.testing.assert_allclose(obs, [0.0, 0.02 * xacc, 0.0, 0.02 * thetaacc], rtol=0, atol=1e-15)
    assert reward == 1.0 and not terminated and not truncated
    assert info == {"force": 1.0, "requested_force": 1.0, "clipped": False}


@pytest.mark.parametrize("seed", range(5))
def test_trajectories_match_the_course_equations(seed):
    rng = np.random.default_rng(seed)
    env = gym.make("ContinuousCartPole-v0")
    obs, _ = env.reset(seed=seed)
    state = tuple(obs)
    done = False
    while not done:
        a = rng.normal(0.0, 2.0)
        obs, r, terminated, truncated, info = env.step(np.array([a], dtype=np.float32))
        state = course_step(state, np.float32(a))
        np.testing.assert_allclose(obs, state, rtol=0, atol=1e-14)
        assert info["force"] == min(max(float(np.float32(a)), -1.0), 1.0)
        done = terminated or truncated


@pytest.mark.parametrize("seed", range(3))
def test_matches_gymnasiums_cartpole(seed):
    """Outside the project: Gymnasium's CartPole-v1 (Euler) with force_mag set to |F|."""
    rng = np.random.default_rng(100 + seed)
    ours = ContinuousCartPoleEnv()
    theirs = CartPoleEnv()
    obs, _ = ours.reset(seed=seed)
    theirs.reset(seed=seed)
    theirs.state = np.array(obs, dtype=np.float64)
    for _ in range(200):
        a = float(rng.uniform(-1.5, 1.5))
        obs, _, terminated, _, info = ours.step(np.array([a]))
        theirs.force_mag = abs(info["force"])
        theirs.step(1 if info["force"] > 0 else 0)
        np.testing.assert_allclose(obs, theirs.state, rtol=0, atol=1e-12)
        if terminated:
            break


def test_reward_one_on_failing_step_and_terminated():
    env = ContinuousCartPoleEnv()
    env.reset(options={"state": [0.0, 0.0, THETA_LIMIT - 1e-4, 1.0]})
    obs, reward, terminated, truncated, _ = env.step(np.array([0.0]))
    assert obs[2] > THETA_LIMIT
    assert reward == 1.0 and terminated and not truncated
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.array([0.0]))


def test_cart_out_of_track_terminates():
    env = ContinuousCartPoleEnv()
    env.reset(options={"state": [2.399, 1.0, 0.0, 0.0]})
    _, _, terminated, _, _ = env.step(np.array([0.0]))
    assert terminated


def test_truncated_at_500_steps_not_terminated():
    env = gym.make("ContinuousCartPole-v0")
    obs, _ = env.reset(seed=0)
    k = np.array([1.0, 2.0, 30.0, 5.0])
    for t in range(1, 501):
        obs, _, terminated, truncated, _ = env.step(np.array([k @ obs]))
        assert not terminated
        assert truncated == (t == 500)


def test_default_clips_and_reports_applied_force():
    env = ContinuousCartPoleEnv()
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([-7.5]))
    assert info == {"force": -1.0, "requested_force": -7.5, "clipped": True}


def test_clip_equals_stepping_with_the_bound():
    a, b = ContinuousCartPoleEnv(), ContinuousCartPoleEnv()
    a.reset(seed=3)
    b.reset(seed=3)
    np.testing.assert_array_equal(a.step(np.array([5.0]))[0], b.step(np.array([1.0]))[0])


def test_wider_bound():
    env = gym.make("ContinuousCartPole-v0", force_bound=10.0)
    assert env.action_space.high[0] == 10.0
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([7.5]))
    assert info["force"] == 7.5 and not info["clipped"]
    _, _, _, _, info = env.step(np.array([12.0]))
    assert info["force"] == 10.0


def test_no_bound():
    env = ContinuousCartPoleEnv(force_bound=None)
    env.reset(seed=0)
    assert env.step(np.array([1e3]))[4]["force"] == 1e3


def test_raise_instead_of_clip_keeps_state():
    env = ContinuousCartPoleEnv(on_out_of_bound="raise")
    env.reset(seed=0)
    before = env.state
    with pytest.raises(ValueError, match=r"outside the bound \[-1, 1\] N"):
        env.step(np.array([1.5]))
    assert env.state == before
    env.step(np.array([1.0]))  # the bound itself is allowed


@pytest.mark.parametrize(
    "action, match",
    [
        (np.array([np.nan]), "NaN or infinite"),
        (np.array([np.inf]), "NaN or infinite"),
        (np.array([-np.inf]), "NaN or infinite"),
        (np.array([1.0, 2.0]), r"shape \(1,\).*got shape \(2,\)"),
        (np.array([[0.5]]), r"got shape \(1, 1\).*batch"),
        (np.zeros((0,)), r"got shape \(0,\)"),
        ([0.1, 0.2], r"got shape \(2,\)"),
        (float("nan"), "NaN or infinite"),
    ],
)
def test_bad_actions_raise_clear_errors_and_lose_nothing(action, match):
    env = ContinuousCartPoleEnv()
    env.reset(seed=0)
    before = env.state
    with pytest.raises(ValueError, match=match):
        env.step(action)
    assert env.state == before


@pytest.mark.parametrize("kwargs", [{"force_bound": 0.0}, {"force_bound": -1.0}, {"on_out_of_bound": "wrap"}])
def test_bad_options(kwargs):
    with pytest.raises(ValueError):
        ContinuousCartPoleEnv(**kwargs)


def test_step_before_reset():
    with pytest.raises(RuntimeError, match="reset"):
        ContinuousCartPoleEnv().step(np.array([0.0]))


def test_scalar_actions_accepted():
    env = ContinuousCartPoleEnv()
    env.reset(seed=0)
    assert env.step(0.5)[4]["force"] == 0.5
    assert env.step(np.float32(0.25))[4]["force"] == 0.25


def test_seeding_gives_identical_trajectories():
    def run(seed):
        env = gym.make("ContinuousCartPole-v0")
        env.action_space.seed(seed)
        obs, _ = env.reset(seed=seed)
        states = [obs]
        for _ in range(300):
            obs, _, term, trunc, _ = env.step(env.action_space.sample())
            states.append(obs)
            if term or trunc:
                obs, _ = env.reset()
                states.append(obs)
        return np.array(states)

    np.testing.assert_array_equal(run(7), run(7))
    assert not np.array_equal(run(7), run(8))


def test_start_state_uniform_in_005_box():
    env = ContinuousCartPoleEnv()
    starts = np.array([env.reset(seed=s)[0] for s in range(300)])
    assert np.all(np.abs(starts) <= 0.05)
    assert starts.min() < -0.045 and starts.max() > 0.045


def test_rgb_array_frames():
    env = gym.make("ContinuousCartPole-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (400, 600, 3) and frame.dtype == np.uint8
    assert 0 < (frame < 255).mean() < 0.5  # something drawn, mostly background
    env.step(np.array([1.0]))
    with pytest.raises(ValueError):
        ContinuousCartPoleEnv(render_mode="human")


def test_gymnasium_env_checker():
    gym_check_env(ContinuousCartPoleEnv(), skip_render_check=False)


def test_sb3_env_checker():
    sb3_check_env(ContinuousCartPoleEnv(), warn=True)


def test_package_import_registers():
    assert helpers.ENV_ID in gym.registry
