"""The comparative claims of the notebooks' prose, as statements a run's per-seed tables can check.

A claim ("the learned baseline beats the constant one on test reward") names two arms of one per-seed table
(``figures/<table>.csv``, long format: columns ``arm``, ``seed``, then one column per metric), a metric, the
design of the comparison and its direction. Each notebook's claims are one family of tests:

* ``paired`` (the arms ran on the same seeds, so they share initial weights, noise and test starts): the exact
  sign-flip test on the per-seed differences first - second over the seeds both arms have
  (``helpers.stats.sign_flip_p``);
* ``unpaired`` (disjoint seeds): the two-sided Mann-Whitney test (``helpers.stats.superiority``);
* ``censored`` (a time to an event that some seeds never reach, e.g. env steps to solve, with a 0/1 column saying
  whether the event happened): the logrank test (``helpers.stats.logrank``), the seeds without the event
  right-censored at their value.

The p-values of a notebook's family are adjusted by Holm's method (``helpers.stats.holm``), and each claim gets a
verdict: a ranking claim **holds** (the adjusted p is below alpha and the arms are ordered as stated), is
**reversed** (below alpha, the other way) or is **not settled** (neither); a claim that the seeds do *not* settle a
comparison (``unsettled=True``) is **as stated** while the test is not significant and **now settled** once it is.
``python -m helpers.report`` prints every claim's verdict on the tables it wrote; ``--claims`` on the committed ones.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from helpers.stats import holm, logrank, sign_flip_p, superiority

Design = Literal["paired", "unpaired", "censored"]
Direction = Literal["greater", "less"]
Rows = Sequence[Mapping[str, Any]]

DESIGNS: tuple[str, ...] = ("paired", "unpaired", "censored")
DIRECTIONS: tuple[str, ...] = ("greater", "less")
TESTS = {"paired": "sign-flip", "unpaired": "Mann-Whitney", "censored": "logrank"}

HOLDS, REVERSED, NOT_SETTLED = "holds", "reversed", "not settled"
AS_STATED, NOW_SETTLED = "as stated", "now settled"
ERROR = "cannot be evaluated"


class ClaimError(ValueError):
    """A claim that its tables cannot check: a missing table, arm, metric or seed, or too few seeds."""


@dataclass(frozen=True)
class Claim:
    """One comparative statement of a notebook's prose: arm ``first`` against arm ``second`` on ``metric``.

    ``direction`` is "greater" (first scores more than second) or "less" (first scores less: fewer steps to
    solve). ``censor`` (design "censored" only) is the 0/1 column saying whether the event happened: 1 where the
    metric is the time of the event, 0 where it is only a lower bound (the budget ran out). With
    ``unsettled=True`` the prose says the seeds do NOT settle the comparison; the direction then only names which
    way "now settled" would go.
    """

    id: str
    notebook: str
    statement: str
    table: str
    metric: str
    first: str
    second: str
    design: Design = "paired"
    direction: Direction = "greater"
    censor: str | None = None
    unsettled: bool = False
    alpha: float = 0.05

    def __post_init__(self) -> None:
        where = self.where
        if not self.id or not self.statement.strip():
            raise ClaimError(f"{where}: a claim needs an id and a statement in plain words")
        if not (len(self.notebook) == 2 and self.notebook.isdigit()):
            raise ClaimError(f"{where}: notebook must be two digits like '02', got {self.notebook!r}")
        if self.design not in DESIGNS:
            raise ClaimError(f"{where}: design must be one of {DESIGNS}, got {self.design!r}")
        if self.direction not in DIRECTIONS:
            raise ClaimError(f"{where}: direction must be one of {DIRECTIONS}, got {self.direction!r}")
        if (self.design == "censored") != (self.censor is not None):
            raise ClaimError(f"{where}: a censor column is needed by the design 'censored' and only by it "
                             f"(design {self.design!r}, censor {self.censor!r})")
        if self.first == self.second:
            raise ClaimError(f"{where}: first and second are the same arm {self.first!r}")
        if not 0 < self.alpha < 1:
            raise ClaimError(f"{where}: alpha must lie in (0, 1), got {self.alpha}")

    @property
    def where(self) -> str:
        return f"claim {self.notebook}/{self.id}"


@dataclass(frozen=True)
class Comparison:
    """The test of one claim on its table, before the family's adjustment."""

    n_first: int
    """Seeds of the first arm used (paired: the shared seeds)."""
    n_second: int
    """Seeds of the second arm used (paired: the shared seeds)."""
    p: float
    """Two-sided p-value of the design's test."""
    observed: Direction | None
    """Which way the data order first against second (None: no difference at all)."""
    ahead: tuple[int, ...] | None
    """Paired: the seeds where the first arm is ahead in the claim's direction; otherwise None."""
    share_ahead: float | None = None
    """Unpaired: P(a seed of the first arm is ahead of a seed of the second) in the claim's direction."""

    @property
    def n(self) -> str:
        return f"{self.n_first} paired" if self.ahead is not None else f"{self.n_first} + {self.n_second}"


@dataclass(frozen=True)
class Verdict:
    claim: Claim
    test: Comparison | None
    """None when the claim cannot be evaluated (``error`` says why)."""
    p_adjusted: float
    """Holm-adjusted over the notebook's family (1 when the claim cannot be evaluated)."""
    verdict: str
    error: str | None = None

    def line(self) -> str:
        """One line: notebook, id, verdict, adjusted p, n (and the seeds where the first arm is ahead)."""
        c, t = self.claim, self.test
        if t is None:
            return f"{c.notebook}  {c.id}: {self.verdict}: {self.error}"
        ahead = f", first ahead on {len(t.ahead)}/{t.n_first}" if t.ahead is not None else (
            f", P(first ahead) = {t.share_ahead:.2f}" if t.share_ahead is not None else "")
        return (f"{c.notebook}  {c.id}: {self.verdict} (p adjusted = {self.p_adjusted:.3g}, raw {t.p:.3g}, "
                f"{TESTS[c.design]}, n = {t.n}{ahead})")


def _number(claim: Claim, row: Mapping[str, Any], column: str) -> float:
    raw = row.get(column)
    try:
        value = float(raw)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value):
        raise ClaimError(f"{claim.where}: table {claim.table}, arm {row.get('arm')!r}, seed {row.get('seed')}: "
                         f"{column!r} is {raw!r}, not a number")
    return value


def arm_values(claim: Claim, rows: Rows, arm: str, column: str) -> dict[int, float]:
    """``column`` of ``arm`` in ``rows`` of the claim's table, seed by seed."""
    if rows and column not in rows[0]:
        raise ClaimError(f"{claim.where}: table {claim.table} has no column {column!r}; it has {sorted(rows[0])}")
    values: dict[int, float] = {}
    for row in rows:
        if str(row.get("arm")) != arm:
            continue
        seed = int(float(row["seed"]))
        if seed in values:
            raise ClaimError(f"{claim.where}: table {claim.table} has seed {seed} of arm {arm!r} twice")
        values[seed] = _number(claim, row, column)
    if not values:
        arms = sorted({str(r.get("arm")) for r in rows})
        raise ClaimError(f"{claim.where}: table {claim.table} has no arm {arm!r}; it has {arms}")
    return values


def _sign(x: float, direction: Direction) -> float:
    return x if direction == "greater" else -x


def _observed(effect: float) -> Direction | None:
    return "greater" if effect > 0 else "less" if effect < 0 else None


def compare(claim: Claim, rows: Rows) -> Comparison:
    """The claim's two-sided test on ``rows`` (its table's rows), and which way the data order the arms."""
    if not rows or "arm" not in rows[0] or "seed" not in rows[0]:
        raise ClaimError(f"{claim.where}: table {claim.table} needs the columns 'arm' and 'seed' and at least a row")
    first, second = (arm_values(claim, rows, arm, claim.metric) for arm in (claim.first, claim.second))
    shared = sorted(set(first) & set(second))
    if claim.design == "paired":
        if len(shared) < 2:
            raise ClaimError(f"{claim.where}: arms {claim.first!r} and {claim.second!r} share {len(shared)} seed(s) "
                             f"of {claim.table} ({shared}); a paired test needs at least 2")
        d = np.array([first[s] - second[s] for s in shared])
        ahead = tuple(s for s, x in zip(shared, d, strict=True) if _sign(float(x), claim.direction) > 0)
        return Comparison(len(shared), len(shared), sign_flip_p(d), _observed(float(np.mean(d))), ahead)
    if len(first) < 2 or len(second) < 2:
        raise ClaimError(f"{claim.where}: arms {claim.first!r} and {claim.second!r} have {len(first)} and "
                         f"{len(second)} seeds in {claim.table}; the {claim.design} test needs at least 2 each")
    if claim.design == "unpaired":
        if shared:
            raise ClaimError(f"{claim.where}: arms {claim.first!r} and {claim.second!r} share seeds {shared} of "
                             f"{claim.table}: their comparison is paired (design='paired'), not unpaired")
        share, p = superiority(list(first.values()), list(second.values()))
        observed = _observed(share - 0.5)
        return Comparison(len(first), len(second), p, observed, None,
                    share if claim.direction == "greater" else 1 - share)
    assert claim.censor is not None
    samples = []
    for arm, times in ((claim.first, first), (claim.second, second)):
        event = arm_values(claim, rows, arm, claim.censor)
        if set(event.values()) - {0.0, 1.0}:
            raise ClaimError(f"{claim.where}: censor column {claim.censor!r} of arm {arm!r} must be 0 or 1, got "
                             f"{sorted(set(event.values()))}")
        samples.append([(t, event[s] == 1) for s, t in times.items()])
    p, statistic = logrank(samples[0], samples[1])
    # A positive statistic: more events in the first arm than expected, so its times are shorter ("less").
    return Comparison(len(first), len(second), p, _observed(-statistic), None)


def verdict_of(claim: Claim, observed: Direction | None, p_adjusted: float) -> str:
    significant = p_adjusted < claim.alpha and observed is not None
    if claim.unsettled:
        return f"{NOW_SETTLED} ({claim.first} {observed})" if significant else AS_STATED
    if not significant:
        return NOT_SETTLED
    return HOLDS if observed == claim.direction else REVERSED


def evaluate(claims: Sequence[Claim], tables: Mapping[str, Rows], strict: bool = True) -> list[Verdict]:
    """Every claim's verdict, Holm over each notebook's family (the notebook's claims, in the given order).

    ``tables`` maps a table name to its rows. A claim its tables cannot check raises ``ClaimError`` (``strict``),
    or (not ``strict``) gets the verdict "cannot be evaluated" and counts in its family's Holm with p = 1.
    """
    ids = [(c.notebook, c.id) for c in claims]
    twice = sorted({i for i in ids if ids.count(i) > 1})
    if twice:
        raise ClaimError(f"claims listed twice (notebook, id): {twice}")
    tested: list[Comparison | str] = []
    for c in claims:
        try:
            if c.table not in tables:
                raise ClaimError(f"{c.where}: no table {c.table!r} ({c.table}.csv)")
            tested.append(compare(c, tables[c.table]))
        except ClaimError as e:
            if strict:
                raise
            tested.append(str(e))
    adjusted: list[float] = [1.0] * len(claims)
    for notebook in sorted({c.notebook for c in claims}):
        family = [i for i, c in enumerate(claims) if c.notebook == notebook]
        ps = [t.p if isinstance(t, Comparison) else 1.0 for t in (tested[i] for i in family)]
        for i, p in zip(family, holm(ps), strict=True):
            adjusted[i] = p
    out = []
    for c, t, p in zip(claims, tested, adjusted, strict=True):
        if isinstance(t, Comparison):
            out.append(Verdict(c, t, p, verdict_of(c, t.observed, p)))
        else:
            out.append(Verdict(c, None, p, ERROR, t))
    return out


def read_tables(names: Sequence[str], folder: Path) -> dict[str, list[dict[str, str]]]:
    """The rows of ``folder/<name>.csv`` for each name whose file exists (a missing one is the claims' error)."""
    tables = {}
    for name in sorted(set(names)):
        path = folder / f"{name}.csv"
        if path.exists():
            with path.open(newline="") as f:
                tables[name] = list(csv.DictReader(f))
    return tables


def check(claims: Sequence[Claim], folder: Path) -> list[Verdict]:
    """Every claim's verdict on the per-seed tables of ``folder`` (not strict: a bad claim is listed, not raised)."""
    return evaluate(claims, read_tables([c.table for c in claims], folder), strict=False)


def markdown(verdicts: Sequence[Verdict], header: str = "") -> str:
    """The claims list as markdown: a table of notebook, claim, statement, verdict, adjusted and raw p, n."""
    lines = ["# Claims", "", header, ""] if header else ["# Claims", ""]
    if not verdicts:
        return "\n".join([*lines, "(no claims registered)", ""])
    lines += ["| notebook | claim | statement | verdict | p adjusted (Holm) | p raw | test | n | first ahead |",
              "|---|---|---|---|---|---|---|---|---|"]
    for v in verdicts:
        c, t = v.claim, v.test
        if t is None:
            lines.append(f"| {c.notebook} | {c.id} | {c.statement} | {v.verdict}: {v.error} | - | - | "
                         f"{TESTS[c.design]} | - | - |")
            continue
        ahead = (" ".join(map(str, t.ahead)) or "none") if t.ahead is not None else (
            f"P = {t.share_ahead:.2f}" if t.share_ahead is not None else "-")
        lines.append(f"| {c.notebook} | {c.id} | {c.statement} | {v.verdict} | {v.p_adjusted:.3g} | {t.p:.3g} | "
                     f"{TESTS[c.design]} | {t.n} | {ahead} |")
    return "\n".join([*lines, ""])
