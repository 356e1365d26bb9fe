"""Statistics over seeds, with scipy.stats: outcomes that are often bimodal (a seed learns or it does not).

* ``iqm``: the interquartile mean, the mean of the middle half of the seeds (Agarwal et al., 2021,
  "Deep RL at the edge of the statistical precipice"): robust to one seed that fails or shines;
* ``bootstrap_ci``: a percentile bootstrap interval of any of these statistics (``scipy.stats.bootstrap``);
* ``summarise``: median, IQM with its interval, and every seed, for one method's outcomes (``summary_columns``:
  the same as a table's columns);
* ``superiority``: P(a seed of A beats a seed of B) and the exact Mann-Whitney p-value
  (``scipy.stats.mannwhitneyu`` with every permutation of the seeds), for *independent* samples only;
* ``time_to_threshold``: the Kaplan-Meier median of a time to a threshold when some seeds never get there
  within their budget (right-censored, ``scipy.stats.ecdf``), instead of a mean over the seeds that did;
* ``effective_sample_size``: how many of a set of importance-weighted samples a weighted mean really uses.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from scipy import stats

Statistic = Callable[..., Any]


def _values(x: Sequence[float] | np.ndarray, what: str = "values") -> np.ndarray:
    arr = np.asarray(x, dtype=np.float64).reshape(-1)
    if arr.size == 0:
        raise ValueError(f"{what} is empty: give at least one seed's outcome")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} contains NaN or infinity: {arr.tolist()}")
    return arr


def iqm(x: Sequence[float] | np.ndarray, axis: int | None = None) -> float | np.ndarray:
    """The interquartile mean: the mean after dropping the lowest and the highest quarter (``trim_mean(x, 0.25)``)."""
    if axis is None:
        return float(stats.trim_mean(_values(x), 0.25))
    return stats.trim_mean(np.asarray(x, dtype=np.float64), 0.25, axis=axis)


def bootstrap_ci(
    x: Sequence[float] | np.ndarray,
    statistic: Statistic = iqm,
    confidence: float = 0.95,
    n_resamples: int = 10_000,
    seed: int = 0,
) -> tuple[float, float]:
    """A percentile bootstrap interval of ``statistic`` over the seeds (resampled with replacement).

    ``statistic(x, axis=...)`` must reduce along ``axis`` (``iqm``, ``np.mean``, ``np.median`` do).

    With few seeds the interval is wide, as it should be; with one seed, or all seeds equal, it is a point.
    """
    arr = _values(x)
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if arr.size == 1 or np.all(arr == arr[0]):
        value = float(statistic(arr, axis=0))
        return value, value

    def stat(sample: np.ndarray, axis: int = -1) -> np.ndarray:
        return statistic(sample, axis=axis)

    res = stats.bootstrap(
        (arr,), stat, confidence_level=confidence, n_resamples=n_resamples, method="percentile",
        vectorized=True, rng=np.random.default_rng(seed),
    )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def summarise(x: Sequence[float] | np.ndarray, confidence: float = 0.95, seed: int = 0) -> dict[str, Any]:
    """Median, IQM and its bootstrap interval, and every seed's value, in seed order."""
    arr = _values(x)
    lo, hi = bootstrap_ci(arr, iqm, confidence=confidence, seed=seed)
    return {
        "n": int(arr.size),
        "median": float(np.median(arr)),
        "iqm": iqm(arr),
        "iqm_lo": lo,
        "iqm_hi": hi,
        "seeds": arr.tolist(),
    }


def summary_columns(x: Sequence[float] | np.ndarray, what: str = "test reward") -> dict[str, Any]:
    """``summarise`` as a table's columns: ``"<what> median"``, ``"<what> IQM"``, ``"IQM 95% CI low"``, ``"IQM 95%
    CI high"`` and ``"<what> per seed"`` (every seed's value in seed order, rounded to whole units, " / " between)."""
    s = summarise(x)
    return {f"{what} median": s["median"], f"{what} IQM": s["iqm"], "IQM 95% CI low": s["iqm_lo"],
            "IQM 95% CI high": s["iqm_hi"], f"{what} per seed": " / ".join(f"{v:.0f}" for v in s["seeds"])}


def superiority(a: Sequence[float], b: Sequence[float]) -> tuple[float, float]:
    """How often a seed of ``a`` beats a seed of ``b`` (ties count half), and the exact two-sided p-value.

    P(a > b) is the Mann-Whitney U of ``a`` over ``n_a n_b``; the p-value of "no difference" is scipy's
    two-sided one (twice the smaller one-sided p): from U's exact distribution when no two values tie, else
    from every way of splitting the pooled seeds into groups of ``n_a`` and ``n_b`` (``PERMUTATIONS`` random
    splits, seeded, when there are more: the p-value is then within about 0.005 of the exact one). The two
    samples must be independent: different seeds, or runs that share nothing. With one seed on a side
    there is no test: the p-value is nan.
    """
    x, y = _values(a, "a"), _values(b, "b")
    if x.size < 2 or y.size < 2:  # one seed on a side: no test (the share alone, p = nan)
        u = stats.mannwhitneyu(x, y, alternative="two-sided", method="asymptotic").statistic
        return float(u) / (x.size * y.size), float("nan")
    res = stats.mannwhitneyu(x, y, alternative="two-sided", method=_mann_whitney_method(x, y))
    return float(res.statistic) / (x.size * y.size), float(res.pvalue)


PERMUTATIONS = 20_000
"""Random splits of the pooled seeds for the p-value when there are ties and more splits than this."""


def _mann_whitney_method(x: np.ndarray, y: np.ndarray) -> str | stats.PermutationMethod:
    """scipy's exact null distribution without ties; with ties, every split (or ``PERMUTATIONS`` random ones)."""
    if np.unique(np.concatenate([x, y])).size == x.size + y.size:
        return "exact"
    if math.comb(x.size + y.size, x.size) <= PERMUTATIONS:
        return stats.PermutationMethod(n_resamples=np.inf)
    return stats.PermutationMethod(n_resamples=PERMUTATIONS, rng=np.random.default_rng(0))


def time_to_threshold(
    times: Sequence[float | None], budgets: Sequence[float] | float
) -> dict[str, Any]:
    """The Kaplan-Meier median time to a threshold over seeds, with the seeds that never got there censored.

    ``times[i]`` is seed i's time (steps or seconds) when it first reached the threshold, or None if it did
    not within its budget ``budgets[i]`` (one number for all seeds, or one per seed). A mean over the seeds
    that got there is biased towards fast seeds (survivor bias); the median here counts the others as
    "later than their budget". Returns ``reached`` (how many seeds got there), ``n``, ``median`` (None when
    fewer than half got there: "not reached by half the seeds within the budget") and the per-seed times.
    """
    n = len(times)
    if n == 0:
        raise ValueError("times is empty: give at least one seed")
    caps = np.broadcast_to(np.asarray(budgets, dtype=np.float64), (n,))
    done = np.array([t is not None for t in times])
    t = np.array([float(v) if v is not None else float(c) for v, c in zip(times, caps, strict=True)])
    if np.any(t < 0) or not np.all(np.isfinite(t)):
        raise ValueError(f"times and budgets must be finite and non-negative, got {t.tolist()}")
    if np.any(done & (t > caps)):
        raise ValueError("a seed reached the threshold after its budget: check times against budgets")
    median = None
    if done.any():
        sf = stats.ecdf(stats.CensoredData(uncensored=t[done], right=t[~done])).sf
        below = np.nonzero(sf.probabilities <= 0.5)[0]
        if below.size:
            median = float(sf.quantiles[below[0]])
    return {"reached": int(done.sum()), "n": n, "median": median, "times": [v for v in times]}


def effective_sample_size(log_weights: np.ndarray) -> float:
    """(sum w)^2 / sum w^2 for w = exp(log_weights): how many of the samples the weighted mean really uses."""
    lw = np.asarray(log_weights, dtype=np.float64)
    w = np.exp(lw - lw.max())
    return float(w.sum() ** 2 / (w**2).sum())
