"""Every number in the solved notebooks' markdown and in README.md is a result tied to the tables, or a listed given.

The committed full run writes its tables to ``figures/*.csv`` (``python -m helpers.report``); the prose quotes
them. Each number of a markdown cell (LaTeX maths, fenced code, inline code and link targets left out) or of
README.md is one of:

* a **result**: it equals, at the precision it is written with, a value of the tables of its own notebook
  (``figures/NN_*.csv`` for notebook NN; README.md may quote every table and the run's record in
  ``figures/results.md``), the per-seed tables (``*_seeds.csv``) left out: among their hundreds of values almost any
  number would find one by chance, so a single seed's value is DERIVED. Forms: ``343``, ``52,512``, ``55.0k``
  (thousands), ``98%`` (a cell written so), ``3/5`` (a cell written so), ``A ± B`` / ``A +- B`` (a mean and the standard
  deviation beside it in one row, or a cell written so); the numbers of a cell ``A [B, C]`` (a median and its
  interquartile range) and of a cell of every seed's values (``402 / 81 / 324``) tie one by one. A lone number of one
  significant digit (``1``, ``0.2``) does not tie by its value alone, nor does a share quoted as a percentage or a ratio
  (``27x``): they are DERIVED;
* a **derived result**: listed in ``DERIVED`` of ``tests/prose_numbers.py`` with the expression over the tables
  (or over ``helpers.theory``'s closed forms) that gives it;
* a **given** number: listed in ``GIVEN`` by the words around it, with a reason (the course's constants and
  settings, budgets, seeds, references, closed forms that a cell prints in every mode or a test checks); numbers
  of structure (numbered lists and headings, ``notebook 02``, ``section 6.1``, ``eq. (3)``, citations' years)
  are given by ``REFERENCES``;
* **untied**: a result no committed table holds yet, listed in ``UNTIED`` (each needs a new column or row, and so
  a full run); the test prints how many there are.

A number that is none of these fails the test, with its notebook, cell, line and sentence. A listed entry that
matches nothing fails too, so the lists cannot go stale.

The prose quotes one run, whose platform ``QUOTED_PLATFORM`` of ``tests/prose_numbers.py`` names (the CPU and SIMD
level decide the last bits of every per-seed value). When ``figures/results.md`` records another platform (an
instructor regenerated figures/ on another machine), the tests that tie the prose to figures/ are skipped, with the
reason and ``python -m helpers.report --claims``, which says which of the prose's claims hold on those tables.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from helpers.config import REPO_ROOT

FIGURES = REPO_ROOT / "figures"
SOLUTIONS = REPO_ROOT / "notebooks" / "solutions"
README = "README"


def _load_claims():
    spec = importlib.util.spec_from_file_location("prose_numbers", Path(__file__).with_name("prose_numbers.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


CLAIMS = _load_claims()

# --- the prose: markdown cells without maths and code -------------------------------------------------------------

_FENCE = re.compile(r"^(```|~~~).*?^\1[^\n]*$", re.S | re.M)
_DISPLAY_MATH = re.compile(r"\$\$.*?\$\$", re.S)
_INLINE_MATH = re.compile(r"(?<!\\)\$.+?(?<!\\)\$", re.S)
_INLINE_CODE = re.compile(r"(`+)(?!`).+?(?<!`)\1(?!`)", re.S)
_IMAGE = re.compile(r"!\[[^\]]*\]\([^)]*\)")
_LINK_TARGET = re.compile(r"(?<=\])\([^)\s]*\)")
_URL = re.compile(r"https?://\S+")
_HTML = re.compile(r"<[^>\n]+>")

MATH, CODE = "⟨m⟩", "⟨c⟩"


def prose(markdown: str) -> str:
    """``markdown`` with fenced code, maths, inline code, images, link targets and URLs replaced by a marker.

    Inline code is left out on purpose: it holds code (``force_bound=10.0``, ``(1,)``, ``:7.3f``) and file names
    (``figures/05_claims.csv``), and no result is quoted in code. Newlines inside a removed span are kept, so
    line numbers stay those of the source.
    """

    def mark(marker: str) -> Callable[[re.Match], str]:
        return lambda m: marker + "\n" * m.group(0).count("\n")

    text = _FENCE.sub(mark(CODE), markdown)
    text = _DISPLAY_MATH.sub(mark(MATH), text)
    text = _INLINE_CODE.sub(mark(CODE), text)
    text = _INLINE_MATH.sub(mark(MATH), text)
    text = _IMAGE.sub("", text)
    text = _LINK_TARGET.sub("", text)
    text = _URL.sub("", text)
    return _HTML.sub("", text)


@dataclass(frozen=True)
class Cell:
    source: str  # "00" .. "05", or README
    index: int  # the markdown cell's index in the notebook (0 for README)
    text: str  # prose(markdown)

    @property
    def where(self) -> str:
        return "README.md" if self.source == README else f"{notebook_path(self.source).name} [{self.index}]"


def notebook_path(source: str) -> Path:
    (path,) = SOLUTIONS.glob(f"{source}_*.ipynb")
    return path


def sources() -> list[str]:
    return sorted(p.name[:2] for p in SOLUTIONS.glob("[0-9][0-9]_*.ipynb")) + [README]


def cells(source: str, root: Path = REPO_ROOT) -> list[Cell]:
    if source == README:
        return [Cell(README, 0, prose((root / "README.md").read_text()))]
    nb = json.loads(notebook_path(source).read_text())
    return [Cell(source, i, prose("".join(c["source"]))) for i, c in enumerate(nb["cells"])
            if c["cell_type"] == "markdown"]


# --- numbers as written --------------------------------------------------------------------------------------------

_N = r"\d{1,3}(?:,\d{3})+(?:\.\d+)?|\d+(?:\.\d+)?"
_LEFT = r"(?<![\w.#^/\\,])"  # not part of a word, a version, an issue number, a power, a path or a list of digits
_RIGHT = r"(?![\w]|\.\d|\.[A-Za-z])"
_SIGN = r"(?:(?<![\w)\]+-])[-−])?"
_NUMBER = re.compile(
    rf"{_LEFT}(?P<a>{_SIGN}(?:{_N}))(?P<ak>k)?"
    rf"(?:\s*(?P<pm>±|\+-|\+/-)\s*(?P<b>{_N})(?P<bk>k)?"
    rf"|/(?P<den>\d+)"
    rf"|(?P<pct>\s?%)"
    rf"|(?P<times>x)(?![A-Za-z]))?{_RIGHT}"
)


@dataclass(frozen=True)
class Quote:
    cell: Cell
    start: int
    end: int
    kind: str  # plain, k, pm, percent, fraction, times
    values: tuple[float, ...]
    decimals: tuple[int, ...]
    scales: tuple[float, ...]

    @property
    def written(self) -> str:
        return self.cell.text[self.start:self.end]

    @property
    def line(self) -> int:
        return self.cell.text.count("\n", 0, self.start) + 1

    @property
    def sentence(self) -> str:
        """The sentence (or table cell, or list item) the number stands in, on one line."""
        text, stops = self.cell.text, (". ", "; ", "\n\n", "\n- ", "\n* ", "|")
        left = max((i + len(s) for s in stops if (i := text.rfind(s, 0, self.start)) >= 0), default=0)
        ends = [i for i in (text.find(s, self.end) for s in stops) if i >= 0]
        return " ".join(text[left:min(ends, default=len(text))].split())

    def __str__(self) -> str:
        return f"{self.cell.where} line {self.line}: {self.written!r} in: {self.sentence}"


def _value(s: str) -> tuple[float, int]:
    s = s.replace(",", "").replace("−", "-")
    return float(s), len(s.split(".")[1]) if "." in s else 0


def quotes(cell: Cell) -> Iterator[Quote]:
    for m in _NUMBER.finditer(cell.text):
        a, da = _value(m["a"])
        sa = 1000.0 if m["ak"] else 1.0
        if m["pm"]:
            b, db = _value(m["b"])
            sb = 1000.0 if (m["bk"] or m["ak"]) else 1.0
            yield Quote(cell, m.start(), m.end(), "pm", (a, b), (da, db), (sa, sb))
        elif m["den"]:
            yield Quote(cell, m.start(), m.end(), "fraction", (a, float(m["den"])), (0, 0), (1.0, 1.0))
        elif m["pct"]:
            yield Quote(cell, m.start(), m.end(), "percent", (a,), (da,), (1.0,))
        elif m["times"]:
            yield Quote(cell, m.start(), m.end(), "times", (a,), (da,), (1.0,))
        else:
            yield Quote(cell, m.start(), m.end(), "k" if m["ak"] else "plain", (a,), (da,), (sa,))


# --- the tables ----------------------------------------------------------------------------------------------------

_PM_CELL = re.compile(rf"^\s*~?({_N})\s*±\s*({_N})\s*$")
_NUM_CELL = re.compile(rf"^\s*~?(-?(?:{_N}))\s*$")
_PCT_CELL = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*%\s*$")
_FRACTION_CELL = re.compile(r"^\s*(\d+)/(\d+)\s*$")
_MEDIAN_IQR_CELL = re.compile(rf"^\s*({_N})\s*\[\s*({_N}),\s*({_N})\s*\]\s*$")
_SEEDS_CELL = re.compile(rf"^\s*(?:{_N})(?:\s*/?\s+(?:{_N}))+\s*$")


@dataclass
class Tables:
    """The values a quote may tie to: numbers per row (in column order), shares written as percentages, fractions."""

    rows: list[list[float | None]] = field(default_factory=list)
    pairs: set[tuple[float, float]] = field(default_factory=set)  # "A ± B" cells
    percents: list[float] = field(default_factory=list)
    fractions: set[tuple[int, int]] = field(default_factory=set)
    loose: list[float] = field(default_factory=list)  # numbers of the run's record in results.md (README only)
    seed_values: list[float] = field(default_factory=list)  # the per-seed tables' values (``SEED_WORDS``)

    def add_csv(self, path: Path) -> None:
        with path.open(newline="") as f:
            for row in csv.DictReader(f):
                values: list[float | None] = []
                for cell in row.values():
                    if m := _PM_CELL.match(cell):
                        mean, std = _value(m[1])[0], _value(m[2])[0]
                        self.pairs.add((mean, std))
                        values += [mean, std]
                    elif m := _NUM_CELL.match(cell):
                        values.append(_value(m[1])[0])
                    elif m := _PCT_CELL.match(cell):
                        self.percents.append(float(m[1]))
                        values.append(None)
                    elif m := _FRACTION_CELL.match(cell):
                        self.fractions.add((int(m[1]), int(m[2])))
                        values += [float(m[1]), None]
                    elif m := _MEDIAN_IQR_CELL.match(cell):  # "median [25th percentile, 75th percentile]"
                        values += [_value(m[i])[0] for i in (1, 2, 3)]
                    elif _SEEDS_CELL.match(cell):  # every seed's value: "402 / 81 / 324" or "500.0 500.0"
                        values += [_value(v)[0] for v in re.findall(_N, cell)]
                    else:
                        values.append(None)
                self.rows.append(values)

    def numbers(self) -> Iterator[float]:
        for row in self.rows:
            yield from (v for v in row if v is not None)


SEEDS_TABLE = "_seeds.csv"
"""The ending of a per-seed table (every seed's values, ``helpers.report.SEEDS_SUFFIX``): not tied by value."""


def tables(source: str, figures: Path = FIGURES) -> Tables:
    """The values ``source``'s prose may tie to by value: its summary tables, not the per-seed ones.

    A per-seed table holds hundreds of values with two decimals, so nearly every number of three digits would tie
    to some seed's value by chance, and a stale number would pass: its values tie only a number whose own paragraph
    speaks of seeds (``SEED_WORDS``: "seed by seed 140 / 226 / ...", "seeds 0, 4 and 9 start at 0.24, ..."); any
    other single seed's value is quoted through ``DERIVED``
    (``t('02_test_rewards_seeds', {'arm': ..., 'seed': '0'}, 'test reward')``).
    """
    t, per_seed = Tables(), Tables()
    for path in sorted(figures.glob("*.csv" if source == README else f"{source}_*.csv")):
        (per_seed if path.name.endswith(SEEDS_TABLE) else t).add_csv(path)
    if source != README:  # the README quotes no seed's value
        t.seed_values = list(per_seed.numbers())
    if source == README and (figures / "results.md").exists():
        record = (figures / "results.md").read_text().split("\n## ")[0]  # the run's record, before the tables
        t.loose = [_value(m[0])[0] for m in re.finditer(rf"{_LEFT}(?:{_N}){_RIGHT}", record)]
    return t


def rounds_to(value: float, written: float, decimals: int, scale: float = 1.0) -> bool:
    """``written`` (with ``decimals`` digits after the point, in units of ``scale``) is ``value`` rounded."""
    return math.isfinite(value) and abs(value / scale - written) <= 0.5 * 10.0**-decimals + 1e-9


def significant_digits(written: str) -> int:
    return len(re.sub(r"[^\d]", "", written).lstrip("0"))


def ties(q: Quote, t: Tables) -> bool:
    """``q`` is a value of the tables, at its precision.

    A lone number of one significant digit (``1``, ``4``, ``0.2``) never ties by its value alone: the tables hold
    too many values for that to mean anything; it is a given, or DERIVED. A percentage ties to a cell written as
    one (``98%``); a share quoted as a percentage is DERIVED.
    """
    if q.kind == "pm":
        (a, b), (da, db), (sa, sb) = q.values, q.decimals, q.scales
        adjacent = {(r[i], r[i + 1]) for r in t.rows for i in range(len(r) - 1)
                    if r[i] is not None and r[i + 1] is not None}
        return any(rounds_to(x, a, da, sa) and rounds_to(y, b, db, sb) for x, y in adjacent | t.pairs)
    if q.kind == "fraction":
        return (int(q.values[0]), int(q.values[1])) in t.fractions
    if q.kind == "percent":
        (p,), (d,) = q.values, q.decimals
        return any(rounds_to(v, p, d) for v in t.percents)
    if q.kind == "times":
        return False  # a ratio is never a value of a table: DERIVED gives its expression
    (v,), (d,), (s,) = q.values, q.decimals, q.scales
    if significant_digits(q.written.rstrip("k")) < 2:
        return False
    if any(rounds_to(x, v, d, s) for x in [*t.numbers(), *t.loose]):
        return True
    return speaks_of_seeds(q) and any(rounds_to(x, v, d, s) for x in t.seed_values)


SEED_WORDS = re.compile(r"\bseeds?\b", re.I)
"""A paragraph that quotes per-seed values names them as seeds."""


def speaks_of_seeds(q: Quote) -> bool:
    """The paragraph of the prose around ``q`` (between blank lines, or a list item) names seeds."""
    text = q.cell.text
    start = max(text.rfind("\n\n", 0, q.start), text.rfind("\n- ", 0, q.start))
    ends = [i for i in (text.find("\n\n", q.end), text.find("\n- ", q.end)) if i >= 0]
    return bool(SEED_WORDS.search(text[start + 1:min(ends, default=len(text))]))


# --- the lists of tests/prose_numbers.py --------------------------------------------------------------------------


def _snippet_pattern(snippet: str) -> re.Pattern:
    words = snippet.split()
    return re.compile(r"\s+".join(re.escape(w) for w in words))


def covered(q: Quote, spans: list[tuple[int, int]]) -> bool:
    return any(s <= q.start and q.end <= e for s, e in spans)


def spans(cell: Cell, snippet: str) -> list[tuple[int, int]]:
    return [m.span() for m in _snippet_pattern(snippet).finditer(cell.text)]


def reference_spans(cell: Cell) -> list[tuple[int, int]]:
    return [m.span() for pattern, _ in CLAIMS.REFERENCES for m in re.finditer(pattern, cell.text, re.M)]


def entries(table: dict, source: str) -> Iterator[tuple[str, str]]:
    """(snippet, reason) of ``table[source]``: a list of (reason, [snippet, ...])."""
    for reason, snippets in table.get(source, []):
        for snippet in snippets:
            yield snippet, reason


@dataclass
class Verdict:
    tied: list[Quote] = field(default_factory=list)
    derived: list[Quote] = field(default_factory=list)
    given: list[Quote] = field(default_factory=list)
    untied: list[Quote] = field(default_factory=list)
    failing: list[Quote] = field(default_factory=list)
    unused: list[str] = field(default_factory=list)  # list entries that match no number
    wrong: list[str] = field(default_factory=list)  # DERIVED entries whose expression does not give the number

    @property
    def count(self) -> int:
        return sum(len(x) for x in (self.tied, self.derived, self.given, self.untied, self.failing))


def classify(source: str, root: Path = REPO_ROOT, figures: Path = FIGURES, claims=CLAIMS) -> Verdict:
    """Each number of ``source``'s prose: a reference, DERIVED, GIVEN or UNTIED by its passage, else tied or failing.

    The lists come first: a number they name by its words is what they say it is, whatever its value.
    """
    t = tables(source, figures)
    verdict = Verdict()
    lists = {name: list(entries(getattr(claims, name), source)) for name in ("GIVEN", "UNTIED")}
    derived = list(claims.DERIVED.get(source, []))
    hits: set[str] = set()
    for cell in cells(source, root):
        refs = reference_spans(cell)
        found_derived = [(s, expr, spans(cell, s)) for s, expr in derived]
        found = {name: [(s, spans(cell, s)) for s, _ in lst] for name, lst in lists.items()}
        for q in quotes(cell):
            if covered(q, refs):
                verdict.given.append(q)
                continue
            hit = next(((s, expr) for s, expr, sp in found_derived if covered(q, sp)), None)
            if hit is not None:
                hits.add(hit[0])
                try:
                    value = claims.evaluate(hit[1], figures)
                except (KeyError, OSError, ValueError) as error:  # a table, row or column the tables no longer have
                    verdict.wrong.append(f"{q}: {hit[1]} cannot be evaluated on the tables: {error!r}")
                    verdict.derived.append(q)
                    continue
                if not rounds_to(value, q.values[0], q.decimals[0], q.scales[0]):
                    verdict.wrong.append(f"{q}: {hit[1]} gives {value:.6g}")
                verdict.derived.append(q)
                continue
            for name, target in (("GIVEN", verdict.given), ("UNTIED", verdict.untied)):
                snippet = next((s for s, sp in found[name] if covered(q, sp)), None)
                if snippet is not None:
                    hits.add(snippet)
                    target.append(q)
                    break
            else:
                (verdict.tied if ties(q, t) else verdict.failing).append(q)
    listed = [s for lst in lists.values() for s, _ in lst] + [s for s, _ in derived]
    verdict.unused = [s for s in listed if s not in hits]
    return verdict


# --- which run the prose quotes ------------------------------------------------------------------------------------


def other_run(figures: Path = FIGURES, quoted: str | None = None) -> str | None:
    """Why the prose cannot be tied to ``figures``: its run's platform is not ``quoted`` (the run the prose quotes,
    ``QUOTED_PLATFORM``); None when it is that run."""
    from helpers.report import recorded_platform

    results = figures / "results.md"
    if not results.exists():
        return f"{results} does not exist: no run's tables to tie the prose to"
    recorded = recorded_platform(results.read_text())
    if recorded == quoted:
        return None
    return (f"figures/ holds a run on {recorded or 'a platform it did not record'}, the prose quotes the run on "
            f"{quoted or 'a platform it did not record'} (QUOTED_PLATFORM of tests/prose_numbers.py); the same code "
            "and seeds give other per-seed values on another platform, so the prose's numbers are not checked here. "
            "Run `python -m helpers.report --claims` to see which of the prose's claims hold on these tables (if the "
            "prose is rewritten from them, set QUOTED_PLATFORM to their Platform: line)")


@pytest.fixture
def quoted_run() -> None:
    """Skip (with the reason) a test that ties the prose to figures/ when figures/ holds another platform's run."""
    reason = other_run(quoted=CLAIMS.QUOTED_PLATFORM)
    if reason is not None:
        pytest.skip(reason)


# --- the tests -----------------------------------------------------------------------------------------------------

SOURCES = sources()


@pytest.mark.parametrize("source", SOURCES)
def test_every_prose_number_is_a_result_of_the_tables_or_a_listed_given(source: str, quoted_run):
    v = classify(source)
    print(f"{source}: {v.count} numbers: {len(v.tied)} tied to the tables, {len(v.derived)} derived from them, "
          f"{len(v.given)} given, {len(v.untied)} untied (results no committed table holds yet)")
    for q in v.untied:
        print(f"  untied: {q}")
    assert not v.wrong, "a derived number no longer follows from the tables:\n" + "\n".join(v.wrong)
    assert not v.failing, (
        f"{len(v.failing)} numbers are neither in the tables (figures/{source}_*.csv) nor listed in "
        "tests/prose_numbers.py; a stale result? correct it from the table:\n" + "\n".join(map(str, v.failing)))
    assert not v.unused, f"entries of tests/prose_numbers.py that match no number of {source}: {v.unused}"


def test_untied_results_are_few_and_counted(quoted_run):
    total = sum(len(classify(s).untied) for s in SOURCES)
    listed = sum(len(snippets) for lst in CLAIMS.UNTIED.values() for _, snippets in lst)
    print(f"{total} untied result numbers in {listed} listed passages")
    assert total <= CLAIMS.MAX_UNTIED


def test_the_lists_name_only_known_sources():
    for name in ("GIVEN", "UNTIED", "DERIVED"):
        assert set(getattr(CLAIMS, name)) <= set(SOURCES), name


# --- the test can fail ---------------------------------------------------------------------------------------------


def _cell(text: str, source: str = "02") -> Cell:
    return Cell(source, 0, prose(text))


def test_the_extractor_reads_every_format():
    q = list(quotes(_cell("55.0k ± 1.8k steps, 52,512 to 57,504; 500.0 +- 0.0, 98% and 39 %, 3/5 seeds, "
                          "96-100, from -3.5 to 1.6, 27x slower, $b = 20$ and `force_bound=10` in CartPole-v1, "
                          "issue #633, Python 3.11, see [x](figures/02_lr.png)")))
    assert [(x.kind, x.values) for x in q] == [
        ("pm", (55.0, 1.8)), ("plain", (52512.0,)), ("plain", (57504.0,)), ("pm", (500.0, 0.0)),
        ("percent", (98.0,)), ("percent", (39.0,)), ("fraction", (3.0, 5.0)), ("plain", (96.0,)),
        ("plain", (100.0,)), ("plain", (-3.5,)), ("plain", (1.6,)), ("times", (27.0,)), ("plain", (3.11,)),
    ]
    assert q[0].scales == (1000.0, 1000.0) and q[0].decimals == (1, 1)


def test_rounding_is_that_of_the_written_number():
    assert rounds_to(342.632, 343, 0) and not rounds_to(342.632, 342, 0)
    assert rounds_to(55008, 55.0, 1, 1000.0) and not rounds_to(55008, 55.1, 1, 1000.0)
    assert rounds_to(0.43974, 0.44, 2) and not rounds_to(0.43974, 0.4, 2)


def _copy_figures(tmp_path: Path) -> Path:
    figures = tmp_path / "figures"
    figures.mkdir()
    for path in FIGURES.glob("*.csv"):
        (figures / path.name).write_text(path.read_text())
    (figures / "results.md").write_text((FIGURES / "results.md").read_text())
    return figures


def test_a_changed_table_value_fails_the_number_that_quotes_it(tmp_path: Path):
    (tmp_path / "02_x.csv").write_text("variant,mean,std\n(d) learned V(s),342.63199999999995,118.65177282938319\n")
    (tmp_path / "05_x.csv").write_text("method,steps mean,steps std\nactor-critic,57005,2088\n")
    q = list(quotes(_cell("(d) learned V(s) 343 ± 119, and 96-100 at 57.0k ± 2.1k steps")))
    assert ties(q[0], tables("02", tmp_path)) and ties(q[3], tables("05", tmp_path))
    path = tmp_path / "02_x.csv"
    path.write_text(path.read_text().replace("342.63199999999995", "352.63199999999995"))
    assert not ties(q[0], tables("02", tmp_path))
    path = tmp_path / "05_x.csv"
    path.write_text(path.read_text().replace(",57005,", ",58005,"))
    assert not ties(q[3], tables("05", tmp_path))


def _shift(path: Path, value: float, decimals: int) -> None:
    """Every number of the data rows of ``path`` that ``value`` (written with ``decimals``) ties to, plus 1000."""
    with path.open(newline="") as f:
        header, *rows = list(csv.reader(f))

    def shift(m: re.Match) -> str:
        x = _value(m[0])[0]
        return str(x + 1000) if rounds_to(x, value, decimals) else m[0]

    with path.open("w", newline="") as f:
        csv.writer(f).writerows([header] + [[re.sub(_N, shift, cell) for cell in row] for row in rows])


def test_a_changed_table_value_fails_the_notebooks_test(tmp_path: Path, quoted_run):
    """The whole classification, on the committed prose against the tables with the value of one quote altered."""
    figures = _copy_figures(tmp_path)
    verdict = classify("02", figures=figures)
    assert not verdict.failing
    quote = next(q for q in verdict.tied if q.kind == "plain" and significant_digits(q.written) >= 3)
    for path in figures.glob("02_*.csv"):
        _shift(path, quote.values[0], quote.decimals[0])
    failing = classify("02", figures=figures).failing
    assert failing and all(q.cell.source == "02" for q in failing)
    assert any((q.cell, q.start) == (quote.cell, quote.start) for q in failing), [str(q) for q in failing]


def test_a_new_number_in_the_prose_fails_even_if_its_value_is_listed(tmp_path: Path, quoted_run):
    root = tmp_path / "repo"
    root.mkdir()
    readme = (REPO_ROOT / "README.md").read_text()
    (root / "README.md").write_text(readme + "\n\nThe new result: 0.731 of the seeds, and 3.11 times faster.\n")
    failing = classify(README, root=root).failing
    assert [q.written for q in failing] == ["0.731", "3.11"]  # 3.11 is listed, but as "Python 3.11"
    assert "The new result: 0.731 of the seeds" in failing[0].sentence
    assert str(failing[0]).startswith("README.md line ")


def test_a_listed_entry_that_matches_nothing_fails():
    class Claims:
        REFERENCES = CLAIMS.REFERENCES
        GIVEN = {"00": [("a reason", ["a passage the notebook does not have 12345"])], **{
            k: v for k, v in CLAIMS.GIVEN.items() if k != "00"}}
        UNTIED, DERIVED, evaluate = CLAIMS.UNTIED, CLAIMS.DERIVED, CLAIMS.evaluate

    original = classify("00").unused
    assert not original
    claims = Claims()
    claims.GIVEN["00"] = CLAIMS.GIVEN.get("00", []) + claims.GIVEN["00"]
    assert classify("00", claims=claims).unused == ["a passage the notebook does not have 12345"]


# --- the given numbers notebook 00 prints: checked here too -------------------------------------------------------


def test_notebook_00s_tilted_start_is_what_its_prose_says():
    """Section 4's episodes from a tilt of 0.1 rad, quoted in its text and summary (listed as given: printed)."""
    import gymnasium as gym
    import numpy as np

    from helpers.rollout import linear_controller, rollout

    tilted = {"state": [0.0, 0.0, 0.1, 0.0]}
    bound_1 = rollout(gym.make("ContinuousCartPole-v0"), linear_controller(), options=tilted)
    bound_10 = rollout(gym.make("ContinuousCartPole-v0", force_bound=10.0), linear_controller(), options=tilted)
    assert bound_1.length == 45 and round(float(np.abs(bound_1.actions).max())) == 10  # "falls after 45 steps"
    assert bound_10.ret == 500 and round(float(np.abs(bound_10.actions).max())) == 3  # "never more than 3 N"


def test_median_iqr_and_per_seed_cells_tie_number_by_number(tmp_path: Path):
    (tmp_path / "05_x.csv").write_text('method,at 5k,per seed\nPPO,"40.3 [40.0, 40.4]",402 / 81 / 324\n'
                                       'SAC,"n/a",500.0 212.1\n')
    t = tables("05", tmp_path)
    for text, tied in (("at 40.3, IQR 40.0 to 40.4", True), ("seeds at 402 and 81, or 212.1", True),
                       ("at 40.2 or 41.4", False), ("a seed at 403", False)):
        numbers = [q for q in quotes(_cell(text, "05")) if q.kind == "plain"]
        assert numbers and all(ties(q, t) == tied for q in numbers), text


def test_a_seeds_value_ties_only_in_a_sentence_about_seeds_or_through_derived(tmp_path: Path):
    """A value found only in a per-seed table ties by value only in a sentence that speaks of seeds; elsewhere a
    DERIVED entry on that table gives it."""
    (tmp_path / "05_x.csv").write_text("arm,n,test reward median\nPPO,2,403.25\n")
    (tmp_path / "05_x_seeds.csv").write_text("arm,seed,test reward\nPPO,5,306.04\nPPO,6,500.0\n")
    t = tables("05", tmp_path)
    (about_seeds,) = [q for q in quotes(_cell("seed 5 tests at 306.0.\n\nThe median is 403.2", "05"))
                      if q.written == "306.0"]
    lone, median = [q for q in quotes(_cell("PPO tests at 306.0.\n\nThe median of the seeds is 403.2", "05"))
                    if q.written in ("306.0", "403.2")]
    assert ties(about_seeds, t) and not ties(lone, t) and ties(median, t)
    (stale,) = [q for q in quotes(_cell("seed 5 tests at 307.0", "05")) if q.written == "307.0"]
    assert not ties(stale, t)  # a seed's value must still be one of the table's
    assert not ties(about_seeds, tables(README, tmp_path))
    value = CLAIMS.evaluate("t('05_x_seeds', {'arm': 'PPO', 'seed': '5'}, 'test reward')", tmp_path)
    assert rounds_to(value, 306.0, 1) and not rounds_to(value, 306.1, 1)


def test_a_derived_entry_on_a_missing_column_is_named_not_raised(tmp_path: Path):
    class Claims:
        REFERENCES, GIVEN, UNTIED, evaluate = CLAIMS.REFERENCES, {}, {}, staticmethod(CLAIMS.evaluate)
        DERIVED = {README: [("The new result: 0.731", "t('05_x', 'PPO', 'no such column')")]}

    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "05_x.csv").write_text("arm,n\nPPO,5\n")
    (tmp_path / "README.md").write_text("The new result: 0.731 of the seeds.\n")
    verdict = classify(README, root=tmp_path, figures=tmp_path / "figures", claims=Claims())
    assert [q.written for q in verdict.derived] == ["0.731"]
    (wrong,) = verdict.wrong
    assert "cannot be evaluated" in wrong and "no such column" in wrong


def test_tables_of_another_platform_skip_the_prose_and_point_at_the_claims(tmp_path: Path):
    from helpers.report import PLATFORM_LABEL

    assert "does not exist" in other_run(tmp_path)
    (tmp_path / "results.md").write_text("# Results\n\nGenerated by an earlier run.\n\n## 02_x\n")
    assert other_run(tmp_path, quoted=None) is None  # the run that recorded no platform is the quoted one
    assert "python -m helpers.report --claims" in other_run(tmp_path, quoted="CPU A; torch 2.0, SIMD AVX2")
    (tmp_path / "results.md").write_text(f"# Results\n\n{PLATFORM_LABEL} CPU B; torch 2.0, SIMD AVX512\n\n## 02_x\n")
    assert other_run(tmp_path, quoted="CPU B; torch 2.0, SIMD AVX512") is None
    reason = other_run(tmp_path, quoted="CPU A; torch 2.0, SIMD AVX2")
    assert "CPU B; torch 2.0, SIMD AVX512" in reason and "CPU A; torch 2.0, SIMD AVX2" in reason
    assert "python -m helpers.report --claims" in reason and "QUOTED_PLATFORM" in reason
    assert "python -m helpers.report --claims" in other_run(tmp_path, quoted=None)
