"""Exercise 3 of notebook 02, the REINFORCE loop: its check passes right loops and names each usual slip.

Every loop here is written as a student writes it in the notebook (the cell's given lines, then the loop),
calling the notebook's own ``discounted_returns`` and ``reinforce_loss`` (their solutions); each wrong loop
has one slip and must get that slip's hint.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from helpers.checks import EXERCISES, evaluate, exercise, lookup, whose
from helpers.checks.nb02 import (
    LOOP_SLIPS,
    PENALTY,
    REINFORCE_CASES,
    _simulate,
    _slips_for,
    reference_reinforce,
)
from helpers.policies import GaussianPolicy, ValueBaseline
from helpers.registry import make_policy
from helpers.reinforce import ReinforceConfig, train
from helpers.wrappers import make_env


# ------------------------------------------------- the notebook's two functions, solved
def discounted_returns(rewards, gamma):
    G = np.zeros(len(rewards))
    g = 0.0
    for t in reversed(range(len(rewards))):
        g = rewards[t] + gamma * g
        G[t] = g
    return G


def reinforce_loss(log_probs, returns, baseline, b=20.0, values=None):
    if baseline == "none":
        w = returns
    elif baseline == "constant":
        w = returns - b
    elif baseline == "normalised":
        w = (returns - returns.mean()) / (returns.std(unbiased=False) + 1e-8)
    elif baseline == "value":
        w = returns - values.detach()
    else:
        raise ValueError(f"unknown baseline {baseline!r}")
    return -(log_probs * w.to(log_probs.dtype)).mean()


def discounted_returns_float32(rewards, gamma):
    """Right too: a discount matrix in float32 (other numbers in the last bits)."""
    r = np.asarray(rewards, dtype=np.float32)
    t = np.arange(len(r))
    d = np.where(t[None, :] >= t[:, None], gamma ** (t[None, :] - t[:, None]).clip(0), 0.0).astype(np.float32)
    return d @ r


# ------------------------------------------------------------------- a student's loop
def student(config, seed, episodes, slip=None):
    """The solved exercise cell, with one ``slip`` switched on (None: the right loop)."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    env = make_env(config.env_id, config.env_kwargs, config.wrappers)
    policy = make_policy(config.policy, n_obs=4, **config.policy_kwargs)
    opt = torch.optim.Adam(policy.parameters(), lr=config.lr)
    value = value_opt = None
    if config.baseline == "value":
        value = ValueBaseline(4)
        value_opt = torch.optim.Adam(value.parameters(), lr=config.value_lr)
    episode_returns = []
    gamma = {"gamma 1": 1.0, "gamma 0.98": 0.98, "gamma 0.99": 0.99}.get(slip, config.gamma)
    n = config.episodes if slip == "config.episodes" else episodes
    states, zs, rewards = [], [], []  # (the "lists kept" slip: created once, outside the loop)
    running = 0.0
    if slip == "extra reset":
        obs, _ = env.reset(seed=seed)
    for episode in range(n):
        if slip == "unseeded reset":
            obs, _ = env.reset()
        elif slip == "reset seed 0":
            obs, _ = env.reset(seed=0) if episode == 0 else env.reset()
        elif slip == "reseed every episode":
            obs, _ = env.reset(seed=seed)
        elif slip == "no reset":
            if episode == 0:
                obs, _ = env.reset(seed=seed)
        elif slip == "extra reset":
            obs, _ = env.reset()
        else:
            obs, _ = env.reset(seed=seed) if episode == 0 else env.reset()
        if slip != "lists kept":
            states, zs, rewards = [], [], []
        step_rng = np.random.default_rng() if slip == "own rng" else rng
        done = False
        while not done:
            if slip == "deterministic":
                z = action = policy.deterministic(obs)
            else:
                z, action = policy.sample(obs, step_rng)
            if slip != "state after":
                states.append(obs)
            obs, reward, terminated, truncated, _ = env.step(action)
            if slip == "state after":
                states.append(obs)
            zs.append(z)
            rewards.append(reward)
            done = terminated if slip == "ignore truncated" else terminated or truncated
            if slip == "append per step":
                episode_returns.append(float(sum(rewards)))
        G = discounted_returns(rewards, gamma)
        if slip == "total return":
            G = np.full(len(rewards), float(sum(rewards)))
        states_t = torch.as_tensor(np.asarray(states), dtype=torch.float64 if slip == "float64" else torch.float32)
        zs_t = torch.as_tensor(np.asarray(zs), dtype=torch.float32)
        if slip == "z flat":
            zs_t = torch.as_tensor(np.asarray(zs).reshape(-1), dtype=torch.float32)
        if slip == "no grad":
            with torch.no_grad():
                log_probs = policy.log_prob(states_t, zs_t)
        else:
            log_probs = policy.log_prob(states_t, zs_t)
        G_t = torch.as_tensor(G)
        values = None
        if value is not None:
            values = value(states_t)
            err = torch.as_tensor(G, dtype=torch.float32) - values
            value_loss = {"critic sum": (err**2).sum(), "critic abs": err.abs().mean(),
                          "critic unsquared": err.mean()}.get(slip, (err**2).mean())
            if slip == "value not detached":
                loss = -(log_probs * (G_t.float() - values)).mean()
                opt.zero_grad()
                value_opt.zero_grad()
                (loss + value_loss).backward()
                opt.step()
                value_opt.step()
                policy.sync()
                episode_returns.append(float(sum(rewards)))
                continue
            if slip != "no critic step":
                if slip != "critic no zero_grad":
                    value_opt.zero_grad()
                value_loss.backward()
                value_opt.step()
            if slip == "values after step":
                values = value(states_t)
            if slip == "value not detached after its step":
                loss = -(log_probs * (G_t.float() - values)).mean()
        if slip == "unbiased std" and config.baseline == "normalised":
            w = (G_t - G_t.mean()) / (G_t.std() + 1e-8)
            loss = -(log_probs * w.float()).mean()
        elif slip != "value not detached after its step" or value is None:
            b = 20.0 if slip == "b 20" else config.baseline_value
            loss = reinforce_loss(log_probs, G_t, config.baseline, b, values)
        if slip == "sign":
            loss = -loss
        if slip == "graph kept":
            running = running + loss
            opt.zero_grad()
            running.backward()
            opt.step()
        elif slip == "no zero_grad":
            loss.backward()
            opt.step()
        elif slip == "zero_grad between":
            loss.backward()
            opt.zero_grad()
            opt.step()
        elif slip == "step before backward":
            opt.step()
            opt.zero_grad()
            loss.backward()
        elif slip == "no step":
            opt.zero_grad()
            loss.backward()
        else:
            opt.zero_grad()
            loss.backward()
            if slip == "sync before step":
                policy.sync()
            opt.step()
        if slip not in ("no sync", "sync before step"):
            policy.sync()
        if slip == "length":
            episode_returns.append(float(len(rewards)))
        elif slip == "G_0":
            episode_returns.append(float(G[0]))
        elif slip == "tensors":
            episode_returns.append(torch.tensor(float(sum(rewards))))
        elif slip != "append per step":
            episode_returns.append(float(sum(rewards)))
    return None if slip == "no return" else episode_returns


def with_slip(slip):
    def fn(config, seed, episodes):
        return student(config, seed, episodes, slip)

    fn.__name__ = f"student_{slip}"
    return fn


def verdict(fn):
    return evaluate("reinforce", fn, REINFORCE_CASES)


# --------------------------------------------------------------------- right loops
def per_step_log_probs(config, seed, episodes):
    """Right: the template's way, log pi computed step by step with torch while the episode runs."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    env = make_env(config.env_id, config.env_kwargs, config.wrappers)
    policy = make_policy(config.policy, n_obs=4, **config.policy_kwargs)
    opt = torch.optim.Adam(policy.parameters(), lr=config.lr)
    value = value_opt = None
    if config.baseline == "value":
        value = ValueBaseline(4)
        value_opt = torch.optim.Adam(value.parameters(), lr=config.value_lr)
    episode_returns = []
    obs, _ = env.reset(seed=seed)
    for episode in range(episodes):
        if episode:
            obs, _ = env.reset()
        policy.sync()  # at the start of each episode: the same as after the previous step
        log_probs, states, rewards, done = [], [], [], False
        while not done:
            z, action = policy.sample(obs, rng)
            s = torch.tensor(obs, dtype=torch.float32)[None]
            log_probs.append(policy.log_prob(s, torch.tensor(z, dtype=torch.float32)[None]))
            states.append(obs)
            obs, reward, terminated, truncated, _ = env.step(action)
            rewards.append(reward)
            done = terminated or truncated
        G = discounted_returns_float32(rewards, config.gamma)
        log_probs = torch.cat(log_probs)
        values = None if value is None else value(torch.tensor(np.array(states), dtype=torch.float32))
        loss = reinforce_loss(log_probs, torch.tensor(G), config.baseline, config.baseline_value, values)
        opt.zero_grad()
        loss.backward()
        opt.step()
        if value is not None:  # the critic after the policy: the same, its values were taken before its step
            value_loss = torch.nn.functional.mse_loss(values, torch.tensor(G, dtype=torch.float32))
            value_opt.zero_grad()
            value_loss.backward()
            value_opt.step()
        episode_returns.append(np.sum(rewards))
    return np.array(episode_returns)


@pytest.mark.parametrize("fn", [with_slip(None), per_step_log_probs, reference_reinforce], ids=lambda f: f.__name__)
def test_right_loops_pass(fn):
    v = verdict(fn)
    assert v.passed, v.message


WRONG = [
    # the episodes
    ("deterministic", "policy's mean"),
    ("state after", "the ones after each step"),
    ("lists kept", "carry over from episode to episode"),
    ("ignore truncated", "time limit"),
    ("unseeded reset", "the first reset had no seed"),
    ("reset seed 0", "seed=0, not the seed argument"),
    ("reseed every episode", "every episode was reset with seed=seed"),
    ("extra reset", "reset once more than there are episodes"),
    ("no reset", "not reset between episodes"),
    ("own rng", "two runs from the same seed gave different returns"),
    # the returns-to-go and the loss
    ("gamma 1", "not discounted"),
    ("gamma 0.98", "gamma = 0.98, not config.gamma"),
    ("gamma 0.99", "gamma = 0.99, not config.gamma"),
    ("total return", "whole episode's return"),
    ("b 20", "baseline was 20"),
    ("unbiased std", "T - 1"),
    ("z flat", "shape (T,)"),
    ("float64", "float64"),
    ("no grad", "no gradient"),
    # the update
    ("sign", "wrong way"),
    ("no zero_grad", "gradients added up"),
    ("zero_grad between", "weights never changed"),
    ("no step", "weights never changed"),
    ("step before backward", "backward() ran through weights that opt.step() had already changed"),
    ("graph kept", "earlier episode's graph"),
    ("no sync", "kept acting with its initial weights"),
    ("sync before step", "one update behind"),
    # the critic
    ("value not detached", "critic also learned from the policy's loss"),
    ("value not detached after its step", "critic also learned from the policy's loss"),
    ("no critic step", "critic never learned"),
    ("critic no zero_grad", "critic's gradients added up"),
    ("critic sum", "not the sum"),
    ("critic abs", "squared errors"),
    ("critic unsquared", "squared errors"),
    ("values after step", "computed again after the critic's step"),
    # what it returns
    ("length", "episode's length"),
    ("G_0", "G_0, the discounted return"),
    ("config.episodes", "config.episodes"),
    ("append per step", "append one return per episode"),
    ("tensors", "torch tensors"),
    ("no return", "returned None"),
]


@pytest.mark.parametrize("slip, expected", WRONG, ids=[w[0] for w in WRONG])
def test_wrong_loops_get_their_hint(slip, expected):
    v = verdict(with_slip(slip))
    assert not v.passed, "the check accepted a wrong loop"
    assert expected in v.message, v.message
    assert not v.message.startswith(("your function raised", "not attempted")), v.message


def test_the_hints_are_specific():
    """Each slip's hint is its own: apart from the ones that say the same in other words, no two slips share one."""
    hints = {slip: verdict(with_slip(slip)).message for slip, _ in WRONG}
    same = {("zero_grad between", "no step"), ("value not detached", "value not detached after its step"),
            ("critic abs", "critic unsquared")}
    by_hint: dict[str, set[str]] = {}
    for slip, hint in hints.items():
        by_hint.setdefault(hint, set()).add(slip)
    shared = [tuple(sorted(s)) for s in by_hint.values() if len(s) > 1]
    assert {tuple(sorted(s)) for s in shared} <= {tuple(sorted(s)) for s in same}, shared


def test_not_attempted():
    def stub(config, seed, episodes):
        raise NotImplementedError()

    assert "not attempted yet" in verdict(stub).message


def test_the_check_is_fast():
    import time

    t0 = time.perf_counter()
    assert verdict(with_slip(None)).passed
    assert time.perf_counter() - t0 < 5.0


# ------------------------------------------------------------ the check's own parts
@pytest.mark.parametrize("baseline", ["none", "constant", "normalised", "value"])
def test_simulate_without_a_slip_is_train(baseline):
    for config in (ReinforceConfig(baseline=baseline, test_episodes=0),
                   ReinforceConfig(baseline=baseline, test_episodes=0, wrappers=PENALTY, gamma=0.9)):
        assert _simulate(config, 3, 6) == train(replace(config, episodes=6), 3)["returns"]


def test_every_slip_shows_in_some_case():
    """A slip whose replay equals train's returns in every case could never be named."""
    from helpers.checks.nb02 import _agree

    configs = [c for c in _case_configs()]
    for slip in LOOP_SLIPS:
        shown = False
        for config, seed, episodes in configs:
            if slip not in _slips_for(config):
                continue
            want = np.array(reference_reinforce(config, seed, episodes))
            try:
                got = np.array(_simulate(config, seed, episodes, slip))
            except RuntimeError:
                continue
            shown = shown or not _agree(got, want)
        assert shown, f"{slip} never shows in the check's cases"


def _case_configs():
    """The (config, seed, episodes) of each loop case, read back from the cases' closures."""
    out = []
    for case in REINFORCE_CASES:
        cells = dict(zip(case.__code__.co_freevars, (c.cell_contents for c in case.__closure__), strict=True))
        out.append((cells["config"], cells["seed"], cells["episodes"]))
    return out


def test_the_watch_leaves_the_classes_as_they_were():
    from helpers.checks.nb02 import _watching
    from helpers.envs import ContinuousCartPoleEnv

    reset, sync = ContinuousCartPoleEnv.reset, GaussianPolicy.sync
    with _watching(ReinforceConfig()) as seen:
        env = make_env("ContinuousCartPole-v0")
        env.reset(seed=4)
        env.reset()
        make_policy("gaussian", n_obs=4).sync()
    assert seen.resets == [4, None] and seen.syncs == 2  # one when the policy is built, one called
    assert ContinuousCartPoleEnv.reset is reset and GaussianPolicy.sync is sync
    with pytest.raises(ZeroDivisionError), _watching(ReinforceConfig()):
        1 / 0  # noqa: B018
    assert ContinuousCartPoleEnv.reset is reset and GaussianPolicy.sync is sync


def test_the_reference_is_trains_returns_and_whose_says_so():
    config = replace(ReinforceConfig(baseline="constant"), episodes=1000)
    assert reference_reinforce(config, 2, 5) == train(replace(config, episodes=5, test_episodes=0), 2)["returns"]
    assert EXERCISES["reinforce"][0] == "nb02"
    reference, _ = lookup("reinforce")
    assert whose(reference) == "reference" and whose(with_slip(None)) == "yours"


def test_a_failed_check_falls_back_to_the_reference(capsys, monkeypatch):
    monkeypatch.delenv("PG_STRICT", raising=False)
    fn = exercise("reinforce", with_slip("no sync"))
    assert fn is reference_reinforce
    err = capsys.readouterr().err
    assert err.startswith("[not yet] reinforce: the policy kept acting with its initial weights")


def test_returns_no_single_slip_explains_get_the_episode_where_the_runs_part():
    def patchwork(config, seed, episodes):  # the first half of the sign slip's returns, then the no-zero_grad slip's
        half = episodes // 2
        return student(config, seed, episodes, "sign")[:half] + student(config, seed, episodes, "no zero_grad")[half:]

    v = verdict(patchwork)
    assert not v.passed
    assert v.message.startswith("episode 2 differs from train's") and "the first 1 agree" in v.message, v.message


def test_a_first_episode_that_differs_says_what_matters_before_any_update():
    def pushes_the_other_way(config, seed, episodes):
        torch.manual_seed(seed)
        rng = np.random.default_rng(seed)
        env = make_env(config.env_id, config.env_kwargs, config.wrappers)
        policy = make_policy(config.policy, n_obs=4, **config.policy_kwargs)
        out = []
        for episode in range(episodes):
            obs, _ = env.reset(seed=seed) if episode == 0 else env.reset()
            rewards, done = [], False
            while not done:
                _, action = policy.sample(obs, rng)
                obs, reward, terminated, truncated, _ = env.step(-action)
                rewards.append(reward)
                done = terminated or truncated
            out.append(float(sum(rewards)))
        return out

    v = verdict(pushes_the_other_way)
    assert not v.passed and v.message.startswith("your first episode already differs from train's"), v.message
