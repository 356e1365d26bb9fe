"""REINFORCE's pieces: returns, weights, policy log-probs, the trainer, the numpy fast path."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from torch.distributions import Normal

from helpers.policies import GaussianPolicy, NumpyMLP, mlp
from helpers.registry import make_policy
from helpers.reinforce import ReinforceConfig, episode_weights, train
from helpers.results import TrainResult
from helpers.returns import discounted_returns, normalise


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
    """300 episodes with a value baseline beat the barely trained policy on every seed tried."""
    for seed in range(3):
        trained = train(ReinforceConfig(baseline="value", episodes=300, test_episodes=10), seed=seed)
        untrained = train(ReinforceConfig(baseline="value", episodes=1, test_episodes=10), seed=seed)
        assert trained.test_return > 2 * untrained.test_return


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


# ------------------------------------------------ the fast paths compute the same numbers as the plain ones
def _plain_forward(m: NumpyMLP, x: np.ndarray) -> np.ndarray:
    for layer in m.layers:  # W @ x + b and out-of-place activations, layer by layer
        x = layer[0] @ x + layer[1] if isinstance(layer, tuple) else layer(x)
    return x


@pytest.mark.parametrize("net", [
    lambda: mlp(4, 64, 1),
    lambda: mlp(4, 64, 2, init="default"),
    lambda: torch.nn.Sequential(torch.nn.Tanh(), torch.nn.Linear(3, 16), torch.nn.ReLU(), torch.nn.Tanh(),
                                torch.nn.Linear(16, 5), torch.nn.Tanh(), torch.nn.Linear(5, 2)),
])
def test_numpy_forward_is_the_plain_layer_loop_bit_for_bit(net):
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
            assert got.dtype == np.float64 and got.tobytes() == _plain_forward(m, x).tobytes()
            assert x.tobytes() == x0.tobytes()  # the in-place activations never write into the caller's array
    assert m(x) is not m(x)  # a fresh array each call (the trainer keeps them)


def test_discounted_returns_is_the_float64_recursion_bit_for_bit():
    def recursion(r, gamma):  # G_t = r_t + gamma G_{t+1} on numpy float64 scalars
        r = np.asarray(r, dtype=np.float64)
        out, g = np.empty_like(r), 0.0
        for t in range(len(r) - 1, -1, -1):
            g = r[t] + gamma * g
            out[t] = g
        return out

    rng = np.random.default_rng(1)
    for T in (0, 1, 2, 37, 500):
        for gamma in (0.0, 0.5, 0.98, 1.0, 1, np.float32(0.98), np.float64(0.9)):
            r = rng.normal(size=T) * rng.choice([1e-300, 1.0, 1e300])
            r[T // 2:] = -0.0 if T % 2 else r[T // 2:]
            got, want = discounted_returns(list(r), gamma), recursion(r, gamma)
            assert got.dtype == want.dtype and got.tobytes() == want.tobytes(), (T, gamma)


def test_gaussian_sample_is_mean_plus_sigma_times_standard_normal_1():
    torch.manual_seed(5)
    p = GaussianPolicy(sigma2=3.0)
    rng, ref = np.random.default_rng(7), np.random.default_rng(7)
    for obs in np.random.default_rng(8).normal(size=(200, 4)):
        z, a = p.sample(obs, rng)
        want = _plain_forward(p._mean_np, obs) + p._sigma_np * ref.standard_normal(1)  # the code before
        assert z is a and z.shape == (1,) and z.tobytes() == want.tobytes()
    assert rng.random() == ref.random()  # one draw per step, as before


# Computed by train() before its speed-ups (commit 925d3ac): the same seed must keep giving these numbers.
PINNED = {
    "none": ([32, 53, 114, 56, 90, 86], [125, 78], [3.96818, 15.2619, 5.04914, 4.6229, 12.2222, 4.99908]),
    "constant": ([32, 49, 51, 61, 51, 130], [63, 45], [3.78042, 3.36567, 4.37159, 2.36741, 4.51792, 7.77123]),
    "normalised": ([32, 50, 57, 119, 73, 165], [80, 51], [0.211955, 0.37995, 0.155591, 0.105121, 0.243272, 0.507119]),
    "value": ([32, 53, 114, 56, 90, 86], [125, 78], [4.02448, 15.2598, 5.00715, 4.60897, 12.2536, 4.94513]),
}


@pytest.mark.parametrize("baseline", sorted(PINNED))
def test_short_run_is_pinned(baseline):
    returns, test_returns, grad_norms = PINNED[baseline]
    r = train(ReinforceConfig(baseline=baseline, episodes=6, test_episodes=2), seed=0)
    assert r.returns == returns and r.lengths == returns and r.test_returns == test_returns
    # 6 digits kept; another BLAS may round apart
    np.testing.assert_allclose(r.extras["grad_norms"], grad_norms, rtol=1e-5)
