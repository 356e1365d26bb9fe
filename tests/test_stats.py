"""helpers.stats: IQM, Mann-Whitney, censored times, effective sample size, paired tests, Holm, small-n intervals."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from helpers import stats


def test_iqm_is_the_mean_of_the_middle_half():
    assert stats.iqm([1, 2, 3, 4, 5, 6, 7, 100]) == pytest.approx(4.5)  # drops 1, 2 and 7, 100
    assert stats.iqm([9, 9, 9, 292, 500]) == pytest.approx((9 + 9 + 292) / 3)  # one seed trimmed at each end
    np.testing.assert_allclose(stats.iqm(np.array([[1, 2, 3, 100], [0, 0, 4, 4]]), axis=1), [2.5, 2.0])
    assert stats.iqm([3.0]) == 3.0
    with pytest.raises(ValueError, match="empty"):
        stats.iqm([])
    with pytest.raises(ValueError, match="NaN"):
        stats.iqm([1.0, float("nan")])


def _brute_force_p(x, y) -> float:
    """Twice the smaller one-sided p over every split of the pooled values (scipy's two-sided definition)."""
    pooled = np.concatenate([x, y])
    n, m = len(x), len(y)

    def u(idx):
        a = pooled[list(idx)]
        b = np.delete(pooled, list(idx))
        return sum((ai > bj) + 0.5 * (ai == bj) for ai in a for bj in b)

    u0 = u(range(n))
    null = np.array([u(idx) for idx in itertools.combinations(range(n + m), n)])
    return min(1.0, 2 * min(np.mean(null >= u0 - 1e-9), np.mean(null <= u0 + 1e-9)))


@pytest.mark.parametrize(
    ("a", "b"),
    [([6, 7, 8, 9, 10], [1, 2, 3, 4, 5]), ([500, 500, 500], [9.3, 292, 500, 292]), ([1, 2, 3], [2, 3, 4, 5])],
)
def test_superiority_matches_a_brute_force_permutation_test(a, b):
    share, p = stats.superiority(a, b)
    x, y = np.asarray(a, float), np.asarray(b, float)
    assert share == pytest.approx(np.mean([(xi > yj) + 0.5 * (xi == yj) for xi in x for yj in y]))
    assert p == pytest.approx(_brute_force_p(x, y))


def test_superiority_edge_cases():
    assert stats.superiority([6, 7, 8, 9, 10], [1, 2, 3, 4, 5])[0] == 1.0
    share, p = stats.superiority([1.0, 1.0], [1.0])
    assert share == 0.5 and math.isnan(p)  # one seed on a side: no test
    with pytest.raises(ValueError, match="empty"):
        stats.superiority([], [1.0])


def test_time_to_threshold_counts_the_seeds_that_never_got_there():
    got = stats.time_to_threshold([100, 200, None, 150, None], 300)
    assert got["reached"] == 3 and got["n"] == 5
    assert got["median"] == 200.0  # Kaplan-Meier: S drops to 0.4 at 200 (the mean of the three, 150, is biased)
    assert stats.time_to_threshold([100, None, None, None, None], 300)["median"] is None
    assert stats.time_to_threshold([5.0, 7.0], [10.0, 10.0])["median"] == 5.0
    with pytest.raises(ValueError, match="after its budget"):
        stats.time_to_threshold([400], 300)
    with pytest.raises(ValueError, match="empty"):
        stats.time_to_threshold([], 300)


def test_effective_sample_size():
    assert stats.effective_sample_size(np.zeros(10)) == pytest.approx(10.0)
    assert stats.effective_sample_size(np.array([0.0, -50.0, -50.0])) == pytest.approx(1.0)


# ------------------------------------------------------------------------------- paired tests, Holm, small-n intervals
def _every_sign_pattern(d: list[float]) -> float:
    """Brute force: the share of the 2^n sign patterns whose |sum| is at least the observed |sum|."""
    observed = abs(sum(d))
    patterns = itertools.product((-1, 1), repeat=len(d))
    sums = [abs(sum(s * x for s, x in zip(signs, d, strict=True))) for signs in patterns]
    return sum(v >= observed - 1e-9 for v in sums) / len(sums)


@pytest.mark.parametrize("b_minus_a", [
    [3.0, 5.0, 1.0, 7.0, 2.0],  # 5 of 5 ahead: 2/32
    [2.0, 2.0, -2.0, 5.0, 0.0, 5.0, 1.0, -1.0, 4.0],  # ties in size and a zero difference
    [475.0, -475.0, 475.0, 475.0, 10.0, 0.0, 0.0, 3.0],  # ceiling seeds tie at 475
    [0.5, -3.0, 2.0, 9.0, -1.0, 4.0, 6.0, 8.0, 7.0, 10.0, 11.0, 12.0, 13.0, 14.0],  # 14 pairs
])
def test_paired_is_the_exact_sign_flip_test(b_minus_a):
    d = np.array(b_minus_a)
    a = np.linspace(20.0, 300.0, d.size)
    res = stats.paired(a, a + d)
    assert res.p == pytest.approx(_every_sign_pattern(b_minus_a), abs=1e-9)
    assert (res.n, res.ahead, res.behind, res.ties) == (d.size, int(np.sum(d > 0)), int(np.sum(d < 0)),
                                                        int(np.sum(d == 0)))
    assert res.median_difference == pytest.approx(float(np.median(d)))
    assert stats.paired(a + d, a).p == pytest.approx(res.p)  # two-sided: the order of the arms does not matter


def test_sign_flip_p_refuses_what_it_cannot_test():
    for bad, words in (([], "empty"), ([1.0, float("nan")], "NaN")):
        with pytest.raises(ValueError, match=words):
            stats.sign_flip_p(bad)


def test_sign_flip_p_above_the_exact_limit_is_fixed_and_close():
    d = np.random.default_rng(4).normal(0.4, 1.0, size=stats.EXACT_SIGN_FLIPS + 4)
    p = stats.sign_flip_p(d)
    assert p == stats.sign_flip_p(d)  # no RNG of its own moves it
    assert p == pytest.approx(stats._sign_flip_p_normal(d), abs=0.02)


def test_paired_at_five_seeds_and_its_edge_cases():
    assert stats.paired([1, 2, 3, 4, 5], [2, 3, 4, 5, 6]).p == pytest.approx(2 / 32)  # the smallest at n = 5
    same = stats.paired([25.0, 25.0, 500.0], [25.0, 25.0, 500.0])
    assert same.p == 1.0 and same.ties == 3
    with pytest.raises(ValueError, match="one value per seed on each side"):
        stats.paired([1, 2, 3], [1, 2])


def test_paired_is_not_the_unpaired_test():
    """Seeds that differ a lot from each other, and B a little ahead on every one: paired sees it, Mann-Whitney
    on the same numbers cannot."""
    a = np.array([25.0, 60.0, 120.0, 200.0, 310.0, 420.0, 480.0, 30.0, 90.0, 150.0])
    b = a + np.array([4.0, 6.0, 3.0, 8.0, 5.0, 7.0, 2.0, 9.0, 1.0, 10.0])
    assert stats.paired(a, b).p < 0.01 < 0.5 < stats.superiority(b, a)[1]
    assert "ahead of A on 10 of 10 seeds" in stats.paired(a, b).describe()


def test_holm_adjusts_step_down():
    assert stats.holm([0.01, 0.04, 0.03, 0.2]) == pytest.approx([0.04, 0.09, 0.09, 0.2])
    assert stats.holm([0.5]) == [0.5]
    assert stats.holm([0.3, 0.3, 0.3]) == pytest.approx([0.9, 0.9, 0.9])
    assert stats.holm([0.01, 0.9, 0.6]) == pytest.approx([0.03, 1.0, 1.0])  # capped at 1, never decreasing
    for bad in ([], [0.1, 1.5], [float("nan")]):
        with pytest.raises(ValueError):
            stats.holm(bad)


def test_holm_keeps_the_familywise_error_rate():
    """Ten true null hypotheses, uniform p-values: at least one adjusted p below 0.05 in at most 5 % of families."""
    rng = np.random.default_rng(3)
    families = rng.uniform(size=(4000, 10))
    any_rejected = np.mean([min(stats.holm(p)) < 0.05 for p in families])
    assert 0.03 < any_rejected <= 0.05 + 3 * math.sqrt(0.05 * 0.95 / 4000)


@pytest.mark.parametrize("n, expected", [(3, (0, 2, 0.75)), (5, (0, 4, 0.9375)), (10, (1, 8, 1 - 22 / 1024)),
                                         (20, (5, 14, None))])
def test_median_ci_picks_the_order_statistics(n, expected):
    lo, hi, coverage = stats.median_ci(np.arange(n, dtype=float))
    assert (lo, hi) == expected[:2]
    if expected[2] is not None:
        assert coverage == pytest.approx(expected[2])
    assert coverage >= 0.95 or n <= 5


@pytest.mark.parametrize("n", [5, 6, 10, 20, 30])
def test_median_ci_covers_as_it_says_whatever_the_distribution(n):
    """Simulated: on a skewed, a heavy-tailed and a two-humped continuous distribution, the interval holds the true
    median as often as its stated exact coverage (within 3 standard errors of 2000 draws)."""
    rng = np.random.default_rng(n)
    draws = {
        "lognormal": (lambda size: rng.lognormal(0.0, 1.0, size), 1.0),
        "cauchy": (lambda size: rng.standard_cauchy(size), 0.0),
        "learn or not": (lambda size: np.where(rng.uniform(size=size) < 0.5, rng.normal(30, 5, size),
                                                rng.normal(400, 50, size)), None),
    }
    for name, (draw, median) in draws.items():
        if median is None:  # the two humps' median: from a large sample
            median = float(np.median(draw(2_000_000)))
        reps = 2000
        hits, coverage = 0, None
        for _ in range(reps):
            lo, hi, coverage = stats.median_ci(draw(n))
            hits += lo <= median <= hi
        se = math.sqrt(coverage * (1 - coverage) / reps)
        assert abs(hits / reps - coverage) < 3 * se + 0.005, (name, hits / reps, coverage)


def binom_pmf(k: int, n: int, p: float) -> float:
    return math.comb(n, k) * p**k * (1 - p) ** (n - k)


def test_share_ci_is_clopper_pearson():
    lo, hi = stats.share_ci(5, 5)
    assert lo == pytest.approx(0.4782, abs=1e-4) and hi == 1.0
    assert stats.share_ci(0, 5)[0] == 0.0
    lo, hi = stats.share_ci(3, 10)
    assert lo == pytest.approx(0.0667, abs=1e-4) and hi == pytest.approx(0.6525, abs=1e-4)
    for n, share in ((5, 0.5), (8, 0.3), (10, 0.9)):  # exact coverage: the chance of each k times "holds share"
        intervals = [stats.share_ci(k, n) for k in range(n + 1)]
        coverage = sum(binom_pmf(k, n, share) for k, (lo, hi) in enumerate(intervals) if lo <= share <= hi)
        assert coverage >= 0.95, (n, share, coverage)  # never below its nominal coverage
    for bad in ((6, 5), (-1, 5), (1, 0), (True, 5), (1.5, 5)):
        with pytest.raises(ValueError, match="whole numbers"):
            stats.share_ci(*bad)


def test_seeds_needed_grows_as_the_effect_shrinks():
    rng = np.random.default_rng(2)
    noise = rng.normal(0.0, 1.0, size=30)
    strong = stats.seeds_needed(noise + 3.0, simulations=200)
    weak = stats.seeds_needed(noise + 0.5, simulations=200)
    assert strong is not None and weak is not None and strong <= 10 < weak
    assert stats.seeds_needed(noise - noise.mean(), simulations=200, candidates=(5, 10, 20)) is None
    assert stats.paired_power(noise + 3.0, 10, simulations=200) > 0.8 > stats.paired_power(noise + 0.5, 10,
                                                                                             simulations=200)


def test_logrank_orders_censored_times_and_refuses_nothing_to_compare():
    from scipy import stats as scipy_stats

    from helpers.stats import logrank

    fast = [(1.0, True), (2.0, True), (3.0, True), (4.0, True), (5.0, True)]
    slow = [(6.0, True), (7.0, True), (8.0, False), (9.0, False), (9.0, False)]  # three never solved
    p, statistic = logrank(fast, slow)
    want = scipy_stats.logrank(scipy_stats.CensoredData(uncensored=[1, 2, 3, 4, 5]),
                               scipy_stats.CensoredData(uncensored=[6, 7], right=[8, 9, 9]))
    assert p == pytest.approx(want.pvalue) and p < 0.01 and statistic > 0  # the first is solved sooner
    p_back, statistic_back = logrank(slow, fast)
    assert p_back == pytest.approx(p) and statistic_back == pytest.approx(-statistic)
    never = [(10.0, False)] * 5  # never solved within a budget of 10: later than every time of the others
    assert logrank(slow, never)[1] > 0 and logrank(never, slow)[1] < 0
    assert logrank([(1.0, False)], [(2.0, False)]) == (1.0, 0.0)
    assert logrank([(1.0, True)], [(1.0, True)]) == (1.0, 0.0)  # scipy's statistic is undefined (nan) there
    assert logrank([(5.0, True)], [(1.0, False)]) == (1.0, 0.0)


def test_sign_test_p_is_the_exact_binomial_at_one_half():
    from helpers.stats import sign_test_p

    assert sign_test_p(5, 0) == pytest.approx(2 / 2**5) and sign_test_p(0, 5) == pytest.approx(2 / 2**5)
    assert sign_test_p(3, 2) == pytest.approx(1.0) and sign_test_p(0, 0) == 1.0
    assert sign_test_p(9, 1) == pytest.approx(2 * 11 / 2**10)
