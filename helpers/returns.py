"""Discounted returns and their normalisation (the weights of REINFORCE).

The reference implementations behind the exercise checks, and what the
trainer uses.
"""

from __future__ import annotations

import numpy as np


def discounted_returns(rewards: np.ndarray | list[float], gamma: float) -> np.ndarray:
    """Return-to-go G_t = sum_{k=t}^{T-1} gamma^(k-t) r_k for every t, shape (T,).

    Computed backwards, G_t = r_t + gamma G_{t+1} with G_T = 0 (Sutton & Barto,
    eq. 3.9), in float64.
    """
    if not 0.0 <= gamma <= 1.0:
        raise ValueError(f"gamma must be in [0, 1], got {gamma}")
    r = np.asarray(rewards, dtype=np.float64)
    if r.ndim != 1:
        raise ValueError(f"rewards must be one episode, shape (T,), got shape {r.shape}")
    gamma = float(gamma)
    out, g = r.tolist(), 0.0  # Python floats: the same IEEE operations as float64 scalars, faster per step
    for t in range(len(out) - 1, -1, -1):
        g = out[t] + gamma * g
        out[t] = g
    return np.array(out, dtype=np.float64)


NORMALISE_EPS = 1e-8
"""The guard of ``normalise``: the std plus 1e-8, so that a constant return maps to 0, not NaN."""


def normalise(x: np.ndarray, eps: float = NORMALISE_EPS) -> np.ndarray:
    """(x - mean(x)) / (std(x) + eps): zero mean, unit variance over the episode.

    Not confined to [-1, 1]: a value k standard deviations from the mean maps to k.
    """
    x = np.asarray(x, dtype=np.float64)
    return (x - x.mean()) / (x.std() + eps)
