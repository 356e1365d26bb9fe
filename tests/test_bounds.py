"""Bounded actions: the squashed and Beta distributions, the penalty wrapper, the curriculum, notebook 03's study."""

from __future__ import annotations

import math
from dataclasses import replace

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import pytest
import torch
from torch import distributions as D

from helpers import plotting
from helpers.bounds import (
    ActionPenalty,
    ForceCurriculum,
    RequestLog,
    curriculum_bound,
    episode_forces,
    evaluate_forces,
    penalised_reward,
)
from helpers.distributions import (
    BetaPolicy,
    TanhGaussianPolicy,
    scaled_beta_density,
    scaled_beta_log_prob,
    squashed_density,
    squashed_log_prob,
    tanh_log_det,
)
from helpers.envs import make
from helpers.policies import GaussianPolicy
from helpers.registry import make_policy
from helpers.reinforce import ReinforceConfig, train
from helpers.studies import nb03
from helpers.wrappers import make_env

f64 = torch.float64


def tanh_affine(base, bound):
    return D.TransformedDistribution(base, [D.transforms.TanhTransform(), D.transforms.AffineTransform(0.0, bound)])


# ----------------------------------------------------------------- tanh squash
@pytest.mark.parametrize("bound", [0.5, 1.0, 10.0])
def test_squashed_log_prob_matches_torch_transformed_distribution(bound):
    base = D.Normal(torch.tensor(-0.4, dtype=f64), torch.tensor(2.0, dtype=f64))
    u = torch.linspace(-5, 5, 51, dtype=f64)
    a = bound * torch.tanh(u)
    torch.testing.assert_close(squashed_log_prob(u, base.log_prob(u), bound), tanh_affine(base, bound).log_prob(a))


def test_tanh_log_det_is_stable_where_the_naive_form_is_not():
    for dtype, big in ((torch.float32, 12.0), (f64, 25.0)):
        u = torch.tensor([-big, big], dtype=dtype)
        naive = torch.log(1 - torch.tanh(u) ** 2)
        assert torch.isinf(naive).all()  # 1 - tanh^2 rounds to 0
        stable = tanh_log_det(u, 1.0)
        assert torch.isfinite(stable).all()
        torch.testing.assert_close(stable.double(), torch.tensor([2 * math.log(2) - 2 * big] * 2, dtype=f64),
                                   rtol=1e-6, atol=1e-5)
    u = torch.linspace(-3, 3, 13, dtype=f64)
    torch.testing.assert_close(tanh_log_det(u, 2.0), torch.log(2.0 * (1 - torch.tanh(u) ** 2)))


def test_squashed_density_integrates_to_one_and_matches_samples():
    for mu, sigma, bound in ((0.5, 1.0, 2.0), (0.5, math.sqrt(5.0), 1.0), (-2.0, 0.3, 1.0)):
        c = nb03.squash_density_check(mu, sigma, bound, n_samples=100_000)
        assert abs(c["integral"] - 1.0) < 1e-4, (mu, sigma, bound, c["integral"])
        assert abs(c["uncorrected_integral"] - 1.0) > 0.05  # without the correction it is not a density
        _assert_histogram_matches(c["samples"], c["a"], c["density"], bound)


def _assert_histogram_matches(samples, grid, density, bound, n_bins=20):
    """Bin probabilities from the density (quadrature) against sample frequencies, within 5 standard errors."""
    edges = np.linspace(-bound, bound, n_bins + 1)
    cdf = np.concatenate([[0.0], np.cumsum(np.diff(grid) * 0.5 * (density[1:] + density[:-1]))])
    p = np.diff(np.interp(edges, grid, cdf))
    freq = np.histogram(samples, bins=edges)[0] / len(samples)
    se = np.sqrt(np.maximum(p * (1 - p), 1e-12) / len(samples))
    assert np.all(np.abs(freq - p) < 5 * se + 1e-4), np.max(np.abs(freq - p) / se)


def test_squashed_density_is_zero_outside_the_bound():
    assert np.all(squashed_density(np.array([-2.0, -1.0, 1.0, 3.0]), 0.0, 1.0, 1.0) == 0.0)


def test_tanh_policy_samples_inside_the_bound_and_tests_with_the_squashed_mean():
    torch.manual_seed(0)
    p = TanhGaussianPolicy(bound=2.0)
    rng = np.random.default_rng(0)
    obs = np.array([0.3, -1.0, 0.1, 2.0])
    for _ in range(200):
        u, a = p.sample(obs, rng)
        assert abs(a[0]) <= 2.0 and math.isclose(a[0], 2.0 * math.tanh(u[0]))
    mu = p.mean_net(torch.as_tensor(obs, dtype=torch.float32)).item()
    np.testing.assert_allclose(p.deterministic(obs), [2.0 * math.tanh(mu)], rtol=1e-5)


def test_tanh_policy_log_prob_and_its_reinforce_gradient():
    """log pi is the transformed density; its gradient equals the Gaussian's on u (the correction has no theta)."""
    torch.manual_seed(1)
    tanh_p = TanhGaussianPolicy(bound=1.5, sigma2=2.0)
    gauss_p = GaussianPolicy(sigma2=2.0)
    gauss_p.mean_net.load_state_dict(tanh_p.mean_net.state_dict())
    obs = torch.randn(9, 4)
    u = 3 * torch.randn(9, 1)
    mu = tanh_p.mean_net(obs).squeeze(-1)
    want = tanh_affine(D.Normal(mu, math.sqrt(2.0)), 1.5).log_prob(1.5 * torch.tanh(u[:, 0]))
    torch.testing.assert_close(tanh_p.log_prob(obs, u), want, rtol=1e-4, atol=1e-4)
    w = torch.randn(9)
    grads = []
    for p in (tanh_p, gauss_p):
        p.zero_grad()
        (-(p.log_prob(obs, u) * w).mean()).backward()
        grads.append(torch.cat([q.grad.reshape(-1) for q in p.mean_net.parameters()]))
    torch.testing.assert_close(grads[0], grads[1])


# ---------------------------------------------------------------- scaled Beta
@pytest.mark.parametrize("alpha, beta, bound", [(2.0, 5.0, 2.0), (1.3, 1.1, 1.0), (8.0, 3.0, 10.0)])
def test_scaled_beta_log_prob_matches_affine_transformed_beta(alpha, beta, bound):
    base = D.Beta(torch.tensor(alpha, dtype=f64), torch.tensor(beta, dtype=f64))
    dist = D.TransformedDistribution(base, [D.transforms.AffineTransform(-bound, 2 * bound)])
    a = torch.linspace(-0.999 * bound, 0.999 * bound, 41, dtype=f64)
    torch.testing.assert_close(scaled_beta_log_prob(a, base.concentration1, base.concentration0, bound),
                               dist.log_prob(a))


@pytest.mark.parametrize("alpha, beta, bound", [(2.0, 5.0, 2.0), (1.3, 1.1, 1.0)])
def test_scaled_beta_density_is_the_derivative_of_its_cdf_and_matches_samples(alpha, beta, bound):
    c = nb03.beta_density_check(alpha, beta, bound, n_samples=100_000)
    assert abs(c["integral"] - 1.0) < 1e-6
    # finite differences of the CDF (cumulative quadrature) give the density back
    a, dens = c["a"], c["density"]
    cdf = np.concatenate([[0.0], np.cumsum(np.diff(a) * 0.5 * (dens[1:] + dens[:-1]))])
    mid = slice(1000, -1000, 997)
    fd = (cdf[2:] - cdf[:-2]) / (a[2:] - a[:-2])
    np.testing.assert_allclose(fd[mid], dens[1:-1][mid], rtol=1e-4)
    # against the closed form in torch
    torch.testing.assert_close(
        torch.as_tensor(np.log(scaled_beta_density(a[mid], alpha, beta, bound))),
        scaled_beta_log_prob(torch.as_tensor(a[mid]), torch.tensor(alpha, dtype=f64), torch.tensor(beta, dtype=f64),
                             bound))
    _assert_histogram_matches(c["samples"], a, dens, bound)


def test_beta_policy_samples_log_prob_and_test_action():
    torch.manual_seed(2)
    p = BetaPolicy(bound=2.0)
    rng = np.random.default_rng(0)
    obs = np.array([0.1, 0.2, -0.05, 0.3])
    xs = np.array([p.sample(obs, rng)[0][0] for _ in range(500)])
    assert np.all((xs > 0) & (xs < 1))
    alpha, beta = p.alpha_beta(torch.as_tensor(obs, dtype=torch.float32))
    assert alpha.item() > 1 and beta.item() > 1
    mean_a = 2.0 * (2 * alpha.item() / (alpha.item() + beta.item()) - 1)
    np.testing.assert_allclose(p.deterministic(obs), [mean_a], rtol=1e-5)
    mode = BetaPolicy(bound=2.0, test_action="mode")
    mode.net.load_state_dict(p.net.state_dict())
    mode.sync()
    a_, b_ = alpha.item(), beta.item()
    np.testing.assert_allclose(mode.deterministic(obs), [2.0 * (2 * (a_ - 1) / (a_ + b_ - 2) - 1)], rtol=1e-5)
    z = torch.tensor([[0.3], [0.0], [1.0]])  # x = 0 and 1 (a float32 round-off of a sample) stay finite
    obs_t = torch.as_tensor(np.tile(obs, (3, 1)), dtype=torch.float32)
    lp = p.log_prob(obs_t, z)
    assert torch.isfinite(lp).all()
    torch.testing.assert_close(lp[0], D.Beta(alpha, beta).log_prob(torch.tensor(0.3)) - math.log(4.0))
    lp.sum().backward()
    assert all(torch.isfinite(q.grad).all() for q in p.parameters())


def test_policies_are_registered_and_reject_bad_arguments():
    assert isinstance(make_policy("tanh_gaussian", bound=3.0), TanhGaussianPolicy)
    assert isinstance(make_policy("beta"), BetaPolicy)
    with pytest.raises(ValueError, match="bound"):
        TanhGaussianPolicy(bound=0.0)
    with pytest.raises(ValueError, match="bound"):
        BetaPolicy(bound=float("inf"))
    with pytest.raises(ValueError, match="test_action"):
        BetaPolicy(test_action="median")
    with pytest.raises(ValueError, match="sigma2"):
        TanhGaussianPolicy(sigma2=-1.0)


@pytest.mark.parametrize("policy, kwargs", [("tanh_gaussian", {"bound": 1.0}), ("beta", {"bound": 1.0})])
def test_bounded_policies_train_and_are_never_clipped(policy, kwargs):
    cfg = ReinforceConfig(baseline="value", episodes=5, test_episodes=2, policy=policy,
                          policy_kwargs={"hidden": 16, **kwargs})
    r = train(cfg, seed=0)
    assert len(r.returns) == 5 and all(c == 0.0 for c in r.extras["clip_fraction"])
    assert all(f <= 1.0 for f in r.extras["mean_abs_requested_force"])


# ------------------------------------------------------------- penalty wrapper
def _env(force_bound=1.0, wrappers=()):
    return make_env("ContinuousCartPole-v0", {"force_bound": force_bound}, wrappers)


def test_penalised_reward_by_hand():
    assert penalised_reward(1.0, {"force": -2.0, "requested_force": -5.0}, 0.1) == pytest.approx(0.6)
    assert penalised_reward(1.0, {"force": 0.0, "requested_force": 0.0}, 0.1) == 1.0


def test_action_penalty_uses_the_applied_force():
    env = _env(1.0, [("action_penalty", {"coef": 0.1})])
    env.reset(seed=0)
    _, r, _, _, info = env.step(np.array([3.0]))
    assert info["force"] == 1.0 and info["requested_force"] == 3.0
    assert r == pytest.approx(1.0 - 0.1 * 1.0**2)
    assert info["penalty"] == pytest.approx(0.1) and info["unpenalised_reward"] == 1.0
    _, r, _, _, _ = env.step(np.array([-0.5]))
    assert r == pytest.approx(1.0 - 0.1 * 0.25)


def test_power_and_abs_penalties_by_hand():
    env = _env(10.0, [("action_penalty", {"coef": 0.5, "kind": "power"})])
    env.reset(options={"state": [0.0, 0.4, 0.0, 0.0]})
    obs, r, _, _, info = env.step(np.array([2.0]))
    assert r == pytest.approx(1.0 - 0.5 * abs(2.0 * 0.4))  # x_dot at the start of the step
    _, r, _, _, _ = env.step(np.array([-3.0]))
    assert r == pytest.approx(1.0 - 0.5 * abs(-3.0 * obs[1]))
    env = _env(10.0, [("action_penalty", {"coef": 0.2, "kind": "abs_force"})])
    env.reset(seed=0)
    assert env.step(np.array([-4.0]))[1] == pytest.approx(1.0 - 0.2 * 4.0)


class _NoForceInfo(gym.Env):
    observation_space = gym.spaces.Box(-1, 1, (2,))
    action_space = gym.spaces.Box(-1, 1, (1,))

    def reset(self, *, seed=None, options=None):
        return np.zeros(2), {}

    def step(self, action):
        return np.zeros(2), 1.0, False, False, {}


def test_action_penalty_rejects_bad_arguments_and_envs():
    with pytest.raises(ValueError, match="coef"):
        ActionPenalty(make(), coef=-1.0)
    with pytest.raises(ValueError, match="kind"):
        ActionPenalty(make(), kind="energy")
    env = ActionPenalty(_NoForceInfo())
    env.reset()
    with pytest.raises(ValueError, match="info\\['force'\\]"):
        env.step(np.zeros(1))


# ----------------------------------------------------------------- curriculum
def test_curriculum_schedule_by_hand():
    assert curriculum_bound(0, 1.0, 10.0, 100) == 1.0
    assert curriculum_bound(50, 1.0, 10.0, 100) == pytest.approx(5.5)
    assert curriculum_bound(100, 1.0, 10.0, 100) == 10.0
    assert curriculum_bound(500, 1.0, 10.0, 100) == 10.0  # stays at the end
    with pytest.raises(ValueError):
        curriculum_bound(-1, 1.0, 10.0, 100)


def test_curriculum_wrapper_counts_resets_and_clips_to_the_current_bound():
    env = _env(10.0, [("force_curriculum", {"start": 1.0, "end": 10.0, "episodes": 4})])
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.array([0.0]))
    seen = []
    for k in range(6):
        _, info = env.reset(seed=k)
        assert info["episode"] == k and info["bound"] == curriculum_bound(k, 1.0, 10.0, 4)
        _, _, _, _, info = env.step(np.array([20.0]))
        seen.append(info["force"])
        assert info["requested_force"] == 20.0 and info["clipped"]
        assert info["bound"] == curriculum_bound(k, 1.0, 10.0, 4)
    assert seen == pytest.approx([1.0, 3.25, 5.5, 7.75, 10.0, 10.0])
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([-0.5]))
    assert info["force"] == -0.5 and not info["clipped"]
    with pytest.raises(ValueError, match="shape"):
        env.step(np.array([1.0, 2.0]))  # the env's own clear error


def test_curriculum_rejects_bad_arguments():
    with pytest.raises(ValueError, match="start and end"):
        ForceCurriculum(make(), start=0.0)
    with pytest.raises(ValueError, match="episodes"):
        ForceCurriculum(make(), episodes=0)


def test_request_log_keeps_each_episodes_largest_request_before_any_clipping():
    peaks: list[float] = []
    inner = ForceCurriculum(make(force_bound=10.0), start=1.0, end=10.0, episodes=100)
    env = RequestLog(inner, sink=peaks)
    for requests in ([0.5, -4.0, 2.0], [0.25]):
        env.reset(seed=len(peaks))
        for f in requests:
            _, _, _, _, info = env.step(np.array([f]))
        assert info["force"] == pytest.approx(np.clip(requests[-1], -inner.bound, inner.bound))
    assert peaks == [4.0, 0.25] and env.peaks is peaks  # the request, not the 1 N the curriculum applied
    own = make_env("ContinuousCartPole-v0", {}, [("request_log", {})])
    own.reset(seed=0)
    own.step(np.array([-3.0]))
    assert own.peaks == [3.0]
    with pytest.raises(RuntimeError, match="reset"):
        RequestLog(make()).step(np.array([0.0]))
    with pytest.raises(TypeError, match="sink must be a list"):
        RequestLog(make(), sink=(1.0,))


def test_a_config_names_the_wrappers():
    env = _env(10.0, [("force_curriculum", {"episodes": 5}), ("action_penalty", {"coef": 0.01})])
    assert isinstance(env, ActionPenalty) and isinstance(env.env, ForceCurriculum)
    known = r"known: \['action_penalty', 'force_curriculum', 'request_log'\]"
    with pytest.raises(ValueError, match=r"unknown wrapper 'force_penalty'; " + known):
        _env(wrappers=[("force_penalty", {"coef": 0.01})])


# ------------------------------------------------------------------- measuring
class _Constant:
    def __init__(self, force):
        self.force = force

    def deterministic(self, obs):
        return np.array([self.force])

    def sample(self, obs, rng):
        a = np.array([self.force + rng.normal()])
        return a, a


def test_episode_forces_work_by_hand():
    env = _env(1.0)
    ep = episode_forces(_Constant(3.0), env, seed=0)
    assert set(ep["applied"]) == {1.0} and set(ep["requested"]) == {3.0}
    assert ep["length"] == len(ep["applied"]) and ep["mean_abs_force"] == ep["max_abs_force"] == 1.0
    assert ep["work"] == pytest.approx(sum(abs(v) for v in ep["x_dot"]) * 0.02)
    # the work is the force times the distance the cart moved (explicit Euler: x' = x + tau x_dot)
    env.reset(seed=0)
    xs = [env.unwrapped.state[0]]
    for _ in range(ep["length"]):
        obs, *_ = env.step(np.array([3.0]))
        xs.append(obs[0])
    assert ep["work"] == pytest.approx(np.sum(np.abs(np.diff(xs))) * 1.0)
    with pytest.raises(ValueError, match="rng"):
        episode_forces(_Constant(0.0), env, seed=0, deterministic=False)


def test_evaluate_forces_reports_each_test_episode():
    out = evaluate_forces(_Constant(-0.2), _env(1.0), episodes=3, seed=5)
    assert len(out["lengths"]) == len(out["mean_abs_force"]) == len(out["work"]) == 3
    assert all(f == pytest.approx(0.2) for f in out["mean_abs_force"])
    assert out["max_abs_force"] == pytest.approx(out["mean_abs_force"])


# ------------------------------------------------------------ notebook 03's study
def test_outside_mass_against_monte_carlo():
    rng = np.random.default_rng(0)
    for mu in (0.0, 0.8, -3.0):
        a = mu + math.sqrt(5) * rng.standard_normal(200_000)
        want = np.mean(np.abs(a) > 1)
        assert nb03.outside_mass(np.array([mu]), math.sqrt(5), 1.0)[0] == pytest.approx(want, abs=0.005)


def test_invisible_score_fraction_against_monte_carlo():
    """E[Var(score | applied force)] / Var(score), by simulation, for a few means."""
    rng = np.random.default_rng(1)
    sigma, bound = math.sqrt(5), 1.0
    for mu in (0.0, 2.0, -4.0):
        a = mu + sigma * rng.standard_normal(400_000)
        score = (a - mu) / sigma**2
        hi, lo = a > bound, a < -bound
        within = (hi.mean() * score[hi].var() + lo.mean() * score[lo].var()) / score.var()
        assert nb03.invisible_score_fraction(np.array([mu]), sigma, bound) == pytest.approx(within, abs=0.01)
    assert nb03.invisible_score_fraction(np.array([0.0]), sigma, 1e3) == pytest.approx(0.0, abs=1e-12)


def test_run_bounds_tiny_budget_with_a_penalty():
    spec = nb03.BoundsRun(
        ReinforceConfig(baseline="value", episodes=6, env_kwargs={"force_bound": 10.0},
                        wrappers=(("action_penalty", {"coef": 0.05}),), policy_kwargs={"hidden": 8}),
        test_episodes=3, record_every=3)
    r = nb03.run_bounds(spec, seed=0)
    x = r.extras
    assert [s["episode"] for s in x["snapshots"]] == [1, 3, 6]
    assert all(len(s["requested"]) == len(s["applied"]) == len(s["mean_action"]) for s in x["snapshots"])
    assert len(r.test_returns) == 3 and all(float(t).is_integer() for t in r.test_returns)  # steps survived
    assert r.test_return == pytest.approx(np.mean(r.test_returns))
    assert len(x["test_mean_abs_force"]) == len(x["test_work"]) == 3
    assert all(ret < n for ret, n in zip(r.returns, r.lengths, strict=True))  # training reward penalised


def test_run_bounds_is_reproducible_and_records_nothing_by_default():
    spec = nb03.BoundsRun(ReinforceConfig(baseline="value", episodes=4, policy_kwargs={"hidden": 8}), test_episodes=2)
    a, b = nb03.run_bounds(spec, 3), nb03.run_bounds(spec, 3)
    assert a.extras["snapshots"] == [] and a.returns == b.returns and a.test_returns == b.test_returns


def test_methods_share_seeds_and_differ_only_in_the_bounding():
    specs = nb03.specs(10)
    assert list(specs) == [a.key for a in nb03.ARMS]
    for key, s in specs.items():  # the learned V(s), or the course's constant b = 20 on a clipped Gaussian
        r = s.reinforce
        assert r.baseline == "value" or (r.baseline, r.baseline_value, r.policy) == ("constant", 20.0, "gaussian"), key
    floors = {a.key for a in nb03.ARMS if a.label.endswith(nb03.UNTRAINED)}
    assert floors == {"untrained_1N", "untrained_10N"}
    assert {s.reinforce.episodes for k, s in specs.items() if k not in floors} == {10}
    assert {specs[k].reinforce.episodes for k in floors} == {1}
    assert len({str(s.to_dict()) for s in specs.values()}) == len(specs)


def test_the_arms_table_is_the_one_place_an_arm_is_named():
    keys = [a.key for a in nb03.ARMS]
    assert list(nb03.method_labels()) == keys  # the table's order is every figure's and table's
    drawn = [k for names in nb03.curve_groups().values() for k in names]
    assert drawn == [a.key for a in nb03.ARMS if nb03.GROUPS[a.group].title is not None]
    assert {a.group for a in nb03.ARMS} == set(nb03.GROUPS)  # no group left empty
    assert {g.bound for g in nb03.GROUPS.values()} == set(nb03.RANKED_BY)
    assert nb03.OWN_REFERENCE.startswith(nb03.arm("clip_10N").label)
    assert nb03.own_spec(None, b=nb03.own_budget()).reinforce == nb03.arm("clip_10N").config(
        nb03.own_budget().episodes)  # the own experiment's reference is the study's arm
    with pytest.raises(KeyError, match="no arm 'clip_2N'"):
        nb03.study(["clip_1N", "clip_2N"])


@pytest.mark.parametrize(("change", "message"), [
    (lambda a: replace(a, key="clip_1N"), "same key: \\['clip_1N'\\]"),
    (lambda a: replace(a, label="scaled Beta, 1 N"), "same label"),
    (lambda a: replace(a, group="2 N"), "clip_1N_course: '2 N'"),
])
def test_an_arm_named_twice_or_in_no_group_is_an_error(change, message):
    arms = (change(nb03.ARMS[0]), *nb03.ARMS[1:])
    with pytest.raises(ValueError, match=message):
        nb03.check_arms(arms)
    nb03.check_arms(nb03.ARMS)  # the study's own table passes


def _differences(a: dict, b: dict, prefix: str = "") -> set[str]:
    """The dotted paths of the fields where two nested dicts differ."""
    out = set()
    for k in set(a) | set(b):
        va, vb = a.get(k), b.get(k)
        if isinstance(va, dict) and isinstance(vb, dict):
            out |= _differences(va, vb, f"{prefix}{k}.")
        elif va != vb:
            out.add(f"{prefix}{k}")
    return out


@pytest.mark.parametrize(("arm", "partner", "field", "value"), [
    ("clip_1N_course", "clip_1N", "reinforce.baseline", "constant"),
    ("clip_1N_sigma", "clip_1N", "reinforce.policy_kwargs.learn_sigma", True),
    ("tanh_1N_sigma", "tanh_1N", "reinforce.policy_kwargs.learn_sigma", True),
])
def test_new_arms_change_one_setting_of_their_partner(arm, partner, field, value):
    specs = nb03.specs(10)
    a, b = specs[arm].to_dict(), specs[partner].to_dict()
    assert _differences(a, b) == {field}
    got = a
    for key in field.split("."):
        got = got[key]
    assert got == value
    assert nb03.arm(arm).group == nb03.arm(partner).group == "1 N"


def test_the_course_arm_is_the_course_algorithm_and_the_only_one_called_so():
    specs = nb03.specs(10)
    course = [a.key for a in nb03.ARMS if "course" in a.label]
    assert course == ["clip_1N_course"]
    cfg = specs["clip_1N_course"].reinforce
    assert (cfg.baseline, cfg.baseline_value, cfg.policy, cfg.env_kwargs.get("force_bound", 1.0)) == (
        "constant", 20.0, "gaussian", 1.0)
    assert cfg.policy_kwargs["sigma2"] == 5.0 and not cfg.policy_kwargs.get("learn_sigma", False)
    # the learned-sigma arms start from the same sigma as their fixed partners, and really learn it
    for name in ("clip_1N_sigma", "tanh_1N_sigma"):
        spec = specs[name].reinforce
        policy = make_policy(spec.policy, **spec.policy_kwargs)
        assert "log_sigma" in dict(policy.named_parameters())
        assert policy.log_sigma.exp().item() ** 2 == pytest.approx(5.0)
        assert "learned sigma" in nb03.arm(name).label


def test_fast_vs_full_notes_rank_each_bound_and_name_an_arm_the_full_run_lacks():
    committed = {r["method"] for r in plotting.read_full_run("03_bounding")}
    rows = [{"method": a.label, "group": a.group, "test reward": float(i), "test reward median": float(-i)}
            for i, a in enumerate(nb03.ARMS) if a.label in committed]
    rows.append({"method": "Gaussian, clipped at 1 N, new", "group": "1 N", "test reward": 1.0,
                 "test reward median": 1.0})
    notes = [n.data for n in nb03.fast_vs_full_notes(rows)]
    assert len(notes) == len(nb03.RANKED_BY)
    one_n, ten_n = notes
    assert "1 N arms" in one_n and "test reward median" in one_n and "Gaussian, clipped at 1 N, new" in one_n
    assert "Gaussian, clipped at 1 N, new" in one_n.split("not compared: ")[1]  # named, outside the order
    assert "10 N arms" in ten_n and nb03.arm("penalty_10N_c0.2").label in ten_n and "not compared" not in ten_n


@pytest.fixture(scope="module")
def tiny_runs():
    spec = nb03.BoundsRun(ReinforceConfig(baseline="value", episodes=5, policy_kwargs={"hidden": 8}), test_episodes=3,
                          record_every=2)
    other = replace(spec, reinforce=replace(spec.reinforce, env_kwargs={"force_bound": 10.0}))
    return {"clip_1N": [nb03.run_bounds(spec, s) for s in range(5)],
            "clip_10N": [nb03.run_bounds(other, s) for s in range(3)]}


def test_run_bounds_records_the_final_sigma_learned_or_not():
    cfg = ReinforceConfig(baseline="value", episodes=4, policy_kwargs={"hidden": 8, "learn_sigma": True})
    learned = nb03.run_bounds(nb03.BoundsRun(cfg, test_episodes=1), 0).extras["final_sigma"]
    assert learned != pytest.approx(math.sqrt(5.0), abs=1e-6)  # four updates moved it
    beta = replace(cfg, policy="beta", policy_kwargs={"hidden": 8, "bound": 1.0})
    assert nb03.run_bounds(nb03.BoundsRun(beta, test_episodes=1), 0).extras["final_sigma"] is None


def test_bounding_methods_figure_is_one_panel_per_method_on_shared_axes(tiny_runs):
    groups = {"1 N": ["clip_1N", "tanh_1N"], "10 N": ["clip_10N"]}  # tanh_1N has no results: no panel
    fig = nb03.plot_learning_curves(tiny_runs, groups)
    try:
        assert len(fig.axes) == len(tiny_runs)
        labels = nb03.method_labels()
        assert sorted(ax.get_title().replace("\n", " ") for ax in fig.axes) == sorted(
            labels[k] for k in tiny_runs)
        assert len({ax.get_ylim() for ax in fig.axes}) == 1 and len({ax.get_xlim() for ax in fig.axes}) == 1
        clip_ax = next(ax for ax in fig.axes if ax.get_title().replace("\n", " ") == labels["clip_1N"])
        assert len(clip_ax.lines) == len(tiny_runs["clip_1N"]) + 1  # every seed thin, and the median
    finally:
        plt.close(fig)


def test_force_energy_figure_marks_each_method_median(tiny_runs):
    fig = nb03.plot_force_energy(tiny_runs)
    try:
        reward_ax = fig.axes[0]
        marks = [line for line in reward_ax.lines if len(line.get_xdata()) == 2 and line.get_linestyle() == "-"]
        want = sorted(float(np.median([r.test_return for r in runs])) for runs in tiny_runs.values())
        assert sorted(float(m.get_xdata()[0]) for m in marks) == pytest.approx(want)
    finally:
        plt.close(fig)


# ------------------------------------------------------------ the student's own penalty experiment
def test_own_experiment_pairs_the_chosen_penalty_with_the_reference_on_fresh_seeds():
    b = nb03.own_budget()
    assert not set(b.seeds) & (set(nb03.seeds()) | set(nb03.seeds_1N())) and not set(b.seeds) & set(range(20))
    ref, mine = nb03.own_spec(None, b=b), nb03.own_spec(0.03, "power", b=b)
    assert ref.reinforce.wrappers == () and mine.reinforce.wrappers == (("action_penalty", {"coef": 0.03,
                                                                                             "kind": "power"}),)
    assert replace(mine.reinforce, wrappers=()) == ref.reinforce  # the penalty is the one difference
    assert nb03.penalty_label(0.03, "power") == "Gaussian, 10 N, r - 0.03 abs(F x_dot)"
    for coef in (0.0, -0.1, math.inf, "0.1"):
        with pytest.raises(ValueError, match="coefficient"):
            nb03.own_spec(coef)
    for bad_kind in (lambda: nb03.own_spec(0.1, "F^2"), lambda: nb03.penalty_label(0.1, "F^2")):
        with pytest.raises(ValueError, match="kind"):
            bad_kind()


def test_own_rows_and_verdict_are_seed_by_seed(tiny_runs):
    ref, mine = tiny_runs["clip_10N"][:1], tiny_runs["clip_1N"][:1]
    b = nb03.own_budget()
    runs = len(b.seeds)
    rows = nb03.own_rows(ref * runs, mine * runs)
    assert [r["seed"] for r in rows] == list(b.seeds)
    r = rows[0]
    assert r["difference"] == pytest.approx(mine[0].test_return - ref[0].test_return)
    assert r["difference (N)"] == pytest.approx(r["mean abs(F), yours (N)"] - r["mean abs(F), reference (N)"])
    lines = nb03.own_verdict(rows)
    assert len(lines) == 2 and f"of {runs} seeds" in lines[0] and f"{2 / 2 ** runs:.3g}" in lines[1]
