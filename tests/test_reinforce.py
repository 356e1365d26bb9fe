"""REINFORCE's pieces: returns, weights, policy log-probs, the trainer, the numpy fast path."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import torch
from torch.distributions import Normal

import helpers.reinforce as R
from helpers.discrete import EpsilonGreedyPolicy, SoftmaxPolicy
from helpers.policies import GaussianPolicy, NumpyMLP, Policy, ValueBaseline, mlp
from helpers.registry import make_policy
from helpers.reinforce import ReinforceConfig, episode_weights, reinforce_loss, train
from helpers.results import TrainResult
from helpers.returns import discounted_returns, normalise
from helpers.wrappers import make_env


def test_discounted_returns_by_hand():
    np.testing.assert_allclose(discounted_returns([1, 1, 1], 0.5), [1.75, 1.5, 1.0])
    np.testing.assert_allclose(discounted_returns([0, 0, 2], 0.9), [2 * 0.81, 1.8, 2.0])
    assert discounted_returns([], 0.9).shape == (0,)


def test_discounted_returns_bad_input():
    with pytest.raises(ValueError, match="gamma"):
        discounted_returns([1.0], 1.5)
    with pytest.raises(ValueError, match="shape"):
        discounted_returns(np.ones((2, 2)), 0.9)


def test_normalised_returns_are_standardised_but_not_bounded():
    g = discounted_returns(np.ones(200), 0.98)
    n = normalise(g)
    assert abs(n.mean()) < 1e-9 and abs(n.std() - 1) < 1e-6
    assert n.min() < -1.0  # not confined to [-1, 1]


def test_episode_weights_variants():
    g = np.array([3.0, 2.0, 1.0])
    np.testing.assert_array_equal(episode_weights(g, "none"), g)
    np.testing.assert_array_equal(episode_weights(g, "constant", 20.0), g - 20)
    np.testing.assert_allclose(episode_weights(g, "normalised"), (g - 2) / np.std(g), rtol=1e-6)
    np.testing.assert_array_equal(episode_weights(g, "value", values=np.ones(3)), g - 1)
    with pytest.raises(ValueError):
        episode_weights(g, "value")


def test_template_policy_shape_and_init():
    torch.manual_seed(0)
    p = GaussianPolicy()
    l1, l2 = p.mean_net[0], p.mean_net[2]
    assert (l1.in_features, l1.out_features, l2.out_features) == (4, 64, 1)
    assert torch.all(l1.bias == 0) and torch.all(l2.bias == 0)
    assert 0.8 < l1.weight.std().item() < 1.3  # N(0, 1), not PyTorch's default (std 0.29 here)
    assert math.isclose(p.log_sigma.exp().item() ** 2, 5.0, rel_tol=1e-6)
    assert list(p.parameters()) == list(p.mean_net.parameters())  # sigma is not learned


def test_log_prob_matches_torch_normal():
    torch.manual_seed(1)
    p = GaussianPolicy(sigma2=2.0)
    obs = torch.randn(7, 4)
    z = torch.randn(7, 1) * 3
    want = Normal(p.mean_net(obs), math.sqrt(2.0)).log_prob(z).sum(-1)
    torch.testing.assert_close(p.log_prob(obs, z), want)


def test_numpy_copy_matches_torch():
    torch.manual_seed(2)
    net = mlp(4, 64, 1)
    x = np.random.default_rng(0).normal(size=4)
    want = net(torch.as_tensor(x, dtype=torch.float32)).detach().numpy()
    np.testing.assert_allclose(NumpyMLP(net)(x), want, rtol=1e-4, atol=1e-4)


def test_sync_after_step_refreshes_numpy_copy():
    torch.manual_seed(3)
    p = GaussianPolicy()
    x = np.ones(4)
    before = p.deterministic(x).copy()
    with torch.no_grad():
        p.mean_net[2].bias += 1.0
    np.testing.assert_array_equal(p.deterministic(x), before)  # stale until sync
    p.sync()
    np.testing.assert_allclose(p.deterministic(x), before + 1.0, rtol=1e-6)


@pytest.mark.parametrize("name", ["gaussian", "softmax", "beta"])
def test_sync_makes_the_numpy_copy_act_as_the_trained_network(name):
    """After optimiser steps, sync brings the numpy copy to the network's new weights: its forward pass is the
    torch network's (float64 against float32) and a fresh copy's."""
    torch.manual_seed(7)
    p = make_policy(name)
    net = p.pref_net if name == "softmax" else p.net if name == "beta" else p.mean_net
    copy = p._pref_np if name == "softmax" else p._net_np if name == "beta" else p._mean_np
    opt = torch.optim.Adam(p.parameters(), lr=0.1)
    obs, z = torch.randn(9, 4), torch.rand(9, 2 if name == "softmax" else 1)
    if name == "softmax":
        z[:, 0] = (z[:, 0] > 0.5).float()
    x = np.array([0.03, -0.2, 0.05, 0.4])
    before = copy(x)
    for _ in range(3):
        opt.zero_grad()
        (-p.log_prob(obs, z).mean()).backward()
        opt.step()
        p.sync()
    after = copy(x)
    assert not np.allclose(after, before)  # the steps moved the weights: the test can fail
    with torch.no_grad():
        np.testing.assert_allclose(after, net(torch.as_tensor(x, dtype=torch.float32)).numpy(), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(after, NumpyMLP(net)(x), rtol=1e-12)


def test_policy_defaults_record_nothing_and_only_epsilon_greedy_weighs_its_steps():
    obs, z = torch.zeros(3, 4), torch.zeros(3, 2)
    assert not any(hasattr(p, "importance_weights") for p in (Policy(), GaussianPolicy(), SoftmaxPolicy()))
    assert Policy().diagnostics(obs, z) == {} and GaussianPolicy().diagnostics(obs, z[:, :1]) == {}
    assert SoftmaxPolicy().diagnostics(obs, z).keys() == {"entropy"}  # the discrete policies override both
    eg = EpsilonGreedyPolicy(epsilon=0.5)
    z = torch.tensor([[0.0, 0.75], [1.0, 0.25], [1.0, 0.75]])
    rho = eg.importance_weights(obs, z)
    assert rho.shape == (3,)
    torch.testing.assert_close(rho, eg.log_prob(obs, z).exp() / z[:, 1])
    assert eg.diagnostics(obs, z).keys() == {"entropy", "softmax_entropy", "mean_rho", "rho_ess_share",
                                             "exploratory_rho_share"}


def test_reinforce_loss_is_the_formula_of_each_baseline():
    """-(1/T) sum_t w_t log pi_t with w_t = episode_weights(G, baseline, b, V), a constant: value and gradient."""
    torch.manual_seed(6)
    G = discounted_returns(np.ones(40), 0.98)
    v = torch.randn(40) + 20
    for baseline in ("none", "constant", "normalised", "value", "centred", "scaled", "constant_scaled"):
        values = v.numpy().astype(np.float64) if baseline == "value" else None
        w = torch.as_tensor(episode_weights(G, baseline, 7.0, values), dtype=torch.float32)
        lp = torch.randn(40, requires_grad=True)
        got = reinforce_loss(lp, G, baseline, 7.0, v)
        (got_grad,) = torch.autograd.grad(got, lp)
        torch.testing.assert_close(got, -(lp * w).mean())
        torch.testing.assert_close(got_grad, -w / 40)
    v_grad = v.clone().requires_grad_()
    reinforce_loss(torch.randn(40, requires_grad=True), G, "value", values=v_grad).backward()
    assert v_grad.grad is None  # the critic's values are a constant of the policy's loss
    with pytest.raises(ValueError, match="shape"):
        reinforce_loss(torch.zeros(39), G, "none")


def test_stopwatch_leaves_out_the_time_spent_paused(monkeypatch):
    """train's clock: what runs inside ``paused()`` (an on_update hook) is not training time (a fake clock)."""
    now = [100.0]
    monkeypatch.setattr(R.time, "perf_counter", lambda: now[0])
    clock = R.Stopwatch()
    now[0] += 2.0
    with clock.paused():
        now[0] += 5.0
    now[0] += 1.0
    assert clock.seconds() == pytest.approx(3.0)
    with pytest.raises(RuntimeError), clock.paused():  # a hook that fails is still left out
        now[0] += 4.0
        raise RuntimeError
    assert clock.seconds() == pytest.approx(3.0)


def _box(config: ReinforceConfig, seed: int, episodes: int) -> tuple[list[float], list[float]]:
    """train's loop written out plainly, its loss from reinforce_loss: the returns and gradient norms."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    env = make_env(config.env_id, config.env_kwargs, config.wrappers)
    policy = make_policy(config.policy, n_obs=4, **config.policy_kwargs)
    opt = torch.optim.Adam(policy.parameters(), lr=config.lr)
    value = ValueBaseline(4) if config.baseline == "value" else None
    value_opt = torch.optim.Adam(value.parameters(), lr=config.value_lr) if value is not None else None
    returns, norms = [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed) if episode == 0 else env.reset()
        states, zs, rewards, done = [], [], [], False
        while not done:
            z, action = policy.sample(obs, rng)
            states.append(obs)
            zs.append(z)
            obs, reward, terminated, truncated, _ = env.step(action)
            rewards.append(reward)
            done = terminated or truncated
        G = discounted_returns(rewards, config.gamma)
        states_t = torch.as_tensor(np.asarray(states), dtype=torch.float32)
        zs_t = torch.as_tensor(np.asarray(zs), dtype=torch.float32)
        values = None
        if value is not None:
            values = value(states_t)
            value_loss = ((torch.as_tensor(G, dtype=torch.float32) - values) ** 2).mean()
            value_opt.zero_grad()
            value_loss.backward()
            value_opt.step()
        loss = reinforce_loss(policy.log_prob(states_t, zs_t), G, config.baseline, config.baseline_value, values)
        opt.zero_grad()
        loss.backward()
        norms.append(float(torch.sqrt(sum((p.grad**2).sum() for p in policy.parameters()))))  # the plain formula
        opt.step()
        policy.sync()
        returns.append(float(np.sum(rewards)))
    return returns, norms


@pytest.mark.parametrize("config", [
    ReinforceConfig(baseline="value", wrappers=(("action_penalty", {"coef": 0.05, "kind": "power"}),)),
    ReinforceConfig(baseline="normalised", env_id="CartPole-v1", policy="egreedy", policy_kwargs={"epsilon": 0.3}),
], ids=["gaussian-value-penalty", "egreedy-behaviour"])
def test_train_is_the_box_with_reinforce_loss(config):
    """train's returns are those of the plain loop through reinforce_loss (an epsilon-greedy behaviour gets the
    plain, uncorrected update), its gradient norms the plain formula's (to float32 rounding: the norm's additions
    may come in another order)."""
    r = train(replace(config, episodes=5, test_episodes=0), seed=2)
    returns, norms = _box(config, seed=2, episodes=5)
    assert r.returns == returns
    np.testing.assert_allclose(r.extras["grad_norms"], norms, rtol=1e-6)


def test_train_takes_its_loss_from_reinforce_loss(monkeypatch):
    """One formula, one place: a reinforce_loss that doubles the loss doubles train's first gradient, exactly."""
    cfg = ReinforceConfig(baseline="normalised", episodes=3, test_episodes=0)
    plain = train(cfg, seed=1).extras["grad_norms"]
    calls = []

    def doubled(*args, **kwargs):
        calls.append(args)
        return 2 * reinforce_loss(*args, **kwargs)

    monkeypatch.setattr(R, "reinforce_loss", doubled)
    assert train(cfg, seed=1).extras["grad_norms"][0] == 2 * plain[0] and len(calls) == 3


def test_bad_config_and_policy():
    with pytest.raises(ValueError, match="baseline"):
        ReinforceConfig(baseline="mean")
    with pytest.raises(ValueError, match="gamma"):
        ReinforceConfig(gamma=2.0)
    with pytest.raises(ValueError, match=r"unknown policy 'laplace'; known: \['beta', 'egreedy', 'gaussian', "):
        make_policy("laplace")
    with pytest.raises(ValueError, match="sigma2"):
        GaussianPolicy(sigma2=0.0)


@pytest.mark.parametrize("baseline", ["none", "constant", "normalised", "value"])
def test_train_tiny_budget(baseline):
    r = train(ReinforceConfig(baseline=baseline, episodes=5, test_episodes=3), seed=0)
    assert isinstance(r, TrainResult) and r.evaluations is None and r.solved_step is None
    x = r.extras
    assert len(r.returns) == len(r.lengths) == len(x["grad_norms"]) == 5
    assert r.returns == r.lengths  # reward 1 per step
    assert r.steps == sum(r.lengths) and r.seconds > 0
    assert len(r.test_returns) == 3 and r.test_return == np.mean(r.test_returns)
    assert all(0 <= c <= 1 for c in x["clip_fraction"])
    assert all(a <= q + 1e-12 for a, q in zip(x["mean_abs_applied_force"], x["mean_abs_requested_force"], strict=True))
    assert sorted(x) == ["clip_fraction", "grad_norms", "mean_abs_applied_force", "mean_abs_requested_force"]


def test_same_seed_same_curve_other_seed_other_curve():
    cfg = ReinforceConfig(baseline="constant", episodes=20, test_episodes=2)
    a, b, c = train(cfg, 4), train(cfg, 4), train(cfg, 5)
    assert (a.returns, a.extras["grad_norms"], a.test_returns) == (b.returns, b.extras["grad_norms"], b.test_returns)
    assert a.returns != c.returns


def test_learning_happens():
    """300 episodes with a value baseline beat the barely trained policy by half on every seed tried."""
    for seed in range(3):
        trained = train(ReinforceConfig(baseline="value", episodes=300, test_episodes=10), seed=seed)
        untrained = train(ReinforceConfig(baseline="value", episodes=1, test_episodes=10), seed=seed)
        assert trained.test_return > 1.5 * untrained.test_return


def test_descending_the_loss_raises_the_log_prob_of_good_actions():
    torch.manual_seed(0)
    p = GaussianPolicy()
    obs = torch.zeros(1, 4)
    z = torch.tensor([[1.0]])
    before = p.log_prob(obs, z).item()
    opt = torch.optim.SGD(p.parameters(), lr=1e-3)
    loss = -(p.log_prob(obs, z) * torch.tensor([5.0])).mean()
    loss.backward()
    opt.step()
    assert p.log_prob(obs, z).item() > before


# ------------------------------------------------ the numpy copy and the returns: what torch and the recursion do
@pytest.mark.parametrize("net", [
    lambda: mlp(4, 64, 1),
    lambda: mlp(4, 64, 2, init="default"),
    lambda: torch.nn.Sequential(torch.nn.Tanh(), torch.nn.Linear(3, 16), torch.nn.ReLU(), torch.nn.Tanh(),
                                torch.nn.Linear(16, 5), torch.nn.Tanh(), torch.nn.Linear(5, 2)),
])
def test_numpy_forward_is_the_networks(net):
    """NumpyMLP's forward pass is the torch network's (float64 against float32), on inputs of every scale; it never
    writes into the caller's array."""
    torch.manual_seed(4)
    net = net()
    m = NumpyMLP(net)
    rng = np.random.default_rng(0)
    n_in = net[0].in_features if isinstance(net[0], torch.nn.Linear) else 3
    for scale in (0.05, 1.0, 30.0):
        for dtype in (np.float64, np.float32):
            x = (scale * rng.normal(size=n_in)).astype(dtype)
            x0 = x.copy()
            got = m(x)
            with torch.no_grad():
                want = net(torch.as_tensor(x, dtype=torch.float32)).numpy()
            assert got.dtype == np.float64
            np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-4 * scale)
            np.testing.assert_array_equal(x, x0)


def test_numpy_forward_one_expression_is_the_loop_bit_for_bit():
    """The one-expression forward of Linear - ReLU - Linear gives the loop's numbers exactly (every trainer acts
    with it, so a cached run and a fresh one agree), and follows the weights after a refresh."""
    torch.manual_seed(5)
    net = mlp(4, 64, 1)
    m = NumpyMLP(net)
    assert m._forward != m._loop  # the compiled expression, not the loop
    rng = np.random.default_rng(1)
    for _ in range(200):
        x = rng.normal(size=4) * rng.choice([0.01, 1.0, 50.0])
        np.testing.assert_array_equal(m(x), m._loop(x))
    with torch.no_grad():
        net[0].weight.mul_(-2.0)
    x = rng.normal(size=4)
    before = m(x)
    m.refresh()
    assert not np.array_equal(m(x), before)
    np.testing.assert_array_equal(m(x), m._loop(x))
    tanh_net = NumpyMLP(torch.nn.Sequential(torch.nn.Linear(4, 8), torch.nn.Tanh(), torch.nn.Linear(8, 2)))
    assert tanh_net._forward == tanh_net._loop  # any other stack runs the loop


def test_numpy_copy_refuses_what_it_cannot_copy():
    with pytest.raises(TypeError, match="cannot copy a Sigmoid"):
        NumpyMLP(torch.nn.Sequential(torch.nn.Linear(2, 2), torch.nn.Sigmoid()))
    with pytest.raises(TypeError, match="with a bias only"):
        NumpyMLP(torch.nn.Sequential(torch.nn.Linear(2, 2, bias=False)))


def test_discounted_returns_is_the_float64_recursion():
    def recursion(r, gamma):  # G_t = r_t + gamma G_{t+1}, in float64
        out, g = np.empty(len(r)), 0.0
        for t in range(len(r) - 1, -1, -1):
            g = float(r[t]) + float(gamma) * g
            out[t] = g
        return out

    rng = np.random.default_rng(1)
    for T in (0, 1, 2, 37, 500):
        for gamma in (0.0, 0.5, 0.98, 1.0, 1, np.float32(0.98), np.float64(0.9)):
            r = rng.normal(size=T) * rng.choice([1e-300, 1.0, 1e300])
            got = discounted_returns(list(r), gamma)
            assert got.dtype == np.float64 and got.shape == (T,)
            np.testing.assert_allclose(got, recursion(r, gamma), rtol=1e-12, atol=0)
    np.testing.assert_allclose(discounted_returns([1.0, 1.0, 1.0], 0.5), [1.75, 1.5, 1.0])


def test_gaussian_sample_is_mean_plus_sigma_times_standard_normal():
    torch.manual_seed(5)
    p = GaussianPolicy(sigma2=3.0)
    rng, ref = np.random.default_rng(7), np.random.default_rng(7)
    for obs in np.random.default_rng(8).normal(size=(200, 4)):
        z, a = p.sample(obs, rng)
        with torch.no_grad():
            mu = p.mean_net(torch.as_tensor(obs, dtype=torch.float32)).numpy()
        assert z is a and z.shape == (1,)
        np.testing.assert_allclose(z, mu + np.sqrt(3.0) * ref.standard_normal(1), rtol=1e-5, atol=1e-5)
    assert rng.random() == ref.random()  # one draw per step


def test_total_steps_stops_at_the_end_of_the_episode_that_reaches_it():
    free = train(ReinforceConfig(episodes=8, test_episodes=0), seed=0)
    ends = np.cumsum(free.lengths)
    budget = int(ends[2]) - 5  # reached during the third episode, not at its end
    capped = train(ReinforceConfig(episodes=8, total_steps=budget, test_episodes=0), seed=0)
    assert capped.lengths == free.lengths[:3]  # the third episode is finished, not cut, and nothing after it
    assert capped.steps == ends[2] > budget
    exact = train(ReinforceConfig(episodes=8, total_steps=int(ends[1]), test_episodes=0), seed=0)
    assert exact.lengths == free.lengths[:2]  # a budget reached on an episode's last step stops there
    first = train(ReinforceConfig(episodes=2, total_steps=10**6, test_episodes=0), seed=0)
    assert first.lengths == free.lengths[:2]  # episodes still caps the run
    seen = []
    train(ReinforceConfig(episodes=8, total_steps=budget, test_episodes=0), seed=0,
          on_update=lambda steps, policy: seen.append(steps))
    assert seen == list(ends[:3])


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "100"])
def test_total_steps_rejects_bad_values(bad):
    with pytest.raises(ValueError, match="total_steps must be None or a positive integer"):
        ReinforceConfig(total_steps=bad)


def test_total_steps_is_in_the_cache_key_only_when_set():
    assert "total_steps" not in ReinforceConfig().to_dict()  # runs by episodes keep their cache keys
    assert ReinforceConfig(total_steps=500).to_dict()["total_steps"] == 500


def test_finished_is_the_episode_budget_or_the_step_budget():
    by_episodes = ReinforceConfig(episodes=3)
    assert not by_episodes.finished(2, 10**9) and by_episodes.finished(3, 0)
    by_steps = ReinforceConfig(episodes=3, total_steps=100)
    assert not by_steps.finished(1, 99) and by_steps.finished(1, 100) and by_steps.finished(3, 0)
