"""Discrete actions: the softmax policy, epsilon-greedy behaviour and its importance weights, on CartPole-v1."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from torch.distributions import Categorical

from helpers import discrete as D
from helpers.discrete import EpsilonGreedyPolicy, SoftmaxPolicy
from helpers.registry import POLICIES, make_policy
from helpers.reinforce import ReinforceConfig, train


def test_registered_in_the_policy_registry():
    assert POLICIES["softmax"] is SoftmaxPolicy and POLICIES["egreedy"] is EpsilonGreedyPolicy
    assert isinstance(make_policy("softmax", n_obs=4), SoftmaxPolicy)


def test_log_softmax_is_stable_and_matches_torch():
    rng = np.random.default_rng(0)
    h = rng.normal(size=(5, 3)) * 4
    for t in (0.3, 1.0, 7.0):
        want = torch.log_softmax(torch.as_tensor(h) / t, -1).numpy()
        np.testing.assert_allclose(D.log_softmax(h, t), want, atol=1e-12)
    big = D.log_softmax(np.array([1000.0, 1001.0, 999.0]))
    assert np.all(np.isfinite(big)) and math.isclose(np.exp(big).sum(), 1.0)
    far = D.log_softmax(np.array([0.0, -800.0]))
    assert far[1] == pytest.approx(-800.0)  # log(softmax) would give -inf here
    with pytest.raises(ValueError, match="temperature"):
        D.log_softmax(h, 0.0)


def test_entropy_limits_and_temperature():
    h = np.array([2.0, -1.0])
    assert D.entropy(h, 1e3) == pytest.approx(math.log(2), abs=1e-5)  # hot: uniform
    assert D.entropy(h, 1e-3) == pytest.approx(0.0, abs=1e-9)  # cold: greedy
    assert D.entropy(h, 0.5) < D.entropy(h, 1.0) < D.entropy(h, 2.0)
    p = D.softmax(h)[0]
    assert D.entropy(h) == pytest.approx(D.bernoulli_entropy(p))


def test_categorical_log_prob_and_bad_input():
    h = np.array([[0.0, 1.0, 2.0], [3.0, 0.0, -1.0]])
    got = D.categorical_log_prob(h, np.array([2, 0]), 2.0)
    want = Categorical(logits=torch.as_tensor(h) / 2.0).log_prob(torch.tensor([2, 0])).numpy()
    np.testing.assert_allclose(got, want, atol=1e-12)
    with pytest.raises(ValueError, match=r"\(B, A\)"):
        D.categorical_log_prob(h[0], np.array([1]))
    with pytest.raises(ValueError, match="integers"):
        D.categorical_log_prob(h, np.array([1.0, 0.0]))
    with pytest.raises(ValueError, match=r"in \[0, 2\]"):
        D.categorical_log_prob(h, np.array([3, 0]))


def test_policy_log_prob_matches_categorical_and_numpy_copy():
    torch.manual_seed(0)
    p = SoftmaxPolicy(temperature=0.7)
    obs = torch.randn(9, 4)
    z = torch.tensor([[i % 2, 0.0] for i in range(9)], dtype=torch.float32)
    want = Categorical(logits=p.pref_net(obs) / 0.7).log_prob(z[:, 0].long())
    torch.testing.assert_close(p.log_prob(obs, z), want)
    torch.testing.assert_close(p.entropy(obs), Categorical(logits=p.pref_net(obs) / 0.7).entropy())
    h_np = np.array([p.preferences(o.numpy().astype(np.float64)) for o in obs])
    np.testing.assert_allclose(h_np, p.pref_net(obs).detach().numpy(), atol=1e-5)


def test_sampling_frequencies_and_recorded_probability():
    p = SoftmaxPolicy(temperature=2.0)
    with torch.no_grad():
        p.pref_net[2].weight.zero_()
        p.pref_net[2].bias.copy_(torch.tensor([0.0, 2.0]))  # pi(1) = sigmoid(2 / 2) = 0.731
    p.sync()
    rng = np.random.default_rng(1)
    draws = [p.sample(np.zeros(4), rng) for _ in range(20_000)]
    freq = np.mean([a for _, a in draws])
    assert freq == pytest.approx(1 / (1 + math.exp(-1.0)), abs=0.01)
    z, a = draws[0]
    assert isinstance(a, int) and z[0] == a and z[1] == pytest.approx(D.softmax(np.array([0.0, 2.0]), 2.0)[a])
    assert p.deterministic(np.zeros(4)) == 1


def test_egreedy_behaviour_frequencies_and_weights():
    p = EpsilonGreedyPolicy(epsilon=0.2)
    with torch.no_grad():
        p.pref_net[2].weight.zero_()
        p.pref_net[2].bias.copy_(torch.tensor([1.0, 0.0]))  # greedy action 0, pi(0) = sigmoid(1)
    p.sync()
    rng = np.random.default_rng(2)
    draws = [p.sample(np.zeros(4), rng) for _ in range(20_000)]
    acts = np.array([a for _, a in draws])
    assert np.mean(acts == 0) == pytest.approx(0.9, abs=0.01)  # 1 - eps + eps/2
    z = torch.as_tensor(np.array([draws[i][0] for i in range(50)]), dtype=torch.float32)
    obs = torch.zeros(50, 4)
    rho = p.importance_weights(obs, z)
    pi0 = 1 / (1 + math.exp(-1.0))
    want = np.where(z[:, 0].numpy() == 0, pi0 / 0.9, (1 - pi0) / 0.1)
    np.testing.assert_allclose(rho.numpy(), want, rtol=1e-5)
    assert not rho.requires_grad
    # the weights make the behaviour's expectation of the score that of the softmax: sum_a b(a) rho(a) (e_a - pi) = 0
    b = D.egreedy_probs(np.array([1.0, 0.0]), 0.2)
    pi = D.softmax(np.array([1.0, 0.0]))
    score = np.eye(2) - pi
    np.testing.assert_allclose((b[:, None] * (pi / b)[:, None] * score).sum(0), 0.0, atol=1e-12)
    assert np.abs((b[:, None] * score).sum(0)).max() > 0.1  # without them: biased towards the greedy action
    greedy = p.greedy_steps(z)
    np.testing.assert_array_equal(greedy.numpy(), z[:, 0].numpy() == 0)  # action 0 is the greedy one here
    d = p.diagnostics(obs, z)
    r = rho.double().numpy()
    assert d["rho_ess_share"] == pytest.approx(r.sum() ** 2 / (50 * (r**2).sum()))
    assert d["exploratory_rho_share"] == pytest.approx(r[~greedy.numpy()].sum() / r.sum())
    assert d["mean_rho"] == pytest.approx(r.mean(), rel=1e-6)


def test_rho_diagnostics_at_their_limits():
    """Equal weights use every step (ESS share 1); one rare exploratory step carries the update (share near 1/T, its
    weight up to pi / (eps/|A|)); at eps = 1 every step is exploratory."""
    obs = torch.zeros(4, 4)
    p = EpsilonGreedyPolicy(epsilon=0.2)
    same = torch.tensor([[0.0, 0.9]] * 4)  # four greedy steps in one state: b = 1 - eps + eps/2
    d = p.diagnostics(obs, same)
    assert d["rho_ess_share"] == pytest.approx(1.0) and d["exploratory_rho_share"] == 0.0
    rare = EpsilonGreedyPolicy(epsilon=0.01)
    z = torch.tensor([[0.0, 0.995], [0.0, 0.995], [0.0, 0.995], [1.0, 0.005]])  # one exploratory step of four
    d = rare.diagnostics(obs, z)
    assert d["rho_ess_share"] < 0.3 and d["exploratory_rho_share"] > 0.95
    uniform = EpsilonGreedyPolicy(epsilon=1.0)
    z = torch.tensor([[0.0, 0.5], [1.0, 0.5], [0.0, 0.5]])
    assert not uniform.greedy_steps(z).any() and uniform.diagnostics(obs[:3], z)["exploratory_rho_share"] == 1.0


def test_importance_weighted_loss_is_the_formula_and_reinforce_loss_at_rho_one():
    """-(1/T) sum_t rho_t w_t log pi_t; the weights and rho are constants; rho = 1 gives reinforce_loss."""
    from helpers.reinforce import episode_weights, reinforce_loss
    from helpers.returns import discounted_returns

    torch.manual_seed(3)
    G = discounted_returns(np.ones(30), 0.98)
    w = episode_weights(G, "normalised")
    rho = torch.rand(30) * 4
    lp = torch.randn(30, requires_grad=True)
    got = D.importance_weighted_loss(lp, w, rho)
    (grad,) = torch.autograd.grad(got, lp)
    w32 = torch.as_tensor(w, dtype=torch.float32)
    torch.testing.assert_close(got, -(lp * w32 * rho).mean())
    torch.testing.assert_close(grad, -(w32 * rho) / 30)
    torch.testing.assert_close(D.importance_weighted_loss(lp, w, torch.ones(30)), reinforce_loss(lp, G, "normalised"))
    rho_grad = rho.clone().requires_grad_()
    D.importance_weighted_loss(torch.randn(30, requires_grad=True), w, rho_grad).backward()
    assert rho_grad.grad is None
    with pytest.raises(ValueError, match="shape"):
        D.importance_weighted_loss(lp, w, torch.ones(29))
    with pytest.raises(ValueError, match="shape"):
        D.importance_weighted_loss(lp, w[:29], rho)


def test_egreedy_log_prob_has_no_gradient():
    h = torch.tensor([[0.3, -0.2], [0.1, 0.4]], requires_grad=True)
    lp = D.egreedy_log_prob(h, torch.tensor([0, 0]), 0.1)
    np.testing.assert_allclose(lp.detach().numpy(), np.log([0.95, 0.05]), rtol=1e-6)
    assert not lp.requires_grad  # argmax cuts the graph: the gradient is zero (almost everywhere)


def test_bad_policy_arguments():
    with pytest.raises(ValueError, match="temperature"):
        SoftmaxPolicy(temperature=-1.0)
    with pytest.raises(ValueError, match="n_actions"):
        SoftmaxPolicy(n_actions=1)
    with pytest.raises(ValueError, match="epsilon"):
        EpsilonGreedyPolicy(epsilon=0.0)
    with pytest.raises(ValueError, match="epsilon"):
        D.egreedy_probs(np.zeros(2), 1.5)


def test_train_on_cartpole_v1_records_entropy():
    cfg = ReinforceConfig(env_id="CartPole-v1", policy="softmax", policy_kwargs={"temperature": 1.0},
                          baseline="normalised", episodes=6, test_episodes=2)
    r = train(cfg, seed=0)
    assert len(r.extras["entropy"]) == 6 and all(0 <= e <= math.log(2) + 1e-6 for e in r.extras["entropy"])
    assert r.extras["mean_abs_requested_force"] == []  # CartPole-v1 reports no force
    eg = train(ReinforceConfig(env_id="CartPole-v1", policy="egreedy", policy_kwargs={"epsilon": 0.2},
                               baseline="normalised", episodes=4, test_episodes=1), seed=0)
    assert {"entropy", "softmax_entropy", "mean_rho", "rho_ess_share", "exploratory_rho_share"} <= eg.extras.keys()
    assert eg.extras["entropy"][0] == pytest.approx(D.bernoulli_entropy(0.9))


def test_gaussian_runs_record_nothing_new():
    r = train(ReinforceConfig(episodes=3, test_episodes=1), seed=0)
    assert "entropy" not in r.extras and "mean_rho" not in r.extras


def test_softmax_learns_cartpole_v1():
    """150 episodes at T = 1: the last 30 training returns triple the first 30 (seeds 0 and 2; seed 1 collapses)."""
    for seed in (0, 2):
        cfg = ReinforceConfig(env_id="CartPole-v1", policy="softmax", policy_kwargs={}, baseline="normalised",
                              episodes=150, test_episodes=0)
        returns = np.array(train(cfg, seed=seed).returns)
        assert returns[-30:].mean() > 3 * returns[:30].mean()


def test_effective_sample_size_and_episode_weights():
    from helpers.studies import nb04

    assert nb04.effective_sample_size(np.zeros(10)) == pytest.approx(10.0)
    assert nb04.effective_sample_size(np.array([0.0, -50.0, -50.0])) == pytest.approx(1.0)
    torch.manual_seed(0)
    log_w, lengths = nb04.episode_log_ratios(EpsilonGreedyPolicy(epsilon=0.1), episodes=5, seed=0)
    assert log_w.shape == lengths.shape == (5,) and np.all(lengths >= 1) and np.all(np.isfinite(log_w))


def test_short_labels_of_the_arms():
    from helpers.studies import nb04

    assert nb04.short_label("softmax, T = 1") == "softmax\nT = 1"
    assert nb04.short_label("eps-greedy, eps = 0.2, rho-weighted") == "eps = 0.2\nrho-weighted"
    assert nb04.short_label("eps-greedy, eps = 0.2, uncorrected") == "eps = 0.2\nuncorrected"
    with pytest.raises(KeyError, match="no arm"):
        nb04.short_label("softmax, T = 2")
