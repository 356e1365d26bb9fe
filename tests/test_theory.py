"""helpers.theory: confidence intervals, the baseline-variance curve and its closed form, the figures."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import torch  # noqa: E402

from helpers import theory  # noqa: E402

F64 = torch.float64
PROBLEMS = [
    dict(a_star=1.0, c=20.0, mu=0.0, sigma=1.0),  # the notebook's problem
    dict(a_star=0.5, c=3.0, mu=1.2, sigma=0.7),
    dict(a_star=-2.0, c=0.0, mu=0.5, sigma=2.0),
]


def samples(problem: dict, n: int, seed: int) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Rewards and the two scores of ``n`` actions ``a ~ N(mu, sigma^2)``, written out independently."""
    g = torch.Generator().manual_seed(seed)
    z = torch.randn(n, generator=g, dtype=F64)
    a = problem["mu"] + problem["sigma"] * z
    r = problem["c"] - (a - problem["a_star"]) ** 2
    return r, {"mu": z / problem["sigma"], "log_sigma": z**2 - 1}


# ------------------------------------------------------------ intervals
def test_z_value():
    assert theory.z_value(0.95) == pytest.approx(1.959964, abs=1e-6)
    assert theory.z_value(0.6827) == pytest.approx(1.0, abs=1e-3)
    for bad in (0.0, 1.0, -0.5, 95):
        with pytest.raises(ValueError, match="level"):
            theory.z_value(bad)


def test_mean_ci_by_hand():
    x = torch.tensor([1.0, 2.0, 3.0, 6.0])
    mean, half = theory.mean_ci(x)
    sd = math.sqrt(((np.array([1, 2, 3, 6]) - 3) ** 2).sum() / 3)
    assert float(mean) == 3.0
    assert float(half) == pytest.approx(1.959964 * sd / 2, rel=1e-6)
    assert mean.dtype == F64


def test_mean_ci_along_a_dimension():
    x = torch.arange(12.0).reshape(3, 4)
    mean, half = theory.mean_ci(x, dim=1)
    assert mean.tolist() == [1.5, 5.5, 9.5]
    assert half.shape == (3,)


@pytest.mark.parametrize(
    "x, match",
    [
        (torch.tensor(1.0), "sample dimension"),
        (torch.ones(1), "at least 2"),
        (torch.tensor([1.0, float("nan")]), "NaN"),
    ],
)
def test_mean_ci_rejects_bad_input(x, match):
    with pytest.raises(ValueError, match=match):
        theory.mean_ci(x)


def test_running_mean_ci_equals_mean_ci_of_every_prefix():
    x = torch.randn(500, 2, generator=torch.Generator().manual_seed(1), dtype=F64) * 3 + 7
    counts = theory.log_counts(500, num=15, start=2)
    means, halves = theory.running_mean_ci(x, counts)
    assert means.shape == halves.shape == (len(counts), 2)
    for i, m in enumerate(counts):
        mean, half = theory.mean_ci(x[:m])
        torch.testing.assert_close(means[i], mean)
        torch.testing.assert_close(halves[i], half)


def test_running_mean_ci_one_dimensional_and_bad_counts():
    x = torch.arange(10.0)
    means, _ = theory.running_mean_ci(x, [2, 10])
    assert means.tolist() == [0.5, 4.5]
    with pytest.raises(ValueError, match="counts"):
        theory.running_mean_ci(x, [1, 5])
    with pytest.raises(ValueError, match="counts"):
        theory.running_mean_ci(x, [11])
    with pytest.raises(ValueError, match="shape"):
        theory.running_mean_ci(torch.ones(4, 2, 2), [2])


def test_log_counts():
    c = theory.log_counts(10_000, num=30)
    assert c[0] == 10 and c[-1] == 10_000
    assert np.all(np.diff(c) > 0)
    with pytest.raises(ValueError):
        theory.log_counts(5, start=10)


def test_coverage_of_an_honest_interval_is_near_the_level():
    g = torch.Generator().manual_seed(2)
    x = 5.0 + 2.0 * torch.randn(4000, 100, 2, generator=g, dtype=F64)
    cov = theory.coverage(x, [5.0, 5.0])
    # 4000 batches: the binomial standard error of 0.95 is 0.0034
    assert torch.all((cov - 0.95).abs() < 0.015), cov
    # and a value four standard errors (4 * 2 / sqrt(100)) away is hardly ever covered
    assert float(theory.coverage(x[..., 0], 5.8)) < 0.05


def test_coverage_rejects_mismatched_exact():
    with pytest.raises(ValueError, match="exact has shape"):
        theory.coverage(torch.ones(10, 5, 2), [1.0, 2.0, 3.0])


def test_agreement_table_and_z():
    ag = theory.Agreement(["a", "b", "c"], [1.0, 2.0, 3.0], [0.196, 1.96, 0.0], [1.0, 0.0, 3.0])
    np.testing.assert_allclose(ag.z, [0.0, 2.0 * 1.959964 / 1.96, 0.0], rtol=1e-5)
    text = str(ag)
    assert text.count("\n") == 3 and "inside CI" in text
    assert text.splitlines()[2].rstrip().endswith("no")
    with pytest.raises(ValueError, match="must match"):
        theory.Agreement(["a"], [1.0, 2.0], [0.1, 0.1], [1.0, 2.0])
    with pytest.raises(ValueError, match="non-negative"):
        theory.Agreement(["a"], [1.0], [-0.1], [1.0])
    assert theory.Agreement(["a"], [1.0], [0.0], [2.0]).max_abs_z == math.inf


# ----------------------------------------------------- variance against b
def test_baseline_variance_curve_equals_the_sample_variance():
    r, scores = samples(PROBLEMS[1], 2000, seed=3)
    bs = torch.tensor([-3.0, 0.0, 1.0, 7.5], dtype=F64)
    curve = theory.baseline_variance_curve(scores["mu"], r, bs)
    brute = torch.stack([((r - b) * scores["mu"]).var(correction=1) for b in bs])
    torch.testing.assert_close(curve, brute)


def test_baseline_variance_curve_rejects_bad_shapes():
    with pytest.raises(ValueError, match="shape"):
        theory.baseline_variance_curve(torch.ones(5), torch.ones(4), torch.zeros(1))
    with pytest.raises(ValueError, match="shape"):
        theory.baseline_variance_curve(torch.ones(5, 2), torch.ones(5, 2), torch.zeros(1))


@pytest.mark.parametrize("problem", PROBLEMS)
@pytest.mark.parametrize("param", theory.PARAMS)
def test_exact_variance_matches_monte_carlo(problem, param):
    r, scores = samples(problem, 1_000_000, seed=4)
    b_star = theory.quadratic_gaussian_optimal_baseline(**problem, param=param)
    bs = np.array([0.0, b_star, b_star + 3.0, problem["c"]])
    mc = theory.baseline_variance_curve(scores[param], r, bs).numpy()
    exact = theory.quadratic_gaussian_variance(bs, **problem, param=param)
    # the terms have moments up to z^8, so allow a few per cent of Monte Carlo error
    np.testing.assert_allclose(mc, exact, rtol=0.04)


@pytest.mark.parametrize("problem", PROBLEMS)
@pytest.mark.parametrize("param", theory.PARAMS)
def test_optimal_baseline_is_the_minimum_and_matches_samples(problem, param):
    b_star = theory.quadratic_gaussian_optimal_baseline(**problem, param=param)
    grid = b_star + np.linspace(-5, 5, 1001)
    v = theory.quadratic_gaussian_variance(grid, **problem, param=param)
    assert grid[np.argmin(v)] == pytest.approx(b_star, abs=0.011)
    r, scores = samples(problem, 1_000_000, seed=5)
    s2 = scores[param] ** 2
    assert float((s2 * r).sum() / s2.sum()) == pytest.approx(b_star, abs=0.05 * (1 + problem["sigma"] ** 2))


def test_optimal_baseline_lies_below_the_mean_reward():
    p = PROBLEMS[0]
    e_r = p["c"] - (p["mu"] - p["a_star"]) ** 2 - p["sigma"] ** 2
    assert theory.quadratic_gaussian_optimal_baseline(**p, param="mu") == e_r - 2.0
    assert theory.quadratic_gaussian_optimal_baseline(**p, param="log_sigma") == e_r - 4.0
    # the notebook's summary quotes these exact variances
    v = {q: theory.quadratic_gaussian_variance([0.0, e_r, e_r - 2 - 2 * (q == "log_sigma")], **p, param=q)
         for q in theory.PARAMS}
    np.testing.assert_allclose(v["mu"], [270, 18, 14])
    np.testing.assert_allclose(v["log_sigma"], [456, 96, 64])


@pytest.mark.parametrize("kwargs, match", [(dict(sigma=0.0), "sigma"), (dict(sigma=-1.0), "sigma"),
                                           (dict(param="sigma"), "param")])
def test_closed_forms_reject_bad_input(kwargs, match):
    args = dict(a_star=1.0, c=2.0, mu=0.0, sigma=1.0, param="mu") | kwargs
    with pytest.raises(ValueError, match=match):
        theory.quadratic_gaussian_optimal_baseline(**args)
    with pytest.raises(ValueError, match=match):
        theory.quadratic_gaussian_variance(0.0, **args)


# ------------------------------------------------------------------ the estimators the notebook relies on
def test_score_function_estimate_agrees_with_the_exact_gradient_for_any_baseline():
    """Eq. (2) and (4) of the notebook, independently of it: mean of (r - b) s -> (-2 d, -2 sigma^2)."""
    p = PROBLEMS[1]
    r, scores = samples(p, 400_000, seed=6)
    exact = {"mu": -2 * (p["mu"] - p["a_star"]), "log_sigma": -2 * p["sigma"] ** 2}
    for b in (0.0, 1.0, 5.0):
        for q in theory.PARAMS:
            mean, half = theory.mean_ci((r - b) * scores[q])
            assert abs(float(mean) - exact[q]) < 4 / 1.96 * float(half), (b, q)


# ------------------------------------------------------------------ figures
def test_figures_draw():
    counts = theory.log_counts(1000, num=10)
    x = torch.randn(1000, 2, dtype=F64)
    series = {"b = 0": theory.running_mean_ci(x, counts), "b = b*": theory.running_mean_ci(x / 2, counts)}
    fig = theory.plot_convergence(counts, series, [0.0, 0.0])
    assert len(fig.axes) == 2 and len(fig.axes[0].lines) == 3
    plt.close(fig)

    fig = theory.plot_half_widths(counts, series)
    ax = fig.axes[0]
    assert len(fig.axes) == 2 and ax.get_xscale() == ax.get_yscale() == "log" and len(ax.lines) == 3
    widths, halved, slope = (line.get_ydata() for line in ax.lines)
    np.testing.assert_allclose(halved, widths / 2)  # x / 2: half the spread, half the width at every n
    np.testing.assert_allclose(np.diff(np.log(slope)) / np.diff(np.log(counts.astype(float))), -0.5)
    assert slope[-1] == widths[-1]
    plt.close(fig)

    bs = np.linspace(0, 10, 11)
    curves = {q: bs**2 + 1 for q in theory.PARAMS}
    fig = theory.plot_baseline_variance(bs, curves, curves, {"b*": {"mu": 0.0, "log_sigma": 1.0}, "E[r]": {"mu": 2.0}})
    assert len(fig.axes) == 2 and len(fig.axes[0].lines) == 4 and len(fig.axes[1].lines) == 3
    plt.close(fig)

    fig = theory.plot_estimates(["x", "y"], [1.0, 2.0], [0.1, 0.2], {"exact": 1.5})
    fig.canvas.draw()
    ticks = {t.get_text(): t.get_position()[1] for t in fig.axes[0].get_yticklabels()}
    assert ticks["x"] > ticks["y"]  # the first estimate is listed at the top
    plt.close(fig)


def test_figures_reject_bad_input():
    with pytest.raises(ValueError, match="empty"):
        theory.plot_convergence([10, 20], {}, [0.0])
    with pytest.raises(ValueError, match="empty"):
        theory.plot_half_widths([10, 20], {})
    with pytest.raises(ValueError, match="titles"):
        theory.plot_half_widths([10, 20], {"a": (np.zeros((2, 3)), np.ones((2, 3)))})
    with pytest.raises(ValueError, match="titles"):
        theory.plot_convergence([10, 20], {"a": (np.zeros((2, 3)), np.zeros((2, 3)))}, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="same"):
        theory.plot_baseline_variance([0, 1], {"mu": [1, 2]}, {"log_sigma": [1, 2]}, {})
    with pytest.raises(ValueError, match="labels"):
        theory.plot_estimates(["x"], [1.0, 2.0], [0.1, 0.1], {})


def test_false_alarm_rate_of_the_z_checks():
    """A correct estimator trips |z| >= 4 once in about 15,800 runs per component, 7,900 for two, 2,000 for eight."""
    from helpers.theory import false_alarm_rate

    assert round(1 / false_alarm_rate(1)) == 15787
    assert 7800 < 1 / false_alarm_rate(2) < 8000
    assert 1950 < 1 / false_alarm_rate(8) < 2000
    rng = np.random.default_rng(0)
    z = rng.standard_normal((400_000, 2))
    assert abs(np.mean(np.abs(z).max(1) >= 3.0) - false_alarm_rate(2, limit=3.0)) < 3e-4
    with pytest.raises(ValueError, match="at least 1"):
        false_alarm_rate(0)
