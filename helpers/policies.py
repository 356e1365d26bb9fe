"""Policies: a torch module for the gradient, a numpy copy for acting fast.

Collecting an episode step by step through torch (one forward pass, one
distribution object and one autograd graph per step) costs far more than the
environment itself. A policy here therefore acts with a numpy copy of its
weights and numpy's random generator (no graph), records what it sampled, and
computes the log-probabilities of the whole episode in one batched torch
call afterwards, which is where the gradient comes from.

Interface (shapes for one episode of T steps, observation size n):

* ``sample(obs (n,), rng) -> (z (d,), action)``: ``z`` is what the
  distribution produced (kept for ``log_prob``), ``action`` what the env gets;
* ``log_prob(obs (T, n), z (T, d)) -> (T,)``: log pi(z_t | s_t), with grad;
* ``deterministic(obs (n,)) -> action``: the course's test action (the mean);
* ``sync()``: refresh the numpy copy after an optimiser step;
* ``diagnostics(obs (T, n), z (T, d)) -> dict``: per-episode records (none by default).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import torch
from torch import nn


def _relu(h: np.ndarray) -> np.ndarray:
    return np.maximum(h, 0.0)


def _float64(t: torch.Tensor) -> np.ndarray:
    """A tensor's values as a float64 numpy array (a copy)."""
    return t.detach().cpu().numpy().astype(np.float64)


class NumpyMLP:
    """A numpy copy of an ``nn.Sequential`` of ``Linear``/``ReLU``/``Tanh`` layers (float64), for one input ``(n,)``.

    Acting is the inner loop of every trainer: one forward pass per env step. Through torch, each pass builds
    tensors and dispatches a handful of kernels; the same pass in numpy on a ``(n,)`` array costs a fraction of
    that, and the episode's log-probabilities are computed afterwards in one batched torch call, where the gradient
    comes from (notebook 02, section 5). ``layers`` holds ``(W, b)`` for each ``Linear`` and a function for each
    activation; ``refresh()`` copies the network's current weights (a policy's ``sync``, once per update).
    """

    ACTIVATIONS: dict[type[nn.Module], Callable[[np.ndarray], np.ndarray]] = {nn.ReLU: _relu, nn.Tanh: np.tanh}

    def __init__(self, net: nn.Sequential) -> None:
        for layer in net:
            if isinstance(layer, nn.Linear) and layer.bias is None:
                raise TypeError("NumpyMLP copies Linear layers with a bias only")
            if not isinstance(layer, nn.Linear) and type(layer) not in self.ACTIVATIONS:
                raise TypeError(f"NumpyMLP cannot copy a {type(layer).__name__} layer")
        self.net = net
        self.layers: list[tuple[np.ndarray, np.ndarray] | Callable[[np.ndarray], np.ndarray]] = []
        self.refresh()

    def refresh(self) -> None:
        """Copy the network's current weights (float32 -> float64)."""
        self.layers = [
            (_float64(layer.weight), _float64(layer.bias)) if isinstance(layer, nn.Linear)
            else self.ACTIVATIONS[type(layer)]
            for layer in self.net
        ]
        self._forward = self._compiled()

    def _compiled(self) -> Callable[[np.ndarray], np.ndarray]:
        """The forward pass of ``layers``; for the collection's Linear - ReLU - Linear, one expression, the same
        operations in the same order as the loop (so the same numbers) without its per-layer Python overhead."""
        match self.layers:
            case [(W1, b1), act, (W2, b2)] if act is _relu:
                dot, maximum = np.dot, np.maximum
                return lambda x: dot(W2, maximum(dot(W1, x) + b1, 0.0)) + b2
            case _:
                return self._loop

    def _loop(self, x: np.ndarray) -> np.ndarray:
        for layer in self.layers:  # np.dot: for arrays this small, a fraction of what the @ operator costs per call
            x = np.dot(layer[0], x) + layer[1] if isinstance(layer, tuple) else layer(x)
        return x

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self._forward(x)


def mlp(n_in: int, hidden: int, n_out: int, init: str = "normal") -> nn.Sequential:
    """Linear(n_in, hidden) - ReLU - Linear(hidden, n_out).

    ``init="normal"`` is the course template's initialisation: weights from
    N(0, 1), biases zero. ``init="default"`` keeps PyTorch's (Kaiming-uniform).
    """
    net = nn.Sequential(nn.Linear(n_in, hidden), nn.ReLU(), nn.Linear(hidden, n_out))
    if init == "normal":
        for layer in net:
            if isinstance(layer, nn.Linear):
                nn.init.normal_(layer.weight, 0.0, 1.0)
                nn.init.zeros_(layer.bias)
    elif init != "default":
        raise ValueError(f"init must be 'normal' or 'default', got {init!r}")
    return net


class Policy(nn.Module):
    """Base class: see the module docstring for the interface."""

    def sample(self, obs: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray | int]:
        raise NotImplementedError

    def log_prob(self, obs: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def deterministic(self, obs: np.ndarray) -> np.ndarray | int:
        raise NotImplementedError

    def sync(self) -> None:
        """Refresh the numpy copy of the weights (call after every optimiser step)."""

    def diagnostics(self, obs: torch.Tensor, z: torch.Tensor) -> dict[str, float]:
        """Per-episode records of the policy that acted (e.g. its entropy), for the trainer's log; none here."""
        return {}


class GaussianPolicy(Policy):
    """a ~ N(mu_theta(s), sigma^2): the course's policy, unbounded.

    mu_theta is ``mlp(n_obs, hidden, 1)``; sigma is fixed (``sigma2``, the
    course's 5) unless ``learn_sigma``, when log sigma is a learned parameter.
    log N(a; mu, sigma) = -(a - mu)^2 / (2 sigma^2) - log sigma - log(2 pi) / 2.
    """

    def __init__(
        self, n_obs: int = 4, hidden: int = 64, sigma2: float = 5.0, init: str = "normal", learn_sigma: bool = False
    ) -> None:
        super().__init__()
        if not sigma2 > 0:
            raise ValueError(f"sigma2 must be positive, got {sigma2}")
        self.mean_net = mlp(n_obs, hidden, 1, init)
        log_sigma = torch.tensor([0.5 * math.log(sigma2)])
        if learn_sigma:
            self.log_sigma = nn.Parameter(log_sigma)
        else:
            self.register_buffer("log_sigma", log_sigma)
        self._mean_np = NumpyMLP(self.mean_net)
        self.sync()

    def sync(self) -> None:
        self._mean_np.refresh()
        self._sigma_np = float(self.log_sigma.detach().exp())

    def sample(self, obs: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        # mu + sigma * eps with eps = standard_normal(): the same draw as standard_normal(1)[0], as a float
        a = self._mean_np(obs) + self._sigma_np * rng.standard_normal()
        return a, a

    def log_normal(self, obs: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        """log N(z; mu_theta(s), sigma^2) per action dimension, ``(T, 1)``."""
        mu = self.mean_net(obs)  # (T, 1)
        log_sigma = self.log_sigma
        return -0.5 * ((z - mu) / log_sigma.exp()) ** 2 - log_sigma - 0.5 * math.log(2 * math.pi)

    def log_prob(self, obs: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        return self.log_normal(obs, z).sum(-1)  # (T,)

    def deterministic(self, obs: np.ndarray) -> np.ndarray:
        return self._mean_np(obs)


class ValueBaseline(nn.Module):
    """V_w(s), a learned state-value baseline, ``mlp(n_obs, hidden, 1)`` with PyTorch's init."""

    def __init__(self, n_obs: int = 4, hidden: int = 64) -> None:
        super().__init__()
        self.net = mlp(n_obs, hidden, 1, init="default")

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs).squeeze(-1)
