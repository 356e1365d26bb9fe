"""Statistics over seeds, with scipy.stats: outcomes that are often bimodal (a seed learns or it does not).

* ``iqm``: the interquartile mean, the mean of the middle half of the seeds (Agarwal et al., 2021,
  "Deep RL at the edge of the statistical precipice"): robust to one seed that fails or shines;
* ``superiority``: P(a seed of A beats a seed of B) and the exact Mann-Whitney p-value
  (``scipy.stats.mannwhitneyu`` with every permutation of the seeds), for *independent* samples only;
* ``time_to_threshold``: the Kaplan-Meier median of a time to a threshold when some seeds never get there
  within their budget (right-censored, ``scipy.stats.ecdf``), instead of a mean over the seeds that did;
* ``effective_sample_size``: how many of a set of importance-weighted samples a weighted mean really uses;
* for a few seeds (below 10, where a percentile bootstrap does not cover): ``paired`` (arms on the same seeds:
  the seeds where each is ahead and the exact sign-flip test, ``sign_flip_p``), ``holm`` (a family of tests),
  ``median_ci`` (the order-statistic interval for the median, with its exact coverage), ``share_ci``
  (Clopper-Pearson, for the share of seeds at the ceiling) and ``seeds_needed`` (a power estimate);
* for times to a threshold with censored seeds: ``logrank`` (two sets of times) and ``sign_test_p`` (the pairs
  of shared seeds that can be ordered).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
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


def superiority(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray) -> tuple[float, float]:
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


# ------------------------------------------------------------------------------------------------ small-n statistics
# Arms trained on the same run seeds share their initial weights, noise and test starts: compare them seed by seed
# (``paired``); Mann-Whitney (``superiority``) is for disjoint seeds. Intervals for the median come from the order
# statistics (``median_ci``), shares of seeds from the binomial (``share_ci``); none of them depends on an RNG seed.
EXACT_SIGN_FLIPS = 16
"""Up to this many seeds, ``sign_flip_p`` enumerates every sign pattern (2**n: exact); above, it draws
``SIGN_FLIP_DRAWS`` patterns from a fixed seed (the same p every time, within about 0.003 of the exact one)."""
SIGN_FLIP_DRAWS = 100_000


def sign_flip_p(differences: Sequence[float] | np.ndarray) -> float:
    """The two-sided sign-flip (paired permutation) p-value of the mean of per-seed differences B - A.

    If the two arms did equally well, each seed's difference would be as likely to have either sign, so each of the
    2^n sign patterns is equally likely: p is the share of patterns whose mean is at least as far from zero as the
    observed one (``scipy.stats.permutation_test`` with ``permutation_type="samples"`` on one sample). With n seeds
    it is never below 2 / 2^n (every difference of one sign: 0.0625 at n = 5), and it is 1 when all are zero.
    Exact (every pattern) up to ``EXACT_SIGN_FLIPS`` seeds; above, estimated from ``SIGN_FLIP_DRAWS`` patterns drawn
    with a fixed seed, so it is never below 2 / (SIGN_FLIP_DRAWS + 1), about 2e-5: a p-value at that floor reads
    "at most about 2e-5".
    """
    d = _values(differences, "differences")
    if np.all(d == 0):
        return 1.0
    exact = d.size <= EXACT_SIGN_FLIPS
    res = stats.permutation_test(
        (d,), _mean, permutation_type="samples", vectorized=True, alternative="two-sided",
        n_resamples=np.inf if exact else SIGN_FLIP_DRAWS, rng=None if exact else np.random.default_rng(0),
    )
    return float(min(res.pvalue, 1.0))


def _sign_flip_p_normal(d: np.ndarray) -> float:
    """The large-n form of ``sign_flip_p``: under random signs, sum(d) has mean 0 and variance sum(d^2)."""
    scale = float(np.sqrt(np.sum(d**2)))
    return 1.0 if scale == 0 else float(2 * stats.norm.sf(abs(float(np.sum(d))) / scale))


def _mean(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(x, axis=axis)


@dataclass(frozen=True)
class Paired:
    """A paired comparison of arms A and B on the same seeds: B - A seed by seed."""

    n: int
    """Seeds compared (pairs)."""
    ahead: int
    """Seeds where B scored more than A."""
    behind: int
    """Seeds where B scored less than A."""
    median_difference: float
    """Median over the seeds of B - A."""
    p: float
    """Two-sided sign-flip p-value of the mean difference (``sign_flip_p``)."""

    @property
    def ties(self) -> int:
        return self.n - self.ahead - self.behind

    def describe(self, a: str = "A", b: str = "B") -> str:
        """One line: "B ahead on 4 of 5 seeds, behind on 1; median difference +12.0; sign-flip p = 0.19"."""
        tie = f", tied on {self.ties}" if self.ties else ""
        return (f"{b} ahead of {a} on {self.ahead} of {self.n} seeds, behind on {self.behind}{tie}; median difference "
                f"{self.median_difference:+.1f}; sign-flip p = {self.p:.3g} (smallest possible: {2 / 2**self.n:.3g})")


def paired(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray) -> Paired:
    """Compare ``b`` with ``a`` seed by seed (``a[i]`` and ``b[i]`` from the same run seed): the seeds where B is
    ahead and behind, the median difference, and the sign-flip p-value of the mean difference (``sign_flip_p``)."""
    x, y = _values(a, "a"), _values(b, "b")
    if x.size != y.size:
        raise ValueError(f"a paired comparison needs one value per seed on each side, got {x.size} and {y.size}")
    d = y - x
    return Paired(int(d.size), int(np.sum(d > 0)), int(np.sum(d < 0)), float(np.median(d)), sign_flip_p(d))


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of a family of p-values (Holm, 1979): the adjusted p-values, in the given order.

    The k-th smallest of m p-values is multiplied by m - k + 1, then made non-decreasing in that order and capped
    at 1; rejecting every adjusted p below alpha keeps the chance of any false rejection in the family below alpha.
    """
    p = np.asarray(pvalues, dtype=np.float64)
    if p.ndim != 1 or p.size == 0:
        raise ValueError("holm needs a non-empty list of p-values")
    if np.any((p < 0) | (p > 1) | ~np.isfinite(p)):
        raise ValueError(f"p-values must lie in [0, 1], got {p.tolist()}")
    order = np.argsort(p, kind="stable")
    m = p.size
    adjusted = np.minimum(1.0, np.maximum.accumulate((m - np.arange(m)) * p[order]))
    out = np.empty(m)
    out[order] = adjusted
    return out.tolist()


def median_ci(x: Sequence[float] | np.ndarray, confidence: float = 0.95) -> tuple[float, float, float]:
    """The distribution-free interval for the median from the order statistics, and its exact coverage.

    [x_(k), x_(n+1-k)] of the sorted seeds covers the median of any continuous distribution with probability
    1 - 2 P(Binomial(n, 1/2) <= k - 1), whatever the distribution; k is the largest with coverage >= ``confidence``.
    With too few seeds for that (n <= 5 at 95 %), the widest interval [min, max] and its coverage below
    ``confidence`` (1 - 2^(1-n): 93.75 % at n = 5, 75 % at n = 3). Returns (low, high, coverage).
    """
    arr = np.sort(_values(x))
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    n = arr.size
    if n == 1:
        return float(arr[0]), float(arr[0]), 0.0
    covers = 1 - 2 * stats.binom.cdf(np.arange(n // 2), n, 0.5)  # covers[k - 1]: [x_(k), x_(n+1-k)]'s coverage
    k = int(np.nonzero(covers >= confidence)[0][-1]) + 1 if covers[0] >= confidence else 1
    coverage = float(covers[k - 1])
    return float(arr[k - 1]), float(arr[n - k]), coverage


def share_ci(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Clopper-Pearson interval of a share of seeds, ``k`` of ``n`` (e.g. at the 500 ceiling): never below its
    nominal coverage (``scipy.stats.binomtest(k, n).proportion_ci(method="exact")``). 5 of 5 gives [0.48, 1]."""
    if isinstance(k, bool) or isinstance(n, bool) or int(k) != k or int(n) != n or not 0 <= k <= n or n < 1:
        raise ValueError(f"share_ci needs whole numbers 0 <= k <= n, n >= 1; got k={k!r}, n={n!r}")
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="exact")
    return float(ci.low), float(ci.high)


def paired_power(differences: Sequence[float] | np.ndarray, n: int, alpha: float = 0.05, simulations: int = 400,
                 seed: int = 0) -> float:
    """The chance that ``paired`` finds p < ``alpha`` on ``n`` seeds, if the seed-by-seed differences B - A were
    drawn like the observed ``differences`` (resampled with replacement; an optimistic estimate: the observed
    differences are taken as the truth). Above 10 seeds, the sign-flip test's normal approximation stands in for it
    (``_sign_flip_p_normal``), so that a power curve takes seconds."""
    d = _values(differences, "differences")
    if n < 1 or simulations < 1:
        raise ValueError(f"n and simulations must be positive, got n={n}, simulations={simulations}")
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(simulations):
        draw = rng.choice(d, size=n, replace=True)
        hits += (sign_flip_p(draw) if n <= 10 else _sign_flip_p_normal(draw)) < alpha
    return hits / simulations


def seeds_needed(differences: Sequence[float] | np.ndarray, power: float = 0.8, alpha: float = 0.05,
                 candidates: Sequence[int] = (5, 10, 15, 20, 25, 30, 40, 50, 60, 80, 100), simulations: int = 400,
                 seed: int = 0) -> int | None:
    """The fewest seeds among ``candidates`` whose ``paired_power`` reaches ``power`` (None: not even the last):
    how many seeds a paired claim needs, estimated from the observed differences (``paired_power``'s caveat)."""
    if not 0 < power < 1:
        raise ValueError(f"power must be in (0, 1), got {power}")
    for n in sorted(candidates):
        if paired_power(differences, n, alpha, simulations, seed) >= power:
            return int(n)
    return None


def logrank(a: Sequence[tuple[float, bool]], b: Sequence[tuple[float, bool]]) -> tuple[float, float]:
    """The two-sided logrank test of two sets of right-censored times, each ``(time, the event happened)``: ``(p,
    statistic)``, a statistic above 0 when ``a`` has more events than expected (its times are shorter).

    ``scipy.stats.logrank`` on ``scipy.stats.CensoredData`` (a time without the event is "later than this"); it
    treats the two sets as independent samples. With nothing to compare (no event in either set, or no event at a
    time when both sets were still at risk, where scipy's statistic is undefined) it is (1, 0).
    """
    if not any(event for _, event in [*a, *b]):
        return 1.0, 0.0

    def data(times: Sequence[tuple[float, bool]]) -> stats.CensoredData:
        return stats.CensoredData(uncensored=[t for t, e in times if e], right=[t for t, e in times if not e])

    res = stats.logrank(data(a), data(b))
    if not np.isfinite(res.pvalue):  # e.g. one time each, tied, or the only event after the other set left
        return 1.0, 0.0
    return float(res.pvalue), float(res.statistic)


def sign_test_p(ahead: int, behind: int) -> float:
    """The exact two-sided sign test of ``ahead`` pairs against ``behind`` (ties left out): ``scipy.stats.binomtest``
    at 1/2; 1 when no pair is ordered. At 5 of 5 it is 2 / 2^5 = 0.0625."""
    n = ahead + behind
    return float(stats.binomtest(ahead, n).pvalue) if n else 1.0
