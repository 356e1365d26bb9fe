"""Notebook 02's section on design: the same seeds tested paired and unpaired, the smallest p-value n seeds allow,
and the seeds a claim needs, estimated from a pilot.

Everything here reads a per-seed table in the collection's long format (``figures/<table>_seeds.csv``: one row per
arm and run seed, columns ``arm``, ``seed``, then one column per metric), as ``PerSeed``: arm -> {seed: value}.

* ``committed_per_seed``: the committed full run's table, or None when it is not there yet;
* ``evidence``: that table, or else this run's own values, with a note saying which;
* ``design_rows``: each comparison on its shared seeds, paired (the exact sign-flip test on the per-seed differences,
  ``helpers.stats.paired``) and unpaired (Mann-Whitney, ``helpers.stats.superiority``), with the spread over the
  seeds of each arm and of the differences;
* ``smallest_p_rows``: the smallest two-sided p-value each test can give on n seeds, 2 / 2^n paired and
  2 / C(2n, n) unpaired;
* ``power_rows``: from the first seeds alone (a pilot), the power of the paired test on n seeds and the seeds that
  reach 80 % power (``helpers.stats.paired_power``, ``seeds_needed``), at alpha and at alpha / m (Holm's first step
  over the m comparisons).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from IPython.display import Markdown

from helpers import plotting
from helpers.stats import paired, paired_power, superiority

PerSeed = dict[str, dict[int, float]]
"""One metric of a per-seed table: arm -> {run seed: value}."""

SEEDS_TABLE = "02_test_rewards_seeds"
"""The committed per-seed table of section 5's variants (``figures/02_test_rewards_seeds.csv``)."""

METRIC = "test reward"
"""The column the section reads: the course's deterministic test reward of each run."""

PILOT = 10
"""Seeds of the pilot: the first ten shared seeds of a comparison (the seeds the collection once ran per variant)."""

POWER = 0.8
"""The power a claim's seeds should reach (the usual 80 %)."""

ALPHA = 0.05
"""The level of each test."""

CANDIDATES: tuple[int, ...] = (5, 15, 20, 25, 30, 40, 50, 60, 80, 100)
"""The numbers of seeds the power estimate tries: ``helpers.stats.seeds_needed``'s default less 10, since from 6 to
10 seeds ``paired_power`` runs the exact test on each of its draws (about 10 ms a draw: half a minute for the table on
a busy machine); at 5 the paired test cannot reach 0.05 at all, so its power there costs nothing."""

SHOWN: tuple[int, ...] = (5, 15, 20, 30, 50)
"""The numbers of seeds whose power ``power_rows`` shows (each one of ``CANDIDATES``)."""

SMALLEST_P_NS: tuple[int, ...] = (3, 4, 5, 6, 7, 8, 10, 20, 30)
"""The numbers of seeds of ``smallest_p_rows``."""


# ------------------------------------------------------------------------------------------------ the per-seed table
def per_seed_from_rows(rows: Sequence[Mapping[str, str]], metric: str = METRIC, where: str = "the table") -> PerSeed:
    """A long per-seed table's rows (strings, as ``csv.DictReader`` gives them) as arm -> {seed: value}.

    Each row needs ``arm``, ``seed`` (a whole number) and ``metric`` (a finite number); an arm may hold each seed once.
    """
    if not rows:
        raise ValueError(f"{where} has no rows")
    missing = [c for c in ("arm", "seed", metric) if c not in rows[0]]
    if missing:
        raise KeyError(f"{where} has no column {', '.join(map(repr, missing))}; it has {', '.join(rows[0])}")
    out: PerSeed = {}
    for i, row in enumerate(rows):
        try:
            seed_value = float(row["seed"])
            value = float(row[metric])
        except (TypeError, ValueError) as e:
            raise ValueError(f"{where}, row {i}: seed {row['seed']!r} and {metric} {row[metric]!r} must be "
                             "numbers") from e
        if seed_value != int(seed_value) or not math.isfinite(value):
            raise ValueError(f"{where}, row {i}: the seed must be a whole number and {metric} finite, "
                             f"got seed {row['seed']!r}, {metric} {row[metric]!r}")
        seeds = out.setdefault(row["arm"], {})
        if int(seed_value) in seeds:
            raise ValueError(f"{where}: arm {row['arm']!r} holds seed {int(seed_value)} twice")
        seeds[int(seed_value)] = value
    return out


def per_seed_from_values(values: Mapping[str, Sequence[float] | np.ndarray], seeds: Sequence[int]) -> PerSeed:
    """Each arm's values in the order of ``seeds`` (one value per seed) as arm -> {seed: value}."""
    out: PerSeed = {}
    for arm, v in values.items():
        v = np.asarray(v, dtype=np.float64).reshape(-1)
        if v.size != len(seeds):
            raise ValueError(f"arm {arm!r} has {v.size} values for {len(seeds)} seeds: one value per seed, in order")
        out[arm] = {int(s): float(x) for s, x in zip(seeds, v, strict=True)}
    return out


def committed_per_seed(name: str = SEEDS_TABLE, metric: str = METRIC) -> PerSeed | None:
    """The committed full run's per-seed table ``figures/<name>.csv`` (one metric), or None if it is not there."""
    try:
        rows = plotting.read_full_run(name)
    except FileNotFoundError:
        return None
    return per_seed_from_rows(rows, metric, f"figures/{name}.csv")


@dataclass(frozen=True)
class Evidence:
    """The per-seed values a section reads, and where they come from."""

    values: PerSeed
    committed: bool
    """True: the committed full run's table; False: this run's own values."""
    note: Markdown
    """One line saying which, to display above the tables."""


def evidence(fallback: PerSeed, name: str = SEEDS_TABLE, metric: str = METRIC) -> Evidence:
    """The committed per-seed table ``figures/<name>.csv`` if it is there, else ``fallback`` (this run's own values),
    with a note that says which: a fast run's few seeds are a smoke test of the cells, not evidence."""
    committed = committed_per_seed(name, metric)
    if committed is not None:
        n = max(len(s) for s in committed.values())
        return Evidence(committed, True, Markdown(
            f"*The committed full run's seeds* (`figures/{name}.csv`, column `{metric}`, up to {n} seeds per arm)."))
    n = max((len(s) for s in fallback.values()), default=0)
    return Evidence(fallback, False, Markdown(
        f"**`figures/{name}.csv` is not there yet** (`python -m helpers.report` writes it), so the tables below use "
        f"this run's own {n} seeds per arm, from section 5's runs. In the fast mode that is a smoke test of the "
        "cells, not evidence: answer from the committed full run's table once it is there."))


def shared(values: PerSeed, first: str, second: str) -> tuple[list[int], np.ndarray, np.ndarray]:
    """The seeds both arms hold, in increasing order, and each arm's values on them (a paired design's pairs; at
    least 2, the fewest the tests take)."""
    unknown = [a for a in (first, second) if a not in values]
    if unknown:
        raise KeyError(f"no arm {', '.join(map(repr, unknown))} in the table; it has {', '.join(map(repr, values))}")
    seeds = sorted(set(values[first]) & set(values[second]))
    if len(seeds) < 2:
        raise ValueError(f"{first!r} and {second!r} share {len(seeds)} seed(s): a paired comparison needs at least "
                         "2 seeds that both arms ran")
    return seeds, np.array([values[first][s] for s in seeds]), np.array([values[second][s] for s in seeds])


def section5_pairs() -> list[tuple[str, str]]:
    """Section 5's comparisons (``nb02.PAIRS``) by the arms' labels (``nb02.VARIANTS``), first arm first."""
    from helpers.studies import nb02

    return [(nb02.VARIANTS[x], nb02.VARIANTS[y]) for x, y in nb02.PAIRS]


def _sd(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1)) if x.size > 1 else float("nan")


# ------------------------------------------------------------------------------------- one design, two analyses
def design_rows(values: PerSeed, pairs: Sequence[tuple[str, str]]) -> list[dict[str, Any]]:
    """Each comparison (first, second) on the seeds both arms hold, analysed two ways: paired (the exact sign-flip
    test of the mean per-seed difference first - second, ``paired``) and unpaired (Mann-Whitney, as if the two arms'
    seeds were disjoint samples, ``superiority``); beside them, the standard deviation over the seeds of each arm
    and of the per-seed differences."""
    rows = []
    for first, second in pairs:
        seeds, x, y = shared(values, first, second)
        pair = paired(y, x)  # x - y, seed by seed
        _, p_unpaired = superiority(x, y)
        rows.append({"comparison": f"{first} vs {second}", "seeds": len(seeds),
                     "first ahead (seeds)": pair.ahead, "sd of first": _sd(x), "sd of second": _sd(y),
                     "sd of the differences": _sd(x - y), "paired p (sign-flip)": pair.p,
                     "unpaired p (Mann-Whitney)": p_unpaired})
    return rows


# ------------------------------------------------------------------------------------------ the smallest p-value
def smallest_paired_p(n: int) -> float:
    """The smallest two-sided p-value of the exact sign-flip test on n pairs: 2 / 2^n (every difference one sign)."""
    if n < 1:
        raise ValueError(f"n must be at least 1 seed, got {n}")
    return min(1.0, 2.0 / 2.0**n)


def smallest_unpaired_p(n_first: int, n_second: int) -> float:
    """The smallest two-sided p-value of the exact Mann-Whitney test on disjoint samples of n_first and n_second
    seeds: 2 / C(n_first + n_second, n_first) (every seed of one arm above every seed of the other)."""
    if n_first < 1 or n_second < 1:
        raise ValueError(f"both arms need at least 1 seed, got {n_first} and {n_second}")
    return min(1.0, 2.0 / math.comb(n_first + n_second, n_first))


def smallest_p_rows(ns: Sequence[int] = SMALLEST_P_NS) -> list[dict[str, Any]]:
    """For n seeds per arm: the smallest p-value the paired test can give on them, and the smallest the unpaired
    test can give on the same runs taken as two disjoint samples of n."""
    return [{"seeds per arm": n, "smallest paired p": smallest_paired_p(n),
             "smallest unpaired p": smallest_unpaired_p(n, n)} for n in ns]


# ------------------------------------------------------------------------------------------ seeds from a pilot
def pilot_differences(values: PerSeed, first: str, second: str, pilot: int = PILOT) -> tuple[list[int], np.ndarray]:
    """The pilot's seeds (the first ``pilot`` seeds both arms hold, or all of them if fewer) and its per-seed
    differences first - second."""
    if pilot < 1:
        raise ValueError(f"a pilot needs at least 1 seed, got {pilot}")
    seeds, x, y = shared(values, first, second)
    return seeds[:pilot], (x - y)[:pilot]


def power_curve(differences: Sequence[float] | np.ndarray, ns: Sequence[int] = CANDIDATES, alpha: float = ALPHA,
                simulations: int = 400) -> dict[int, float]:
    """``paired_power`` at each n of ``ns``: the chance of p < ``alpha`` on n seeds if seeds differed as these did.

    Where n seeds cannot reach ``alpha`` at all (``smallest_paired_p(n) >= alpha``) the power is 0 without a
    simulation: the sign-flip p is never below 2 / 2^n.
    """
    return {int(n): 0.0 if smallest_paired_p(int(n)) >= alpha else paired_power(differences, int(n), alpha, simulations)
            for n in ns}


def needed(curve: Mapping[int, float], power: float = POWER) -> int | None:
    """The fewest seeds of a power curve whose power reaches ``power`` (``seeds_needed`` on the curve's seeds)."""
    return next((n for n in sorted(curve) if curve[n] >= power), None)


def needed_stricter(differences: Sequence[float] | np.ndarray, curve: Mapping[int, float], alpha: float,
                    power: float = POWER, simulations: int = 400) -> int | None:
    """``seeds_needed`` at a level ``alpha`` below the one ``curve`` was computed at, trying only the n where the
    curve reaches ``power``: ``paired_power`` draws the same samples at every level, so its power at the lower level
    is never higher (p < alpha implies p below the higher level)."""
    for n in sorted(curve):
        reachable = curve[n] >= power and smallest_paired_p(n) < alpha
        if reachable and paired_power(differences, n, alpha, simulations) >= power:
            return n
    return None


def _seeds(n: int | None, ns: Sequence[int]) -> str:
    return str(n) if n is not None else f"more than {max(ns)}"


def power_rows(values: PerSeed, pairs: Sequence[tuple[str, str]], pilot: int = PILOT, alpha: float = ALPHA,
               power: float = POWER, ns: Sequence[int] = CANDIDATES, shown: Sequence[int] = SHOWN,
               simulations: int = 400) -> list[dict[str, Any]]:
    """For each comparison, from its pilot alone (``pilot_differences``): the median difference, the paired test's
    power on each n of ``shown``, the seeds that reach ``power`` at ``alpha`` and at ``alpha / m`` (m = the number of
    comparisons: Holm's first step), and the seeds the table holds for it."""
    if not set(shown) <= set(ns):
        raise ValueError(f"every shown n must be one of the candidates {list(ns)}, got {list(shown)}")
    m = len(pairs)
    rows = []
    for first, second in pairs:
        pilot_seeds, d = pilot_differences(values, first, second, pilot)
        curve = power_curve(d, ns, alpha, simulations)
        row: dict[str, Any] = {"comparison": f"{first} vs {second}", "pilot seeds": _span(pilot_seeds),
                               "pilot median difference": float(np.median(d))}
        row.update({f"power, {n} seeds": curve[n] for n in shown})
        row[f"seeds for {power:.0%} power"] = _seeds(needed(curve, power), ns)
        row[f"... at {alpha:g} / {m}"] = _seeds(needed_stricter(d, curve, alpha / m, power, simulations), ns)
        row["seeds in the table"] = len(shared(values, first, second)[0])
        rows.append(row)
    return rows


def _span(seeds: Sequence[int]) -> str:
    """Seeds as a short text: "0-9" for a run of consecutive seeds, else the list."""
    s = list(seeds)
    if len(s) > 2 and s == list(range(s[0], s[-1] + 1)):
        return f"{s[0]}-{s[-1]}"
    return ", ".join(map(str, s))
