"""Notebook 01's report figures: the score-function estimate and its variance against a baseline.

The one-step problem of the notebook: a ~ N(mu, sigma^2) at mu = 0, sigma = 1,
r(a) = 20 - (a - 1)^2, parameters theta = (mu, log sigma). The notebook derives
and computes the scores by autograd (its exercises); the report uses their
closed forms, d log pi / d mu = (a - mu) / sigma^2 and
d log pi / d log sigma = ((a - mu) / sigma)^2 - 1, which the notebook checks
agree with autograd.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from matplotlib.figure import Figure

from helpers import theory
from helpers.config import budget

A_STAR, C, MU, SIGMA = 1.0, 20.0, 0.0, 1.0
EXACT_GRADIENT = (-2 * (MU - A_STAR), -2 * SIGMA**2)  # dJ/dmu, dJ/dlog sigma of J = C - (mu - a*)^2 - sigma^2
PROBLEM = dict(a_star=A_STAR, c=C, mu=MU, sigma=SIGMA)


@dataclass(frozen=True)
class Budget:
    """What the mode changes in this notebook's figures (they train nothing: no cache)."""

    samples: int
    """Actions drawn for the score-function estimates."""


def default_budget() -> Budget:
    """This mode's budget: fast and full side by side."""
    return Budget(samples=budget(fast=20_000, full=1_000_000))


def samples(seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """Rewards (N,) and scores (N, 2) of N = ``default_budget().samples`` actions."""
    n = default_budget().samples
    gen = torch.Generator().manual_seed(seed)
    a = MU + SIGMA * torch.randn(n, generator=gen, dtype=torch.float64)
    z = (a - MU) / SIGMA
    scores = torch.stack([z / SIGMA, z**2 - 1], dim=1)
    return C - (a - A_STAR) ** 2, scores


def baseline_variance_figure() -> Figure:
    """Variance of the single-sample estimate against a constant b, with b* and E[r] marked."""
    r, scores = samples()
    bs = torch.linspace(-5.0, 40.0, 451, dtype=torch.float64)
    Curves = dict[str, np.ndarray | torch.Tensor]
    empirical: Curves = {p: theory.baseline_variance_curve(scores[:, k], r, bs) for k, p in enumerate(theory.PARAMS)}
    exact: Curves = {p: theory.quadratic_gaussian_variance(bs, **PROBLEM, param=p) for p in theory.PARAMS}
    marks: dict[str, dict[str, float]] = {
        "b*": {p: theory.quadratic_gaussian_optimal_baseline(**PROBLEM, param=p) for p in theory.PARAMS},
        "E[r]": {p: C - (MU - A_STAR) ** 2 - SIGMA**2 for p in theory.PARAMS},
    }
    return theory.plot_baseline_variance(bs, empirical, exact, marks)


def convergence_figure() -> Figure:
    """The running score-function estimate against n, with 95% CI bands, for b = 0 and b = b*."""
    r, scores = samples(seed=1)
    b_star = torch.tensor(
        [theory.quadratic_gaussian_optimal_baseline(**PROBLEM, param=p) for p in theory.PARAMS], dtype=torch.float64
    )
    counts = theory.log_counts(len(r), num=80)
    series = {
        "b = 0": theory.running_mean_ci(r[:, None] * scores, counts),
        "b = b*": theory.running_mean_ci((r[:, None] - b_star) * scores, counts),
    }
    return theory.plot_convergence(counts, series, EXACT_GRADIENT)


FIGURES: dict[str, Callable[[], Figure]] = {
    "01_baseline_variance": baseline_variance_figure,
    "01_convergence": convergence_figure,
}
"""The report's figures of this notebook: name -> function drawing it."""
TABLES: dict[str, Callable[[], list[dict[str, Any]]]] = {}
"""The report's tables of this notebook: name -> function returning its rows."""
