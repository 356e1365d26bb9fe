"""Discrete actions: a softmax policy over action preferences, and epsilon-greedy behaviour.

A config names the two policies ``"softmax"`` and ``"egreedy"`` (``helpers.registry.POLICIES``).

Softmax in action preferences (Sutton & Barto, eq. 13.2), with a temperature T::

    pi(a|s) = exp(h(s, a, theta) / T) / sum_b exp(h(s, b, theta) / T)
    log pi(a|s) = h_a / T - logsumexp_b(h_b / T)              (computed stably)
    grad_h log pi(a|s) = (onehot(a) - pi(.|s)) / T

``h`` is ``mlp(n_obs, hidden, n_actions)`` (4-64-2 on CartPole-v1). The test
action is the most preferred one, ``argmax_a h(s, a)`` (T does not change it).

Epsilon-greedy behaviour over the same preferences::

    b(a|s) = eps / |A| + (1 - eps) 1[a = argmax_b h(s, b)]

is piecewise constant in theta: its gradient is zero wherever the argmax does
not change (almost everywhere), so ``-w log b`` gives no learning signal.
``EpsilonGreedyPolicy`` therefore acts with ``b`` but trains the softmax ``pi``.
Its ``importance_weights`` are the per-step ratios ``rho_t = pi(a_t|s_t) /
b(a_t|s_t)``, and ``importance_weighted_loss`` is REINFORCE's loss with them,
-(1/T) sum_t rho_t w_t log pi(A_t|S_t), rho held constant in the gradient
(notebook 04's trainer, ``helpers.studies.nb04.train_off_policy``). Without
them (``helpers.reinforce.train`` as it is) the update ignores the mismatch and
is biased: ``E_b[grad log pi] != 0``. The per-step weight corrects the choice of
a_t only, not the later actions of the return nor the distribution of states
(the usual off-policy policy-gradient approximation, Degris, White & Sutton
2012); the full correction, the product of all ratios of the episode, is
unbiased but its variance explodes over hundreds of steps (notebook 04
measures it).

Shapes, one episode of T steps: ``obs (T, n)``, ``z (T, 2)`` = (action index,
b(a|s) at sampling time; the softmax stores pi(a|s)), ``log_prob (T,)``.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from helpers.policies import NumpyMLP, Policy, mlp


# ------------------------------------------------------------ numpy reference maths
def log_softmax(h: np.ndarray, temperature: float = 1.0) -> np.ndarray:
    """log pi = h/T - max(h/T) - log sum exp(h/T - max(h/T)), over the last axis (float64).

    Subtracting the max keeps every exp() in (0, 1]: no overflow for large
    preferences, and the log is taken of a sum >= 1, so no log(0) either.
    """
    if not temperature > 0:
        raise ValueError(f"temperature must be positive, got {temperature}")
    x = np.asarray(h, dtype=np.float64) / temperature
    x = x - x.max(axis=-1, keepdims=True)
    return x - np.log(np.exp(x).sum(axis=-1, keepdims=True))


def softmax(h: np.ndarray, temperature: float = 1.0) -> np.ndarray:
    """pi(.|s) = exp(log_softmax(h, T)), over the last axis."""
    return np.exp(log_softmax(h, temperature))


def entropy(h: np.ndarray, temperature: float = 1.0) -> np.ndarray:
    """H(pi(.|s)) = -sum_a pi(a|s) log pi(a|s) in nats, over the last axis (max log |A|)."""
    lp = log_softmax(h, temperature)
    return -(np.exp(lp) * lp).sum(axis=-1)


def categorical_log_prob(h: np.ndarray, actions: np.ndarray, temperature: float = 1.0) -> np.ndarray:
    """log pi(a_i | s_i) for preferences ``h (B, A)`` and integer ``actions (B,)``: shape ``(B,)``."""
    h = np.asarray(h, dtype=np.float64)
    actions = np.asarray(actions)
    if h.ndim != 2 or actions.shape != (h.shape[0],):
        raise ValueError(f"expected h (B, A) and actions (B,), got {h.shape} and {actions.shape}")
    if not np.issubdtype(actions.dtype, np.integer):
        raise ValueError(f"actions must be integers, got dtype {actions.dtype}")
    if actions.size and (actions.min() < 0 or actions.max() >= h.shape[1]):
        raise ValueError(f"actions must be in [0, {h.shape[1] - 1}]")
    return log_softmax(h, temperature)[np.arange(len(actions)), actions]


def egreedy_probs(h: np.ndarray, epsilon: float) -> np.ndarray:
    """b(.|s) = eps/|A| + (1 - eps) onehot(argmax h), over the last axis (ties: the first index)."""
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"epsilon must be in [0, 1], got {epsilon}")
    h = np.asarray(h, dtype=np.float64)
    n = h.shape[-1]
    greedy = np.eye(n)[h.argmax(axis=-1)]
    return epsilon / n + (1.0 - epsilon) * greedy


def bernoulli_entropy(p: float) -> float:
    """-p log p - (1 - p) log(1 - p) in nats (0 at p in {0, 1})."""
    return -sum(q * math.log(q) for q in (p, 1.0 - p) if q > 0)


# ------------------------------------------------------------ policies
class SoftmaxPolicy(Policy):
    """a ~ softmax(h_theta(s) / T): the on-policy discrete policy (module docstring).

    ``init="normal"`` is the course template's N(0, 1) weights; ``"default"``
    PyTorch's, which start the preferences near zero (pi near uniform).
    """

    def __init__(
        self, n_obs: int = 4, n_actions: int = 2, hidden: int = 64, temperature: float = 1.0, init: str = "default"
    ) -> None:
        super().__init__()
        if not temperature > 0:
            raise ValueError(f"temperature must be positive, got {temperature}")
        if n_actions < 2:
            raise ValueError(f"n_actions must be >= 2, got {n_actions}")
        self.n_actions = n_actions
        self.temperature = float(temperature)
        self.pref_net = mlp(n_obs, hidden, n_actions, init)
        self._pref_np = NumpyMLP(self.pref_net)

    # --- numpy side (acting)
    def sync(self) -> None:
        self._pref_np.refresh()

    def preferences(self, obs: np.ndarray) -> np.ndarray:
        """h(s, .) for one observation, shape ``(A,)`` (numpy copy)."""
        return self._pref_np(obs)

    def sample(self, obs: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, int]:
        x = self.preferences(obs) / self.temperature
        e = np.exp(x - x.max())  # the stable softmax, unnormalised: pi = e / sum(e)
        c = np.cumsum(e)
        a = min(int(np.searchsorted(c, rng.random() * c[-1], side="right")), self.n_actions - 1)  # inverse CDF
        return np.array([a, e[a] / c[-1]]), a

    def deterministic(self, obs: np.ndarray) -> int:
        return int(np.argmax(self.preferences(obs)))

    # --- torch side (the gradient)
    def logits(self, obs: torch.Tensor) -> torch.Tensor:
        """h(s, .) / T, shape ``(T, A)``."""
        return self.pref_net(obs) / self.temperature

    def log_prob(self, obs: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        lp = torch.log_softmax(self.logits(obs), dim=-1)  # (T, A)
        return lp.gather(-1, z[:, :1].long()).squeeze(-1)  # (T,)

    def entropy(self, obs: torch.Tensor) -> torch.Tensor:
        """H(pi(.|s_t)) for each row of ``obs``, shape ``(T,)``."""
        lp = torch.log_softmax(self.logits(obs), dim=-1)
        return -(lp.exp() * lp).sum(-1)

    def diagnostics(self, obs: torch.Tensor, z: torch.Tensor) -> dict[str, float]:
        """Per-episode record for the trainer: the mean entropy of pi over the visited states."""
        with torch.no_grad():
            return {"entropy": float(self.entropy(obs).mean())}


class EpsilonGreedyPolicy(SoftmaxPolicy):
    """Acts epsilon-greedily on h and trains the softmax over the same h (module docstring).

    ``z`` stores (a, b(a|s)); ``importance_weights`` gives rho_t = pi(a_t|s_t) / b(a_t|s_t), which
    ``importance_weighted_loss`` multiplies into the weights w_t.
    """

    def __init__(
        self,
        n_obs: int = 4,
        n_actions: int = 2,
        hidden: int = 64,
        temperature: float = 1.0,
        init: str = "default",
        epsilon: float = 0.1,
    ) -> None:
        if not 0.0 < epsilon <= 1.0:
            raise ValueError(f"epsilon must be in (0, 1] (eps = 0 never explores and rho is undefined), got {epsilon}")
        super().__init__(n_obs, n_actions, hidden, temperature, init)
        self.epsilon = float(epsilon)

    def sample(self, obs: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, int]:
        h = self.preferences(obs)
        greedy = int(np.argmax(h))
        a = int(rng.integers(self.n_actions)) if rng.random() < self.epsilon else greedy
        b = self.epsilon / self.n_actions + (1.0 - self.epsilon) * (a == greedy)
        return np.array([a, b]), a

    def importance_weights(self, obs: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        """rho_t = pi(a_t|s_t) / b(a_t|s_t), shape ``(T,)``, no gradient."""
        with torch.no_grad():
            return self.log_prob(obs, z).exp() / z[:, 1]

    def greedy_steps(self, z: torch.Tensor) -> torch.Tensor:
        """Which steps took the greedy action, shape ``(T,)`` (bool): those whose b(a_t|s_t) is the greedy action's
        1 - eps + eps/|A| rather than eps/|A| (an exploratory draw that picks the greedy action counts as greedy;
        at eps = 1 no step is greedy)."""
        return z[:, 1] > self.epsilon / self.n_actions + (1.0 - self.epsilon) / 2

    def behaviour_entropy(self) -> float:
        """H(b(.|s)) without ties: -(1-eps+eps/|A|) log(...) - (|A|-1) eps/|A| log(eps/|A|)."""
        n, e = self.n_actions, self.epsilon
        top, rest = 1.0 - e + e / n, e / n
        return -(top * math.log(top) + (n - 1) * rest * math.log(rest))

    def diagnostics(self, obs: torch.Tensor, z: torch.Tensor) -> dict[str, float]:
        """Per episode: the entropy of the acting distribution b and of the softmax pi it trains; of the per-step
        weights rho_t, their mean, their effective share of the episode's steps ``rho_ess_share`` =
        (sum rho)^2 / (T sum rho^2) (1: every step counts alike; 1/T: one step carries the update) and the share of
        their sum on the exploratory steps, ``exploratory_rho_share`` (``greedy_steps``)."""
        rho = self.importance_weights(obs, z).double()
        explore = ~self.greedy_steps(z)
        with torch.no_grad():
            return {
                "entropy": self.behaviour_entropy(),
                "softmax_entropy": float(self.entropy(obs).mean()),
                "mean_rho": float(rho.mean()),
                "rho_ess_share": float(rho.sum() ** 2 / (len(rho) * (rho**2).sum())),
                "exploratory_rho_share": float(rho[explore].sum() / rho.sum()),
            }


def importance_weighted_loss(log_probs: torch.Tensor, weights: torch.Tensor | np.ndarray,
                             rho: torch.Tensor | np.ndarray) -> torch.Tensor:
    """REINFORCE's loss on another policy's actions, -(1/T) sum_t rho_t w_t log pi(A_t|S_t), a 0-d tensor.

    ``log_probs (T,)`` = log pi(A_t|S_t) carries the gradient; ``weights (T,)``, the w_t of
    ``helpers.reinforce.episode_weights``, and ``rho (T,)``, the importance weights pi(A_t|S_t) / b(A_t|S_t) of
    the behaviour b that chose the actions (``EpsilonGreedyPolicy.importance_weights``), are constants. With rho = 1
    it is ``helpers.reinforce.reinforce_loss``: the update that ignores the mismatch.
    """
    w = torch.as_tensor(weights, dtype=log_probs.dtype).detach()
    r = torch.as_tensor(rho, dtype=log_probs.dtype).detach()
    if log_probs.ndim != 1 or w.shape != log_probs.shape or r.shape != log_probs.shape:
        raise ValueError(f"log_probs {tuple(log_probs.shape)}, weights {tuple(w.shape)} and rho {tuple(r.shape)} "
                         "must all have shape (T,)")
    return -(log_probs * (w * r)).mean()


def egreedy_log_prob(h: torch.Tensor, actions: torch.Tensor, epsilon: float) -> torch.Tensor:
    """log b(a|s) in torch, to show that autograd finds no gradient through the argmax."""
    greedy = nn.functional.one_hot(h.argmax(-1), h.shape[-1]).to(h.dtype)
    probs = epsilon / h.shape[-1] + (1.0 - epsilon) * greedy
    return probs.gather(-1, actions[:, None]).squeeze(-1).log()
