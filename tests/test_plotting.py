"""The bands drawn over seeds: a median band stays where the seeds are."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from helpers.plotting import band, markdown_table, table  # noqa: E402


def drawn_band(ax) -> tuple[np.ndarray, np.ndarray]:
    """The lower and upper edge of the (one) band filled on ``ax``."""
    (poly,) = ax.collections
    v = poly.get_paths()[0].vertices
    return v[:, 1].min(), v[:, 1].max()


def test_the_median_band_of_bimodal_seeds_stays_within_their_values():
    # 3 seeds that collapse to 0 entropy and 2 that stay near 0.69: mean - std goes below zero, the IQR does not
    ys = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.69, 0.69], [0.68, 0.69]])
    fig, (a, b) = plt.subplots(1, 2)
    band(a, np.arange(2), ys, "bimodal", centre="mean")
    band(b, np.arange(2), ys, "bimodal", centre="median")
    assert drawn_band(a)[0] < 0, "the mean - std band of these seeds should cross zero (what the median band avoids)"
    low, high = drawn_band(b)
    assert 0.0 <= low and high <= 0.69
    assert b.get_lines()[-1].get_label() == "bimodal (n=5, median, IQR)"
    np.testing.assert_array_equal(b.get_lines()[-1].get_ydata(), [0.0, 0.0])
    plt.close(fig)


def test_an_unknown_centre_is_refused():
    fig, ax = plt.subplots()
    with pytest.raises(ValueError, match="centre must be 'mean' or 'median'"):
        band(ax, np.arange(2), np.ones((2, 2)), "x", centre="mode")
    plt.close(fig)


def test_one_markdown_table_writer():
    """Columns in the first row's order (or as asked), floats in the format asked unless it changes them, a missing
    key left blank; no rows: an error for the writer, "(no rows)" for the notebook's display."""
    rows = [{"variant": "b = 20", "test": 179.25, "n": 10}, {"variant": "normalised", "test": 105.0}]
    assert markdown_table(rows).splitlines() == [
        "| variant | test | n |", "|---|---|---|", "| b = 20 | 179.2 | 10 |", "| normalised | 105 |  |"]
    small = markdown_table([{"p": 4e-05, "q": 0.25}], floatfmt=".2f").splitlines()[2]
    assert small == "| 4e-05 | 0.25 |"  # a value the format would turn into 0.00 keeps 3 significant digits
    assert markdown_table(rows, floatfmt=".2f", columns=("test", "variant")).splitlines()[2] == "| 179.25 | b = 20 |"
    with pytest.raises(ValueError, match="at least one row"):
        markdown_table([])
    assert table([]).data == "(no rows)" and table(rows).data == markdown_table(rows)



def test_fast_vs_full_says_when_a_fast_run_orders_or_ties_arms_otherwise():
    """Against the committed table 05_truncation (bootstrap's mean above truncation-as-a-fall's)."""
    import numpy as np

    from helpers.plotting import fast_vs_full, read_full_run

    full = {r["method"]: float(r["test_mean"]) for r in read_full_run("05_truncation")}
    hi, lo = sorted(full, key=full.get, reverse=True)[:2]
    assert full[hi] > full[lo]

    def note(a: float, b: float) -> str:
        return fast_vs_full({hi: np.float64(a), lo: np.float64(b)}, "05_truncation", "method", "test_mean").data

    assert "as the committed full run does" in note(50, 40)
    assert note(40, 50).startswith("**Careful") and f"Here: {lo} > {hi}" in note(40, 50)
    tied = note(42, 42)
    assert "ties are not the committed full run's" in tied and f"{hi} = {lo}" in tied and "Careful" not in tied
    for text in (note(50, 40), note(40, 50), tied):  # the full run's order is the student's to read, never stated
        assert f"{hi} > {lo}" not in text and "figures/05_truncation.csv" in text
    with pytest.raises(KeyError, match="no row with method"):
        fast_vs_full({"no such arm": 1.0}, "05_truncation", "method", "test_mean")


def test_full_run_tables_keep_each_value_readable():
    from helpers.plotting import _shown

    assert [_shown(t, ".1f") for t in ("0.0003", "0.99", "232.238", "5.0", "n/a", "500")] == [
        "0.0003", "0.99", "232.2", "5", "n/a", "500"]
