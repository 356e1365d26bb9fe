"""Statistics, exact moments and plots for the policy-gradient theory notebook (01).

The notebook teaches the estimators themselves (the score-function estimate
``(r - b) * d log pi``, REINFORCE's sum over steps); this module holds what it
only uses:

* confidence intervals of Monte Carlo means, all at once for many sample
  counts (``running_mean_ci``) or many independent batches (``coverage``);
* the variance of the score-function estimate as a function of a constant
  baseline ``b``, from samples (``baseline_variance_curve``) and, for the
  notebook's one-step problem, in closed form
  (``quadratic_gaussian_variance``, ``quadratic_gaussian_optimal_baseline``);
* the notebook's three figures.

Notation (the notebook's equations): a policy ``a ~ N(mu, sigma^2)`` with
parameters ``theta = (mu, log sigma)``, a reward ``r(a)``, the score
``s(a) = d log N(a; mu, sigma) / d theta_k`` of one parameter, and the
single-sample estimate ``g = (r(a) - b) s(a)`` of ``dJ/dtheta_k``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from statistics import NormalDist
from typing import Literal

import matplotlib.pyplot as plt
import numpy as np
import torch
from matplotlib.figure import Figure

Param = Literal["mu", "log_sigma"]
PARAMS: tuple[Param, ...] = ("mu", "log_sigma")
PARAM_LABELS = {"mu": r"$\partial J/\partial\mu$", "log_sigma": r"$\partial J/\partial\log\sigma$"}


# ------------------------------------------------------------ confidence intervals
def z_value(level: float = 0.95) -> float:
    """The two-sided normal quantile: ``P(|Z| <= z) = level`` (1.96 for 95 %)."""
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be strictly between 0 and 1, got {level!r}")
    return NormalDist().inv_cdf(0.5 + level / 2.0)


def _float64(x: torch.Tensor | np.ndarray | Sequence[float], what: str) -> torch.Tensor:
    t = torch.as_tensor(np.asarray(x.detach().cpu() if isinstance(x, torch.Tensor) else x, dtype=np.float64))
    if not torch.isfinite(t).all():
        raise ValueError(f"{what} contains NaN or infinity")
    return t


def mean_ci(
    x: torch.Tensor | np.ndarray, level: float = 0.95, dim: int = 0
) -> tuple[torch.Tensor, torch.Tensor]:
    """Monte Carlo mean along ``dim`` and the half-width of its CI, ``z * std / sqrt(n)``.

    The central limit theorem makes ``mean +- z std/sqrt(n)`` an approximate
    ``level`` confidence interval for the expectation (``std`` with n - 1).
    Returns float64 tensors with ``dim`` removed.
    """
    t = _float64(x, "x")
    if t.ndim == 0:
        raise ValueError("x must have a sample dimension, got a scalar")
    n = t.shape[dim]
    if n < 2:
        raise ValueError(f"need at least 2 samples along dim {dim} for a confidence interval, got {n}")
    z = z_value(level)
    return t.mean(dim), z * t.std(dim, correction=1) / math.sqrt(n)


def log_counts(n: int, num: int = 60, start: int = 10) -> np.ndarray:
    """About ``num`` distinct sample counts from ``start`` to ``n``, evenly spaced in log scale."""
    if not 2 <= start <= n:
        raise ValueError(f"need 2 <= start <= n, got start={start}, n={n}")
    if num < 2:
        raise ValueError(f"num must be at least 2, got {num}")
    return np.unique(np.geomspace(start, n, num).round().astype(np.int64))


def running_mean_ci(
    x: torch.Tensor | np.ndarray, counts: Sequence[int] | np.ndarray, level: float = 0.95
) -> tuple[torch.Tensor, torch.Tensor]:
    """``mean_ci`` of the first ``m`` samples, for every ``m`` in ``counts``, in one pass.

    Shapes: ``x (n,)`` or ``(n, k)``; returns ``means, half_widths`` of shape
    ``(len(counts),)`` or ``(len(counts), k)``. Uses cumulative sums of ``x`` and
    ``x**2`` (float64), so a million samples cost a few milliseconds.
    """
    t = _float64(x, "x")
    if t.ndim not in (1, 2):
        raise ValueError(f"x must have shape (n,) or (n, k), got {tuple(t.shape)}")
    m = torch.as_tensor(np.asarray(counts, dtype=np.int64))
    if m.ndim != 1 or len(m) == 0:
        raise ValueError("counts must be a non-empty 1-D sequence of sample counts")
    if int(m.min()) < 2 or int(m.max()) > t.shape[0]:
        raise ValueError(f"counts must lie in [2, {t.shape[0]}], got [{int(m.min())}, {int(m.max())}]")
    s1 = torch.cumsum(t, 0)[m - 1]
    s2 = torch.cumsum(t * t, 0)[m - 1]
    mf = m.to(torch.float64).reshape(-1, *([1] * (t.ndim - 1)))
    mean = s1 / mf
    var = ((s2 - s1 * mean) / (mf - 1)).clamp_min(0.0)
    return mean, z_value(level) * torch.sqrt(var / mf)


def coverage(
    x: torch.Tensor | np.ndarray, exact: torch.Tensor | np.ndarray | Sequence[float], level: float = 0.95
) -> torch.Tensor:
    """The fraction of independent batches whose ``level`` CI contains ``exact``.

    Shapes: ``x (batches, n)`` or ``(batches, n, k)``, ``exact ()`` or ``(k,)``.
    An honest interval covers the exact value in about ``level`` of the batches.
    """
    t = _float64(x, "x")
    if t.ndim not in (2, 3):
        raise ValueError(f"x must have shape (batches, n) or (batches, n, k), got {tuple(t.shape)}")
    e = _float64(exact, "exact")
    if e.shape != t.shape[2:]:
        raise ValueError(f"exact has shape {tuple(e.shape)}, expected {tuple(t.shape[2:])}")
    mean, half = mean_ci(t, level, dim=1)
    return ((mean - e).abs() <= half).to(torch.float64).mean(0)


def false_alarm_rate(n: int, limit: float = 4.0) -> float:
    """P(max_i |z_i| >= limit) for ``n`` independent standard normal ``z_i``: how often a correct estimate fails.

    One component: ``erfc(limit / sqrt 2)`` (about 1 in 15,800 for 4); ``n``: ``1 - (1 - p)^n``.
    """
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    p = math.erfc(limit / math.sqrt(2.0))
    return 1.0 - (1.0 - p) ** n


@dataclass
class Agreement:
    """Monte Carlo estimates next to the exact values they estimate, printed as a table.

    ``z`` is ``(estimate - exact) / standard error``: within +-1.96 for about
    95 % of honest estimates, and beyond +-4 about once in 16,000.
    """

    names: Sequence[str]
    estimates: torch.Tensor | np.ndarray | Sequence[float]
    half_widths: torch.Tensor | np.ndarray | Sequence[float]
    exact: torch.Tensor | np.ndarray | Sequence[float]
    level: float = 0.95

    def __post_init__(self) -> None:
        self._est = _np(self.estimates).reshape(-1)
        self._half = _np(self.half_widths).reshape(-1)
        self._exact = _np(self.exact).reshape(-1)
        if not len(self.names) == len(self._est) == len(self._half) == len(self._exact):
            raise ValueError(
                f"{len(self.names)} names, {len(self._est)} estimates, {len(self._half)} half-widths and "
                f"{len(self._exact)} exact values: they must match"
            )
        if np.any(self._half < 0) or not np.all(np.isfinite(self._half)):
            raise ValueError("half-widths must be finite and non-negative")

    @property
    def z(self) -> np.ndarray:
        """Standardised errors ``(estimate - exact) / se``, ``se = half_width / z_value(level)``."""
        se = self._half / z_value(self.level)
        diff = self._est - self._exact
        with np.errstate(divide="ignore", invalid="ignore"):
            z = diff / se
        return np.where(se > 0, z, np.where(np.isclose(diff, 0.0), 0.0, np.inf))

    @property
    def max_abs_z(self) -> float:
        return float(np.max(np.abs(self.z)))

    def __str__(self) -> str:
        width = max(len(n) for n in self.names)
        pct = f"{100 * self.level:g}%"
        head = f"{'':{width}}  {'estimate +- ' + pct + ' CI':>24}  {'exact':>9}  {'z':>6}  inside CI"
        rows = [head]
        for name, e, h, x, z in zip(self.names, self._est, self._half, self._exact, self.z, strict=True):
            inside = "yes" if abs(e - x) <= h else "no"
            rows.append(f"{name:{width}}  {e:+12.4f} +- {h:<8.4f}  {x:+9.4f}  {z:+6.2f}  {inside}")
        return "\n".join(rows)


# ---------------------------------------------------------- variance against b
def baseline_variance_curve(
    scores: torch.Tensor | np.ndarray, rewards: torch.Tensor | np.ndarray, baselines: torch.Tensor | np.ndarray
) -> torch.Tensor:
    """Sample variance of the single-sample estimate ``(r - b) s`` for every ``b`` in ``baselines``.

    ``Var_b = E[(r - b)^2 s^2] - (E[(r - b) s])^2`` is a quadratic in ``b``; it
    is evaluated from the five sample moments ``E[s^2], E[r s^2], E[r^2 s^2],
    E[r s], E[s]`` (float64, with the n - 1 correction), so a fine grid of
    ``b`` costs nothing. Shapes: ``scores, rewards (n,)``, ``baselines (m,)``;
    returns ``(m,)``.
    """
    s, r, b = _float64(scores, "scores"), _float64(rewards, "rewards"), _float64(baselines, "baselines")
    if s.ndim != 1 or s.shape != r.shape:
        raise ValueError(f"scores and rewards must both have shape (n,), got {tuple(s.shape)} and {tuple(r.shape)}")
    if len(s) < 2:
        raise ValueError("need at least 2 samples")
    b = b.reshape(-1)
    n = len(s)
    ss, rss, rrss = (s * s).mean(), (r * s * s).mean(), (r * r * s * s).mean()
    rs, s1 = (r * s).mean(), s.mean()
    second = rrss - 2 * b * rss + b * b * ss
    first = rs - b * s1
    return (second - first * first) * n / (n - 1)


def _check_problem(sigma: float, param: str) -> None:
    if not (math.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma must be a positive number, got {sigma!r}")
    if param not in PARAMS:
        raise ValueError(f"param must be one of {PARAMS}, got {param!r}")


def quadratic_gaussian_optimal_baseline(*, a_star: float, c: float, mu: float, sigma: float, param: Param) -> float:
    """The exact ``b* = E[s^2 r] / E[s^2]`` for ``a ~ N(mu, sigma^2)``, ``r(a) = c - (a - a_star)^2``.

    With ``d = mu - a_star`` and ``z = (a - mu)/sigma``: the score of ``mu`` is
    ``z / sigma`` and gives ``b* = c - d^2 - 3 sigma^2``; the score of ``log
    sigma`` is ``z^2 - 1`` and gives ``b* = c - d^2 - 5 sigma^2``. Both lie below
    ``E[r] = c - d^2 - sigma^2``: the samples with a large score are the far
    ones, whose reward is low.
    """
    _check_problem(sigma, param)
    k = 3.0 if param == "mu" else 5.0
    return c - (mu - a_star) ** 2 - k * sigma**2


def quadratic_gaussian_variance(
    b: float | np.ndarray | torch.Tensor, *, a_star: float, c: float, mu: float, sigma: float, param: Param
) -> np.ndarray:
    """Exact variance of the single-sample estimate ``(r(a) - b) s(a)`` of ``dJ/d param``.

    Problem: ``a ~ N(mu, sigma^2)``, ``r(a) = c - (a - a_star)^2``. Write
    ``d = mu - a_star``, ``a = mu + sigma z`` and ``k = c - d^2 - b``, so that
    ``r - b = k - 2 d sigma z - sigma^2 z^2``; the Gaussian moments
    ``E z^2, z^4, z^6, z^8 = 1, 3, 15, 105`` then give

    * ``mu`` (score ``z/sigma``, mean ``-2d``):
      ``Var = (k^2 - 6 k sigma^2)/sigma^2 + 8 d^2 + 15 sigma^2``;
    * ``log_sigma`` (score ``z^2 - 1``, mean ``-2 sigma^2``):
      ``Var = 2 k^2 - 20 k sigma^2 + 40 d^2 sigma^2 + 74 sigma^4``.

    Both are quadratics in ``b``, smallest at
    ``quadratic_gaussian_optimal_baseline``. Returns an array shaped like ``b``.
    """
    _check_problem(sigma, param)
    bb = np.asarray(b.detach().cpu() if isinstance(b, torch.Tensor) else b, dtype=np.float64)
    d2, s2 = (mu - a_star) ** 2, sigma**2
    k = c - d2 - bb
    if param == "mu":
        return (k * k - 6 * k * s2) / s2 + 8 * d2 + 15 * s2
    return 2 * k * k - 20 * k * s2 + 40 * d2 * s2 + 74 * s2 * s2


# ---------------------------------------------------------------------- figures
def _colours() -> list[str]:
    return list(plt.rcParams["axes.prop_cycle"].by_key()["color"])


def _np(x: torch.Tensor | np.ndarray | Sequence[float]) -> np.ndarray:
    return np.asarray(x.detach().cpu() if isinstance(x, torch.Tensor) else x, dtype=np.float64)


def plot_convergence(
    counts: Sequence[int] | np.ndarray,
    series: Mapping[str, tuple[torch.Tensor | np.ndarray, torch.Tensor | np.ndarray]],
    exact: Sequence[float] | np.ndarray | torch.Tensor,
    titles: Sequence[str] = (PARAM_LABELS["mu"], PARAM_LABELS["log_sigma"]),
) -> Figure:
    """Running estimate against the number of samples, with its CI band, one panel per parameter.

    ``series`` maps a label (e.g. ``"b = 0"``) to ``(means, half_widths)`` from
    ``running_mean_ci``, each ``(len(counts), k)``; ``exact`` has length ``k``.
    """
    n = _np(counts)
    ex = _np(exact).reshape(-1)
    if len(series) == 0:
        raise ValueError("series is empty")
    if len(titles) != len(ex):
        raise ValueError(f"{len(titles)} titles for {len(ex)} parameters")
    fig, axes = plt.subplots(1, len(ex), figsize=(5.2 * len(ex), 3.6), squeeze=False)
    for j, ax in enumerate(axes[0]):
        for (label, (mean, half)), colour in zip(series.items(), _colours(), strict=False):
            m, h = _np(mean).reshape(len(n), -1)[:, j], _np(half).reshape(len(n), -1)[:, j]
            ax.fill_between(n, m - h, m + h, color=colour, alpha=0.2, linewidth=0)
            ax.plot(n, m, color=colour, label=f"{label} (95% CI band)")
        ax.axhline(ex[j], color="black", linestyle="--", linewidth=1.2, label=f"exact = {ex[j]:.4g}")
        ax.set_xscale("log")
        ax.set_xlabel("number of samples n")
        ax.set_title(titles[j])
        # frame the bands from about n = 100 on; the first few samples may overshoot
        late = n >= min(100, n[-1])
        spread = max(float(np.max(_np(h).reshape(len(n), -1)[late, j])) for _, h in series.values())
        ax.set_ylim(ex[j] - 1.6 * spread - 1e-9, ex[j] + 1.6 * spread + 1e-9)
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel("score-function estimate")
    fig.tight_layout()
    return fig


def plot_half_widths(
    counts: Sequence[int] | np.ndarray,
    series: Mapping[str, tuple[torch.Tensor | np.ndarray, torch.Tensor | np.ndarray]],
    titles: Sequence[str] = (PARAM_LABELS["mu"], PARAM_LABELS["log_sigma"]),
) -> Figure:
    """The 95% CI half-width of each running estimate against the number of samples, log-log, one panel per parameter.

    ``series`` is ``plot_convergence``'s (``running_mean_ci``'s ``(means, half_widths)`` per label). A mean's
    half-width falls as ``1 / sqrt(n)``: a line of slope -1/2 here (the grey dashes, through the first series'
    last point); the vertical gap between two lines is the log of the ratio of their widths, the square root of
    the ratio of the variances.
    """
    n = _np(counts).astype(np.float64)
    if len(series) == 0:
        raise ValueError("series is empty")
    halves = {label: _np(h).reshape(len(n), -1) for label, (_, h) in series.items()}
    k = next(iter(halves.values())).shape[1]
    if len(titles) != k:
        raise ValueError(f"{len(titles)} titles for {k} parameters")
    fig, axes = plt.subplots(1, k, figsize=(5.2 * k, 3.6), squeeze=False)
    for j, ax in enumerate(axes[0]):
        for (label, h), colour in zip(halves.items(), _colours(), strict=False):
            ax.loglog(n, h[:, j], color=colour, label=f"{label}: 95% CI half-width")
        last = next(iter(halves.values()))[-1, j]
        ax.loglog(n, last * np.sqrt(n[-1] / n), color="0.5", linestyle="--", linewidth=1, label="slope -1/2")
        ax.set_xlabel("number of samples n")
        ax.set_title(titles[j])
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel("half-width of the 95% CI")
    fig.tight_layout()
    return fig


def plot_baseline_variance(
    baselines: np.ndarray | torch.Tensor,
    empirical: Mapping[str, np.ndarray | torch.Tensor],
    exact: Mapping[str, np.ndarray | torch.Tensor],
    marks: Mapping[str, Mapping[str, float]],
    titles: Mapping[str, str] = PARAM_LABELS,
) -> Figure:
    """Variance of the single-sample estimate against a constant baseline, one panel per parameter.

    ``empirical`` and ``exact`` map a parameter name to a curve over
    ``baselines``; ``marks`` maps a label (``"b*"``, ``"E[r]"``) to
    ``{param: b}``, drawn as vertical lines.
    """
    b = _np(baselines)
    params = list(empirical)
    if not params or set(params) != set(exact):
        raise ValueError("empirical and exact must name the same, non-empty set of parameters")
    fig, axes = plt.subplots(1, len(params), figsize=(5.2 * len(params), 3.6), squeeze=False)
    styles = ["-", ":", "-.", (0, (5, 2, 1, 2))]
    for ax, p in zip(axes[0], params, strict=True):
        ax.plot(b, _np(exact[p]), color="black", linestyle="--", linewidth=1.2, label="exact")
        ax.plot(b, _np(empirical[p]), color="C0", alpha=0.8, label="from samples")
        for (label, where), colour, ls in zip(marks.items(), ["C3", "C2", "C1", "C4"], styles, strict=False):
            if p in where:
                ax.axvline(where[p], color=colour, linestyle=ls, label=f"{label} = {where[p]:.3g}")
        ax.set_yscale("log")
        ax.set_xlabel("constant baseline b")
        ax.set_title(f"variance of one sample of {titles.get(p, p)}")
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel(r"Var$[(r - b)\,\partial\log\pi]$")
    fig.tight_layout()
    return fig


def plot_estimates(
    labels: Sequence[str],
    means: Sequence[float] | np.ndarray | torch.Tensor,
    half_widths: Sequence[float] | np.ndarray | torch.Tensor,
    targets: Mapping[str, float],
    title: str = "",
) -> Figure:
    """Several estimates with their 95 % CIs as horizontal error bars, and the exact targets as lines."""
    m, h = _np(means).reshape(-1), _np(half_widths).reshape(-1)
    if not len(labels) == len(m) == len(h):
        raise ValueError(f"{len(labels)} labels, {len(m)} means and {len(h)} half-widths")
    fig, ax = plt.subplots(figsize=(7.5, 0.55 * len(labels) + 1.4))
    y = np.arange(len(labels))[::-1]
    ax.errorbar(m, y, xerr=h, fmt="o", color="C0", capsize=4)
    for (label, value), colour, ls in zip(targets.items(), ["black", "C3", "C2"], ["--", ":", "-."], strict=False):
        ax.axvline(value, color=colour, linestyle=ls, label=f"{label} = {value:.4g}")
    ax.set_yticks(y, labels)
    ax.set_xlabel("estimate (95% CI)")
    ax.set_title(title)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig
