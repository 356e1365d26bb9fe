"""Bounded action distributions: a tanh-squashed Gaussian and a scaled Beta.

Both put all their mass inside the force bound ``[-B, B]``, so the env never
clips and the log-probability is that of the force actually applied.

Tanh-squashed Gaussian (Haarnoja et al., 2018, SAC, appendix C)::

    u ~ N(mu_theta(s), sigma^2),   a = B tanh(u)
    log pi(a|s) = log N(u; mu, sigma) - log |da/du|
    log |da/du| = log B + log(1 - tanh(u)^2) = log B + 2 (log 2 - u - softplus(-2u))      (eq. 3.1)

The last form is the numerically stable one: ``1 - tanh(u)^2`` rounds to 0 for
|u| > 19 in float64 (|u| > 9 in float32) and its log becomes -inf, while
``softplus`` never overflows.

Scaled Beta (Chou, Maturana & Scherer, 2017)::

    x ~ Beta(alpha_theta(s), beta_theta(s)),   alpha, beta = 1 + softplus(net(s)),   a = B (2x - 1)
    log pi(a|s) = log Beta(x; alpha, beta) - log(2B)                                        (eq. 3.2)

``alpha, beta > 1`` keeps the density unimodal and finite at the ends.

The policies follow ``helpers.policies.Policy``: ``sample`` returns the
pre-transform sample (u or x) as ``z``, which is what ``log_prob`` takes, so
the trainer never has to invert the transform (``atanh(a / B)`` is infinite
for a saturated action).
"""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F

from helpers.policies import GaussianPolicy, NumpyMLP, Policy, mlp

LOG2 = math.log(2.0)


def _check_bound(bound: float) -> float:
    if not (isinstance(bound, (int, float)) and math.isfinite(bound) and bound > 0):
        raise ValueError(f"bound must be a positive finite number of newtons, got {bound!r}")
    return float(bound)


# ------------------------------------------------------------ tanh squashing
def tanh_log_det(u: torch.Tensor, bound: float = 1.0) -> torch.Tensor:
    """log |d(B tanh u)/du| = log B + 2 (log 2 - u - softplus(-2u)), elementwise (eq. 3.1)."""
    bound = _check_bound(bound)
    return math.log(bound) + 2.0 * (LOG2 - u - F.softplus(-2.0 * u))


def squashed_log_prob(u: torch.Tensor, log_prob_u: torch.Tensor, bound: float = 1.0) -> torch.Tensor:
    """log pi(a) of a = B tanh(u), from log N(u) (eq. 3.1), elementwise; the reference of notebook 03."""
    return log_prob_u - tanh_log_det(u, bound)


def squashed_density(a: np.ndarray, mu: float, sigma: float, bound: float = 1.0) -> np.ndarray:
    """pi(a) of a = B tanh(u), u ~ N(mu, sigma^2), on numbers ``a`` in (-B, B) (0 outside), in float64."""
    bound = _check_bound(bound)
    a = np.asarray(a, dtype=np.float64)
    out = np.zeros_like(a)
    inside = np.abs(a) < bound
    y = a[inside] / bound
    u = np.arctanh(y)
    log_n = -0.5 * ((u - mu) / sigma) ** 2 - math.log(sigma) - 0.5 * math.log(2 * math.pi)
    out[inside] = np.exp(log_n) / (bound * (1.0 - y**2))
    return out


# --------------------------------------------------------------- scaled Beta
def scaled_beta_log_prob(a: torch.Tensor, alpha: torch.Tensor, beta: torch.Tensor, bound: float = 1.0) -> torch.Tensor:
    """log pi(a) of a = B (2x - 1), x ~ Beta(alpha, beta) (eq. 3.2), elementwise; -inf outside [-B, B]."""
    bound = _check_bound(bound)
    x = (a / bound + 1.0) / 2.0
    return torch.distributions.Beta(alpha, beta).log_prob(x) - math.log(2.0 * bound)


def scaled_beta_density(a: np.ndarray, alpha: float, beta: float, bound: float = 1.0) -> np.ndarray:
    """pi(a) of a = B (2x - 1), x ~ Beta(alpha, beta), in float64 (0 outside (-B, B))."""
    bound = _check_bound(bound)
    a = np.asarray(a, dtype=np.float64)
    x = (a / bound + 1.0) / 2.0
    out = np.zeros_like(a)
    inside = (x > 0) & (x < 1)
    log_norm = math.lgamma(alpha + beta) - math.lgamma(alpha) - math.lgamma(beta)
    xi = x[inside]
    out[inside] = np.exp(log_norm + (alpha - 1) * np.log(xi) + (beta - 1) * np.log1p(-xi)) / (2.0 * bound)
    return out


# ------------------------------------------------------------------ policies
class TanhGaussianPolicy(GaussianPolicy):
    """a = B tanh(u), u ~ N(mu_theta(s), sigma^2): bounded by construction (eq. 3.1).

    Same network and (by default) the same fixed sigma^2 = 5 as the course's
    Gaussian, applied before the squash. ``z`` is u. The test action is
    ``B tanh(mu)``, the squashed mean (the median of a, not its mean).

    For REINFORCE the correction ``log |da/du|`` depends on the sample u only,
    not on theta, so it leaves the gradient unchanged; it matters wherever the
    value of log pi is used (entropy, KL, SAC's target, likelihoods).
    """

    def __init__(
        self,
        n_obs: int = 4,
        hidden: int = 64,
        sigma2: float = 5.0,
        bound: float = 1.0,
        init: str = "normal",
        learn_sigma: bool = False,
    ) -> None:
        self.bound = _check_bound(bound)
        super().__init__(n_obs=n_obs, hidden=hidden, sigma2=sigma2, init=init, learn_sigma=learn_sigma)

    def sample(self, obs: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        u = self._mean_np(obs) + self._sigma_np * rng.standard_normal(1)
        return u, self.bound * np.tanh(u)

    def log_prob(self, obs: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        return squashed_log_prob(z, self.log_normal(obs, z), self.bound).sum(-1)  # (T,)

    def deterministic(self, obs: np.ndarray) -> np.ndarray:
        return self.bound * np.tanh(self._mean_np(obs))


BETA_EPS = 1e-6
"""x is kept in [eps, 1 - eps] inside log_prob: a float32 copy of x = 1 - 1e-9 is exactly 1."""


class BetaPolicy(Policy):
    """a = B (2x - 1), x ~ Beta(alpha, beta), alpha, beta = 1 + softplus(net(s)) (eq. 3.2).

    The network is the course's (4-64-2 here: two outputs). ``z`` is x in
    (0, 1). The test action is the mean of a, ``B (2 alpha / (alpha + beta) - 1)``,
    or with ``test_action="mode"`` the mode, ``B (2 (alpha - 1) / (alpha + beta - 2) - 1)``.
    """

    def __init__(
        self, n_obs: int = 4, hidden: int = 64, bound: float = 1.0, init: str = "normal", test_action: str = "mean"
    ) -> None:
        super().__init__()
        if test_action not in ("mean", "mode"):
            raise ValueError(f"test_action must be 'mean' or 'mode', got {test_action!r}")
        self.bound = _check_bound(bound)
        self.test_action = test_action
        self.net = mlp(n_obs, hidden, 2, init)
        self._net_np = NumpyMLP(self.net)

    def sync(self) -> None:
        self._net_np.refresh()

    def _alpha_beta_np(self, obs: np.ndarray) -> tuple[float, float]:
        o = self._net_np(obs)
        ab = 1.0 + np.logaddexp(0.0, o)  # 1 + softplus, overflow-free
        return float(ab[0]), float(ab[1])

    def alpha_beta(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """alpha (T,), beta (T,) with gradient."""
        ab = 1.0 + F.softplus(self.net(obs))
        return ab[..., 0], ab[..., 1]

    def sample(self, obs: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        alpha, beta = self._alpha_beta_np(obs)
        x = np.array([rng.beta(alpha, beta)])
        return x, self.bound * (2.0 * x - 1.0)

    def log_prob(self, obs: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        alpha, beta = self.alpha_beta(obs)
        x = z[..., 0].clamp(BETA_EPS, 1.0 - BETA_EPS)
        return torch.distributions.Beta(alpha, beta).log_prob(x) - math.log(2.0 * self.bound)  # (T,)

    def deterministic(self, obs: np.ndarray) -> np.ndarray:
        alpha, beta = self._alpha_beta_np(obs)
        if self.test_action == "mode":
            x = (alpha - 1.0) / (alpha + beta - 2.0) if alpha + beta > 2.0 + 1e-12 else 0.5
        else:
            x = alpha / (alpha + beta)
        return np.array([self.bound * (2.0 * x - 1.0)])
