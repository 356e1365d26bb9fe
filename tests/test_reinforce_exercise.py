"""Exercise 3 of notebook 02, the REINFORCE loop: its check passes right loops and names each usual slip.

Every loop here is written as a student writes it in the notebook (the cell's given lines, then the loop),
calling the notebook's own ``discounted_returns`` and ``reinforce_loss`` (their solutions); each wrong loop
has one slip and must get that slip's hint.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any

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
@dataclass
class Run:
    """What the student's loop works with: the cell's given lines, then the current episode's lists and tensors.

    ``do`` is the table of steps this run takes (``RIGHT``, with one slip's steps put in, see ``SLIPS``).
    """

    config: ReinforceConfig
    seed: int
    do: dict[str, Callable[..., Any]]
    env: Any = None
    policy: Any = None
    opt: Any = None
    rng: Any = None
    value: Any = None
    value_opt: Any = None
    episode_returns: list = field(default_factory=list)
    running: Any = 0.0  # the "graph kept" slip's sum of the losses
    episode: int = 0
    obs: Any = None
    states: list = field(default_factory=list)  # (the "lists kept" slip: created once, outside the loop)
    zs: list = field(default_factory=list)
    rewards: list = field(default_factory=list)
    G: Any = None
    G_t: Any = None
    states_t: Any = None
    log_probs: Any = None
    values: Any = None
    value_loss: Any = None
    loss: Any = None


def set_up(run):
    """The cell's given lines: the seeds, the env, the policy and its optimiser, the critic for baseline='value'."""
    config = run.config
    torch.manual_seed(run.seed)
    run.rng = np.random.default_rng(run.seed)
    run.env = make_env(config.env_id, config.env_kwargs, config.wrappers)
    run.policy = make_policy(config.policy, n_obs=4, **config.policy_kwargs)
    run.opt = torch.optim.Adam(run.policy.parameters(), lr=config.lr)
    if config.baseline == "value":
        run.value = ValueBaseline(4)
        run.value_opt = torch.optim.Adam(run.value.parameters(), lr=config.value_lr)


def reset(run):
    """The first episode from the seeded reset, each later one from a reset without a seed."""
    run.obs, _ = run.env.reset(seed=run.seed) if run.episode == 0 else run.env.reset()


def extra_reset(run):
    """A seeded reset before the loop, then an unseeded one at the start of every episode."""
    if run.episode == 0:
        run.env.reset(seed=run.seed)
    run.obs, _ = run.env.reset()


def clear(run):
    run.states, run.zs, run.rewards = [], [], []


def play(run):
    """One episode: act, step, store the state the action was chosen in, its z and the reward."""
    rng = run.do["rng"](run)
    done = False
    while not done:
        z, action = run.do["act"](run, rng)
        before = run.obs
        run.obs, reward, terminated, truncated, _ = run.env.step(action)
        run.states.append(run.do["stored"](before, run.obs))
        run.zs.append(z)
        run.rewards.append(reward)
        done = run.do["done"](terminated, truncated)
        run.do["each_step"](run)


def deterministic(run, rng):
    z = action = run.policy.deterministic(run.obs)
    return z, action


def returns_to_go(run, gamma=None):
    """G from the notebook's discounted_returns (with ``gamma`` for config.gamma, for the gamma slips)."""
    run.G = discounted_returns(run.rewards, run.config.gamma if gamma is None else gamma)


def total_return(run):
    run.G = np.full(len(run.rewards), float(sum(run.rewards)))


def log_probs(run, dtype=torch.float32, flat=False, grad=True):
    """The states as a tensor (of ``dtype``), the z's (flattened to (T,) if ``flat``), log pi (under no_grad if not
    ``grad``) and G as a tensor."""
    run.states_t = torch.as_tensor(np.asarray(run.states), dtype=dtype)
    zs = np.asarray(run.zs)
    zs_t = torch.as_tensor(zs.reshape(-1) if flat else zs, dtype=torch.float32)
    with torch.no_grad() if not grad else contextlib.nullcontext():
        run.log_probs = run.policy.log_prob(run.states_t, zs_t)
    run.G_t = torch.as_tensor(run.G)


def mse(err):
    return (err**2).mean()


def critic(run, loss=mse, zero_grad=True, step=True, again=False):
    """The critic's values and its update: ``loss`` of the errors, with or without zero_grad and step; with
    ``again`` the values are computed again after the step."""
    if run.value is None:
        return
    run.values = run.value(run.states_t)
    run.value_loss = loss(torch.as_tensor(run.G, dtype=torch.float32) - run.values)
    if step:
        if zero_grad:
            run.value_opt.zero_grad()
        run.value_loss.backward()
        run.value_opt.step()
    if again:
        run.values = run.value(run.states_t)


def critic_left_to_the_joint_backward(run):
    """The critic's values and loss, its update left to one backward through both losses."""
    critic(run, step=False)


def loss(run, b=None):
    """The notebook's reinforce_loss (with ``b`` for config.baseline_value, for the "b 20" slip)."""
    b = run.config.baseline_value if b is None else b
    run.loss = reinforce_loss(run.log_probs, run.G_t, run.config.baseline, b, run.values)


def flipped_loss(run):
    loss(run)
    run.loss = -run.loss


def unbiased_std_loss(run):
    w = (run.G_t - run.G_t.mean()) / (run.G_t.std() + 1e-8)
    run.loss = -(run.log_probs * w.float()).mean()


def values_not_detached_loss(run):
    run.loss = -(run.log_probs * (run.G_t.float() - run.values)).mean()


def update(run):
    run.opt.zero_grad()
    run.loss.backward()
    run.opt.step()


def joint_update(run):
    """One backward through the policy's and the critic's losses, both steps, then the sync."""
    run.opt.zero_grad()
    run.value_opt.zero_grad()
    (run.loss + run.value_loss).backward()
    run.opt.step()
    run.value_opt.step()
    run.policy.sync()


def graph_kept(run):
    run.running = run.running + run.loss
    run.opt.zero_grad()
    run.running.backward()
    run.opt.step()


def no_zero_grad(run):
    run.loss.backward()
    run.opt.step()


def zero_grad_between(run):
    run.loss.backward()
    run.opt.zero_grad()
    run.opt.step()


def step_before_backward(run):
    run.opt.step()
    run.opt.zero_grad()
    run.loss.backward()


def no_step(run):
    run.opt.zero_grad()
    run.loss.backward()


def sync_before_step(run):
    run.opt.zero_grad()
    run.loss.backward()
    run.policy.sync()
    run.opt.step()


def record(run):
    run.episode_returns.append(float(sum(run.rewards)))


def nothing(*args):
    return None


RIGHT = {
    "episodes": lambda run, episodes: episodes,
    "reset": reset,
    "clear": clear,
    "play": play,
    "rng": lambda run: run.rng,
    "act": lambda run, rng: run.policy.sample(run.obs, rng),
    "stored": lambda before, after: before,
    "done": lambda terminated, truncated: terminated or truncated,
    "each_step": nothing,
    "returns": returns_to_go,
    "log_probs": log_probs,
    "critic": critic,
    "loss": loss,
    "update": update,
    "sync": lambda run: run.policy.sync(),
    "record": record,
    "result": lambda run: run.episode_returns,
}
"""The solved exercise cell, step by step."""

EPISODE = ("reset", "clear", "play", "returns", "log_probs", "critic", "loss", "update", "sync", "record")
"""The steps of ``RIGHT`` each episode takes, in this order."""

SLIPS = {
    # the episodes
    "deterministic": {"act": deterministic},
    "state after": {"stored": lambda before, after: after},
    "lists kept": {"clear": nothing},
    "ignore truncated": {"done": lambda terminated, truncated: terminated},
    "unseeded reset": {"reset": lambda run: setattr(run, "obs", run.env.reset()[0])},
    "reset seed 0": {"reset": lambda run: setattr(run, "obs", (run.env.reset(seed=0) if run.episode == 0
                                                                else run.env.reset())[0])},
    "reseed every episode": {"reset": lambda run: setattr(run, "obs", run.env.reset(seed=run.seed)[0])},
    "no reset": {"reset": lambda run: reset(run) if run.episode == 0 else None},
    "extra reset": {"reset": extra_reset},
    "own rng": {"rng": lambda run: np.random.default_rng()},
    # the returns-to-go and the loss
    "gamma 1": {"returns": partial(returns_to_go, gamma=1.0)},
    "gamma 0.98": {"returns": partial(returns_to_go, gamma=0.98)},
    "gamma 0.99": {"returns": partial(returns_to_go, gamma=0.99)},
    "total return": {"returns": total_return},
    "b 20": {"loss": partial(loss, b=20.0)},
    "z flat": {"log_probs": partial(log_probs, flat=True)},
    "float64": {"log_probs": partial(log_probs, dtype=torch.float64)},
    "no grad": {"log_probs": partial(log_probs, grad=False)},
    # the update
    "sign": {"loss": flipped_loss},
    "no zero_grad": {"update": no_zero_grad},
    "zero_grad between": {"update": zero_grad_between},
    "no step": {"update": no_step},
    "step before backward": {"update": step_before_backward},
    "graph kept": {"update": graph_kept},
    "no sync": {"sync": nothing},
    "sync before step": {"update": sync_before_step, "sync": nothing},
    # what it returns
    "length": {"record": lambda run: run.episode_returns.append(float(len(run.rewards)))},
    "G_0": {"record": lambda run: run.episode_returns.append(float(run.G[0]))},
    "config.episodes": {"episodes": lambda run, episodes: run.config.episodes},
    "append per step": {"each_step": record, "record": nothing},
    "tensors": {"record": lambda run: run.episode_returns.append(torch.tensor(float(sum(run.rewards))))},
    "no return": {"result": nothing},
}
"""Each slip: the steps of ``RIGHT`` it does otherwise."""

SLIPS_OF_A_BASELINE = {
    "unbiased std": ("normalised", {"loss": unbiased_std_loss}),
    "value not detached": ("value", {"critic": critic_left_to_the_joint_backward, "loss": values_not_detached_loss,
                                     "update": joint_update, "sync": nothing}),
    "value not detached after its step": ("value", {"loss": values_not_detached_loss}),
    "no critic step": ("value", {"critic": partial(critic, step=False)}),
    "critic no zero_grad": ("value", {"critic": partial(critic, zero_grad=False)}),
    "critic sum": ("value", {"critic": partial(critic, loss=lambda err: (err**2).sum())}),
    "critic abs": ("value", {"critic": partial(critic, loss=lambda err: err.abs().mean())}),
    "critic unsquared": ("value", {"critic": partial(critic, loss=lambda err: err.mean())}),
    "values after step": ("value", {"critic": partial(critic, again=True)}),
}
"""The slips that only change the loop for one baseline: (that baseline, the steps done otherwise)."""


def steps_of(config, slip):
    """The table of steps of the loop with ``slip`` (None: the right loop) for ``config``."""
    baseline, steps = SLIPS_OF_A_BASELINE.get(slip, (config.baseline, SLIPS.get(slip, {})))
    return {**RIGHT, **steps} if baseline == config.baseline else RIGHT


def student(config, seed, episodes, slip=None):
    """The solved exercise cell, with one ``slip`` switched on (None: the right loop)."""
    run = Run(config, seed, steps_of(config, slip))
    set_up(run)
    for episode in range(run.do["episodes"](run, episodes)):
        run.episode = episode
        for step in EPISODE:
            run.do[step](run)
    return run.do["result"](run)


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
        assert _simulate(config, 3, 6) == train(replace(config, episodes=6), 3).returns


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
    assert reference_reinforce(config, 2, 5) == train(replace(config, episodes=5, test_episodes=0), 2).returns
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
