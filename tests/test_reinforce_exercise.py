"""Exercise 3 of notebook 02, the REINFORCE loop: its check passes right loops and names each usual slip.

Every wrong loop is the loop of ``helpers.checks.loop_slips`` (the solved exercise cell as a table of steps) with
one of its slips, calling the notebook's own ``discounted_returns`` and ``reinforce_loss`` (their solutions, not
the references the check replays with); each must get that slip's hint, in three steps.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch
from hint_levels import in_three_steps

from helpers.checks import EXERCISES, evaluate, exercise, lookup, whose
from helpers.checks import loop_slips as loop
from helpers.checks.nb02 import PENALTY, REINFORCE_CASES, _agree, reference_reinforce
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


NOTEBOOK = (discounted_returns, reinforce_loss)


def student(config, seed, episodes, slip=None):
    """The solved exercise cell with one ``slip`` of ``loop_slips.SLIPS`` (None: the right loop)."""
    return loop.play(config, seed, episodes, slip, tools=NOTEBOOK)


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
    ("deterministic", "without exploring"),
    ("state after", "in the state it led to"),
    ("lists kept", "count the earlier episodes too"),
    ("ignore truncated", "past the env's time limit"),
    ("unseeded reset", "first reset is not seeded"),
    ("reset seed 0", "seed=0, not the seed argument"),
    ("reseed every episode", "every episode was reset with seed=seed"),
    ("reseed with seed + episode", "reseeded at every episode"),
    ("no reset", "not reset between episodes"),
    ("extra reset", "reset once more than there are episodes"),
    ("done set once", "had no steps at all"),
    ("own rng", "two runs from the same seed gave different returns"),
    ("rng per episode", "made anew"),
    # the returns-to-go and the loss
    ("gamma 1", "not discounted"),
    ("gamma 0.98", "discount given to discounted_returns: 0.98"),
    ("gamma 0.99", "discount given to discounted_returns: 0.99"),
    ("total return", "whole episode's return"),
    ("b 20", "baseline is written into the loop"),
    ("unbiased std", "T - 1"),
    ("z flat", "shape (T,)"),
    ("float64", "double precision"),
    ("no grad", "carries no gradient"),
    # the update
    ("sign", "wrong way"),
    ("no zero_grad", "gradients add up"),
    ("zero_grad between", "weights never change"),
    ("no step", "weights never change"),
    ("step before backward", "had already changed"),
    ("graph kept", "earlier episode's graph"),
    ("no sync", "initial weights"),
    ("sync before step", "one update behind"),
    # the critic
    ("value not detached", "critic also learns from the policy's loss"),
    ("value not detached after its step", "critic also learns from the policy's loss"),
    ("no critic step", "critic never learns"),
    ("critic no zero_grad", "critic's gradients add up"),
    ("critic sum", "grows with the length of the episode"),
    ("critic abs", "mean squared error"),
    ("critic unsquared", "mean squared error"),
    ("values after step", "from after the critic's step"),
    # what it returns
    ("length", "episode's length"),
    ("G_0", "discounted return"),
    ("config.episodes", "config's number of episodes"),
    ("append per step", "more values than there are episodes"),
    ("tensors", "are torch tensors"),
    ("no return", "gives back nothing"),
]


def test_every_slip_of_the_table_is_a_wrong_answer_here():
    assert sorted(slip for slip, _ in WRONG) == sorted(loop.SLIPS)


@pytest.mark.parametrize("slip, expected", WRONG, ids=[w[0] for w in WRONG])
def test_wrong_loops_get_their_hint_in_three_steps(slip, expected):
    v = verdict(with_slip(slip))
    assert not v.passed, "the check accepted a wrong loop"
    assert expected in v.message, v.message
    assert not v.message.startswith(("your function raised", "not attempted")), v.message
    assert in_three_steps(v.levels) is None, in_three_steps(v.levels)


def test_the_hints_are_specific():
    """Each slip's hint is its own: apart from the ones that say the same in other words, no two slips share one."""
    hints = {slip: verdict(with_slip(slip)).message for slip, _ in WRONG}
    same = {("no step", "zero_grad between"), ("critic abs", "critic unsquared"),
            ("value not detached", "value not detached after its step")}
    by_hint: dict[str, set[str]] = {}
    for slip, hint in hints.items():
        by_hint.setdefault(hint, set()).add(slip)
    shared = {tuple(sorted(s)) for s in by_hint.values() if len(s) > 1}
    assert shared <= same, shared


def test_not_attempted():
    def stub(config, seed, episodes):
        raise NotImplementedError()

    assert "not attempted yet" in verdict(stub).message


# ------------------------------------------------------------ the check's own parts
@pytest.mark.parametrize("baseline", ["none", "constant", "normalised", "value"])
def test_the_loop_without_a_slip_is_train(baseline):
    for config in (ReinforceConfig(baseline=baseline, test_episodes=0),
                   ReinforceConfig(baseline=baseline, test_episodes=0, wrappers=PENALTY, gamma=0.9)):
        want = np.array(train(replace(config, episodes=6), 3).returns)
        assert _agree(np.array(loop.play(config, 3, 6)), want)
        assert _agree(np.array(student(config, 3, 6)), want)


def _case_configs():
    """The (config, seed, episodes) of each loop case, read back from the cases' closures."""
    out = []
    for case in REINFORCE_CASES:
        cells = dict(zip(case.__code__.co_freevars, (c.cell_contents for c in case.__closure__), strict=True))
        out.append((cells["config"], cells["seed"], cells["episodes"]))
    return out


def test_every_replayed_slip_shows_in_some_case():
    """A slip whose replay equals train's returns in every case could never be named."""
    replayed = {name for config, _, _ in _case_configs() for name in loop.replays(config)}
    assert replayed == {name for name, s in loop.SLIPS.items() if s.hint is not None}
    for slip in replayed:
        shown = False
        for config, seed, episodes in _case_configs():
            if slip in loop.replays(config):
                got = np.array(loop.play(config, seed, episodes, slip))
                shown = shown or not _agree(got, np.array(reference_reinforce(config, seed, episodes)))
        assert shown, f"{slip} never shows in the check's cases"


def test_the_watch_sees_resets_steps_syncs_and_generators_and_leaves_the_classes_as_they_were():
    from helpers.envs import ContinuousCartPoleEnv

    saved = (ContinuousCartPoleEnv.reset, ContinuousCartPoleEnv.step, GaussianPolicy.sync, GaussianPolicy.sample)
    rng = np.random.default_rng(0)
    with loop.watching(ReinforceConfig()) as seen:
        env = make_env("ContinuousCartPole-v0")
        env.reset(seed=4)
        obs, _ = env.reset()
        policy = make_policy("gaussian", n_obs=4)
        policy.sync()
        for generator in (rng, rng, np.random.default_rng(1)):
            env.step(policy.sample(obs, generator)[1])
    assert seen.resets == [4, None] and seen.steps == [0, 3] and not seen.empty_episode(finished=False)
    assert loop.Seen(steps=[5, 0, 7, 0]).empty_episode() and not loop.Seen(steps=[5, 6, 7, 0]).empty_episode()
    assert seen.syncs == 2 and len(seen.rngs) == 2  # one sync when the policy is built, one called
    now = (ContinuousCartPoleEnv.reset, ContinuousCartPoleEnv.step, GaussianPolicy.sync, GaussianPolicy.sample)
    assert now == saved
    with pytest.raises(ZeroDivisionError), loop.watching(ReinforceConfig()):
        1 / 0  # noqa: B018
    assert (ContinuousCartPoleEnv.reset, ContinuousCartPoleEnv.step, GaussianPolicy.sync,
            GaussianPolicy.sample) == saved


def test_the_reference_is_trains_returns_and_whose_says_so():
    config = replace(ReinforceConfig(baseline="constant"), episodes=1000)
    assert reference_reinforce(config, 2, 5) == train(replace(config, episodes=5, test_episodes=0), 2).returns
    assert EXERCISES["reinforce"][0] == "nb02"
    reference, _ = lookup("reinforce")
    assert whose(reference) == "reference" and whose(with_slip(None)) == "yours"


def test_a_failed_check_falls_back_to_the_reference(capsys, monkeypatch):
    monkeypatch.delenv("PG_STRICT", raising=False)
    monkeypatch.delenv("NBGRADER_EXECUTION", raising=False)
    fn = exercise("reinforce", with_slip("no sync"))
    assert fn is reference_reinforce
    err = capsys.readouterr().err
    assert err.startswith("[not yet] reinforce: the policy kept acting with its initial weights"), err
    assert "policy.sync()" not in err  # the fix waits for the third run


def test_returns_no_single_slip_explains_get_the_episode_where_the_runs_part():
    def patchwork(config, seed, episodes):  # the sign slip's update in the first half, then the no-zero_grad slip's
        def update(run):
            if run.episode < episodes // 2:
                run.loss = -run.loss
                loop.update(run)
            else:
                loop.update(run, order=("backward", "step"))

        return loop.play(config, seed, episodes, tools=NOTEBOOK, steps={"update": update})

    v = verdict(patchwork)
    assert not v.passed and in_three_steps(v.levels) is None, v.levels
    assert v.levels[1].startswith("episode 2 differs") and "the first 1 agree" in v.levels[1], v.message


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
    assert not v.passed and v.levels[0].startswith("the very first episode already differs"), v.message
