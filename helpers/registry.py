"""Policies by name, so that a config (plain data) can choose one: ``make_policy("beta", bound=1.0)``.

The mapping imports every module that defines a policy, so each name is known
wherever this module is imported (a worker process too), whatever was imported
before. The wrappers a config can name are in ``helpers.wrappers.WRAPPERS``.
"""

from __future__ import annotations

from collections.abc import Callable

from helpers.discrete import EpsilonGreedyPolicy, SoftmaxPolicy
from helpers.distributions import BetaPolicy, TanhGaussianPolicy
from helpers.policies import GaussianPolicy, Policy

PolicyFactory = Callable[..., Policy]
POLICIES: dict[str, PolicyFactory] = {
    "gaussian": GaussianPolicy,
    "tanh_gaussian": TanhGaussianPolicy,
    "beta": BetaPolicy,
    "softmax": SoftmaxPolicy,
    "egreedy": EpsilonGreedyPolicy,
}
"""Policy classes by name: the names a config's ``policy`` may use."""


def make_policy(name: str, **kwargs: object) -> Policy:
    """The policy called ``name`` in ``POLICIES``, built with ``kwargs``."""
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; known: {sorted(POLICIES)}")
    return POLICIES[name](**kwargs)
