"""One plotting style for the notebooks and the report figures.

Readable in print and in grayscale: every series has a line style and a
marker as well as a colour; axes carry units. Curves over seeds are drawn as
the mean with a band (mean +- one standard deviation across seeds) and the
single seeds as thin lines.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.typing import RcKeyType

COLORS = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442"]
"""Okabe-Ito colours (colour-blind safe)."""
LINESTYLES = ["-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)), (0, (1, 1)), (0, (8, 2))]
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*"]
RETURN_YLIM = (0, 520)
"""The y range of an axis of episode returns: 0 to just above CartPole's 500-step time limit."""

STYLE: dict[RcKeyType, Any] = {
    "figure.dpi": 100,
    "savefig.dpi": 150,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.frameon": False,
    "font.size": 10,
}
"""The collection's matplotlib settings: ``use_style()`` applies them (importing this module changes nothing)."""


def use_style() -> None:
    """Apply ``STYLE`` to matplotlib's settings: a notebook's set-up cell calls it once.

    ``helpers.report`` applies it inside ``plt.rc_context(STYLE)`` instead, leaving the caller's settings alone.
    """
    plt.rcParams.update(STYLE)


def style(i: int) -> dict:
    """Colour, line style and marker of the i-th series."""
    return {
        "color": COLORS[i % len(COLORS)],
        "linestyle": LINESTYLES[i % len(LINESTYLES)],
        "marker": MARKERS[i % len(MARKERS)],
    }


def running_mean(x: Sequence[float], window: int = 100) -> np.ndarray:
    """Mean of the last ``window`` values at each index (fewer at the start), as the course plots."""
    values = np.asarray(x, dtype=np.float64)
    c = np.cumsum(np.insert(values, 0, 0.0))
    idx = np.arange(1, len(values) + 1)
    lo = np.maximum(idx - window, 0)
    return (c[idx] - c[lo]) / (idx - lo)


def band(
    ax: Axes,
    x: np.ndarray,
    ys: np.ndarray,
    label: str,
    i: int = 0,
    seeds: bool = True,
    n_markers: int = 8,
    centre: str = "mean",
) -> None:
    """Each seed of ``ys (n_seeds, len(x))`` thinly, and over the seeds either the mean with a +- 1 std band
    (``centre="mean"``) or the median with the interquartile band (``"median"``: for outcomes that split into
    seeds that learn and seeds that do not, a band that stays within the seeds' values, never below a physical
    limit such as zero entropy)."""
    ys = np.asarray(ys, dtype=np.float64)
    s = style(i)
    if centre == "median":
        mid, (low, high) = np.median(ys, 0), np.percentile(ys, [25, 75], axis=0)
        label = f"{label} (n={len(ys)}, median, IQR)"
    elif centre == "mean":
        mid, std = ys.mean(0), ys.std(0)
        low, high = mid - std, mid + std
        label = f"{label} (n={len(ys)})"
    else:
        raise ValueError(f"centre must be 'mean' or 'median', got {centre!r}")
    if seeds and len(ys) > 1:
        for y in ys:
            ax.plot(x, y, color=s["color"], lw=0.5, alpha=0.35)
    every = max(len(x) // n_markers, 1)
    ax.plot(x, mid, color=s["color"], ls=s["linestyle"], marker=s["marker"], markevery=every, ms=4, lw=1.8,
            label=label)
    ax.fill_between(x, low, high, color=s["color"], alpha=0.18, lw=0)


def learning_curves(
    ax: Axes,
    curves: Mapping[str, Sequence[Sequence[float]]],
    window: int = 100,
    ylabel: str = "return (100-episode running mean)",
    centre: str = "mean",
) -> Axes:
    """Per-episode returns of several seeds per label, smoothed as in the course (``centre``: see ``band``)."""
    for i, (label, runs) in enumerate(curves.items()):
        n = min(len(r) for r in runs)
        ys = np.array([running_mean(r[:n], window) for r in runs])
        band(ax, np.arange(1, n + 1), ys, label, i, centre=centre)
    ax.set(xlabel="training episode", ylabel=ylabel)
    ax.legend(fontsize=8)
    return ax


def on_grid(
    xs: Sequence[Sequence[float] | np.ndarray], ys: Sequence[Sequence[float] | np.ndarray], n: int = 200
) -> tuple[np.ndarray, np.ndarray]:
    """Resample curves with different x (steps, seconds) onto one grid up to the shortest run's end."""
    end = min(float(x[-1]) for x in xs)
    grid = np.linspace(0.0, end, n)
    return grid, np.array([np.interp(grid, x, y) for x, y in zip(xs, ys, strict=True)])


def save(fig: Figure, name: str, out: str | Path = "figures") -> list[Path]:
    """Save ``fig`` as ``name.png`` (README) and ``name.svg`` (report) under ``out``.

    The same figure gives the same bytes: the SVG carries no date, and its element ids
    are salted with ``name`` rather than with a random number.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    png, svg = out / f"{name}.png", out / f"{name}.svg"
    fig.savefig(png, bbox_inches="tight")
    with plt.rc_context({"svg.hashsalt": name}):
        fig.savefig(svg, bbox_inches="tight", metadata={"Date": None})
    return [png, svg]


def markdown_table(rows: Sequence[Mapping[str, object]], floatfmt: str = ".1f",
                   columns: Sequence[str] | None = None) -> str:
    """A markdown table of ``rows`` (dicts; ``columns`` picks and orders the keys, default every key of any row, in
    the order they first appear: a summary row may add its own), floats formatted with ``floatfmt`` unless that
    would change them (``_shown``: whole numbers whole, 4e-05 not 0.00): the one writer
    of the notebooks' tables (``table``), the report's results.md and the SB3 settings table."""
    if not rows:
        raise ValueError("a markdown table needs at least one row")
    cols = tuple(dict.fromkeys(k for r in rows for k in r)) if columns is None else tuple(columns)

    def cell(v: object) -> str:  # a float as a reader should see it (``_shown``: 4e-05, not 0.00)
        return _shown(repr(v), floatfmt) if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(cell(r.get(c, "")) for c in cols) + " |" for r in rows]
    return "\n".join(lines)


def table(rows: Sequence[Mapping[str, object]], floatfmt: str = ".1f") -> Markdown:
    """``markdown_table(rows, floatfmt)`` for display in a notebook ("(no rows)" for none)."""
    return Markdown(markdown_table(rows, floatfmt) if rows else "(no rows)")


def show_full_run(name: str) -> object:
    """The committed full-mode figure ``figures/<name>.png``, to set beside a fast-mode run.

    Returns an image to display (or a note if the figure has not been generated
    yet: ``python -m helpers.report`` writes it).
    """
    from IPython.display import Image

    from helpers.config import REPO_ROOT, is_fast

    path = REPO_ROOT / "figures" / f"{name}.png"
    if not path.exists():
        return Markdown(f"*(figures/{name}.png is not there yet: `python -m helpers.report` makes it)*")
    if not is_fast():
        return Markdown(f"*(this was the full run; figures/{name}.png holds the committed copy)*")
    from IPython.display import display

    display(Markdown(
        f"**Above: this fast run, a smoke test with a small budget. Below: the committed full run** "
        f"(`figures/{name}.png`, made by `python -m helpers.report`)."
    ))
    return Image(filename=str(path))


def read_full_run(name: str) -> list[dict[str, str]]:
    """The rows of the committed full run's table ``figures/<name>.csv`` (strings, as written)."""
    import csv

    from helpers.config import REPO_ROOT

    path = REPO_ROOT / "figures" / f"{name}.csv"
    if not path.exists():
        raise FileNotFoundError(f"figures/{name}.csv is not there: `python -m helpers.report` writes it")
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _shown(text: str, floatfmt: str) -> str:
    """A CSV cell as a reader should see it: whole numbers whole, the others with ``floatfmt`` unless that changes
    them by more than half a percent (a learning rate of 0.0003 must not read 0.0): then to 3 significant digits."""
    try:
        v = float(text)
    except ValueError:
        return text
    if not math.isfinite(v):
        return text
    if v == round(v) and abs(v) < 1e15:
        return str(int(v))
    shown = format(v, floatfmt)
    if abs(float(shown) - v) > 5e-3 * abs(v):  # the format would change the value (0.99 as 1.0, 3e-4 as 0.0)
        shown = f"{v:.3g}"
    return shown


def show_full_run_table(name: str, columns: Sequence[str] | Mapping[str, str] | None = None,
                        floatfmt: str = ".1f") -> Markdown:
    """The committed full run's table ``figures/<name>.csv``, labelled as such, as a readable table.

    ``columns`` picks the columns to show, in order (a mapping renames them: CSV name -> shown name); default all.
    Shown in both modes: the written questions quote it, and a fast run cannot stand in for it.
    """
    rows = read_full_run(name)
    names = dict(columns) if isinstance(columns, Mapping) else {c: c for c in (columns or rows[0])}
    missing = [c for c in names if c not in rows[0]]
    if missing:
        raise KeyError(f"figures/{name}.csv has no column {', '.join(map(repr, missing))}; it has {', '.join(rows[0])}")
    shown = [{names[c]: _shown(r[c], floatfmt) for c in names} for r in rows]
    caption = f"**The committed full run** (`figures/{name}.csv`, made by `python -m helpers.report`):\n\n"
    return Markdown(caption + markdown_table(shown, floatfmt))


def order(values: Mapping[str, float]) -> list[str]:
    """The labels of ``values`` from the highest value to the lowest (ties keep their order)."""
    return sorted(values, key=lambda k: -values[k])


def fast_vs_full(fast: Mapping[str, float], name: str, key: str, value: str, what: str = "arms") -> Markdown:
    """A note beside a fast run's result: does it order ``fast``'s arms as the committed full run does?

    ``fast`` maps each arm's label to this run's value; the full run's value of the same label is column ``value``
    of the row whose column ``key`` holds it, in ``figures/<name>.csv``. Computed, never written by hand: when the
    orders differ, the note says so and gives both, so that a reader does not take a smoke test for the result.
    """
    rows = {r[key]: r for r in read_full_run(name)}
    unknown = [k for k in fast if k not in rows]
    if unknown:
        raise KeyError(f"figures/{name}.csv has no row with {key} = {', '.join(map(repr, unknown))}")
    return order_note(fast, {k: float(rows[k][value]) for k in fast}, name, value, what)


def order_note(fast: Mapping[str, float], full: Mapping[str, float], name: str, value: str,
               what: str = "arms") -> Markdown:
    """``fast_vs_full``'s note from the two sets of values themselves (``full``: the committed ``figures/<name>.csv``'s
    column ``value`` for the same labels), for a table whose rows a single column does not key."""
    fast = {k: float(v) for k, v in fast.items()}  # numpy scalars, ints: compared as numbers
    full = {k: float(full[k]) for k in fast}
    here = ranking(fast)
    pairs = [(a, b) for i, a in enumerate(fast) for b in list(fast)[i + 1:]]
    table = f"`figures/{name}.csv`, column {value}"
    if any(_sign(fast[a] - fast[b]) * _sign(full[a] - full[b]) < 0 for a, b in pairs):
        text = (f"**Careful: this fast run orders the {what} differently from the committed full run** ({table}). "
                f"Here: {here}. A fast run is a smoke test with a small budget; answer from the full run's table.")
    elif any((fast[a] == fast[b]) != (full[a] == full[b]) for a, b in pairs):
        text = (f"*This run's ties are not the committed full run's ({table}): here {here} (= is a tie). A fast run is "
                "a smoke test; answer from the full run's table.*")
    else:
        text = (f"*This run orders the {what} as the committed full run does ({table}); an order is not yet a "
                "result: the full run's seeds and its tests are the evidence.*")
    return Markdown(text)


def _sign(x: float) -> int:
    return int(x > 0) - int(x < 0)


def ranking(values: Mapping[str, float]) -> str:
    """The labels from the highest value to the lowest, ties joined by "=": "A > B = C"."""
    labels = order(values)
    out = labels[0]
    for prev, label in zip(labels, labels[1:], strict=False):
        out += (" = " if values[label] == values[prev] else " > ") + label
    return out
