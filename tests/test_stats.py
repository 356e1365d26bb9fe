"""helpers.stats: IQM, bootstrap intervals, Mann-Whitney, censored times, effective sample size."""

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


def test_bootstrap_interval_covers_the_truth_and_is_a_point_for_equal_seeds():
    rng = np.random.default_rng(1)
    inside = 0
    for _ in range(200):
        x = rng.normal(10.0, 2.0, size=20)
        lo, hi = stats.bootstrap_ci(x, np.mean, n_resamples=2000, seed=int(rng.integers(1 << 30)))
        inside += lo <= 10.0 <= hi
    assert 0.88 <= inside / 200 <= 0.99  # about 95 % (percentile intervals run a little short)
    assert stats.bootstrap_ci([500.0] * 5) == (500.0, 500.0)
    lo, hi = stats.bootstrap_ci([9, 9, 9, 292, 500])
    assert 9.0 <= lo < hi <= 500.0  # bimodal seeds: a wide interval, inside the data's range
    assert stats.bootstrap_ci([9, 9, 9, 292, 500], seed=3) == stats.bootstrap_ci([9, 9, 9, 292, 500], seed=3)


def test_summarise_reports_median_iqm_interval_and_every_seed():
    s = stats.summarise([500.0, 9.0, 292.0, 9.0, 9.0])
    assert s["n"] == 5 and s["median"] == 9.0 and s["seeds"] == [500.0, 9.0, 292.0, 9.0, 9.0]
    assert s["iqm_lo"] <= s["iqm"] <= s["iqm_hi"]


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


def test_summary_columns_are_summarise_under_a_table_s_names():
    values = [9.0, 9.0, 9.0, 292.0, 500.0]  # a bimodal outcome: three seeds fail, two learn
    cols = stats.summary_columns(values, what="return")
    s = stats.summarise(values)
    assert cols == {"return median": s["median"], "return IQM": s["iqm"], "IQM 95% CI low": s["iqm_lo"],
                    "IQM 95% CI high": s["iqm_hi"], "return per seed": "9 / 9 / 9 / 292 / 500"}
    assert cols["return median"] == 9.0 and cols["return IQM"] == (9.0 + 9.0 + 292.0) / 3
