"""helpers.claims: a claim's test by its design, Holm over a notebook's family, the verdicts, and the report's list."""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from helpers import claims as cl
from helpers.claims import Claim, ClaimError, evaluate

SEEDS = range(6)


def rows(values: dict[str, list[float]], seeds=SEEDS, metric: str = "test reward", **extra: dict[str, list]):
    """A long per-seed table: one row per (arm, seed), ``values[arm]`` in seed order."""
    out = []
    for arm, xs in values.items():
        for i, (seed, x) in enumerate(zip(seeds, xs, strict=True)):
            out.append({"arm": arm, "seed": seed, metric: x, **{k: v[arm][i] for k, v in extra.items()}})
    return out


def claim(id: str = "b_beats_a", notebook: str = "02", first: str = "b", second: str = "a", **kw) -> Claim:
    return Claim(id=id, notebook=notebook, statement=f"{first} scores more than {second}", table="02_x_seeds",
                 metric=kw.pop("metric", "test reward"), first=first, second=second, **kw)


A = [20.0, 30.0, 25.0, 40.0, 22.0, 35.0]
B_AHEAD = [a + d for a, d in zip(A, [5.0, 80.0, 12.0, 3.0, 40.0, 7.0], strict=True)]  # ahead on every seed
B_MIXED = [a + d for a, d in zip(A, [50.0, -40.0, 12.0, -30.0, 4.0, -6.0], strict=True)]


def test_a_paired_claim_that_holds_names_its_seeds_and_its_exact_p():
    (v,) = evaluate([claim()], {"02_x_seeds": rows({"a": A, "b": B_AHEAD})})
    assert v.verdict == cl.HOLDS
    assert v.test.ahead == (0, 1, 2, 3, 4, 5) and v.test.n == "6 paired"
    assert v.test.p == pytest.approx(2 / 2**6) and v.p_adjusted == pytest.approx(2 / 2**6)
    assert "02  b_beats_a: holds" in v.line() and "first ahead on 6/6" in v.line()


def test_the_same_data_against_the_stated_direction_is_reversed():
    table = {"02_x_seeds": rows({"a": A, "b": B_AHEAD})}
    (v,) = evaluate([claim("a_beats_b", first="a", second="b")], table)
    assert v.verdict == cl.REVERSED and v.test.ahead == ()
    (v,) = evaluate([claim(direction="less")], table)  # "b scores less than a"
    assert v.verdict == cl.REVERSED


def test_mixed_seeds_do_not_settle_a_claim():
    (v,) = evaluate([claim()], {"02_x_seeds": rows({"a": A, "b": B_MIXED})})
    assert v.verdict == cl.NOT_SETTLED and v.test.ahead == (0, 2, 4) and v.test.p > 0.05


def test_holm_over_the_notebooks_family_changes_a_verdict():
    """Each claim alone holds at p = 2/64; two in one notebook's family need p below 0.05 / 2: neither holds.
    The family is the notebook's: the same two claims in two notebooks hold."""
    table = {"02_x_seeds": rows({"a": A, "b": B_AHEAD, "c": [x + 100 for x in A]})}
    one, other = claim(), claim("c_beats_a", first="c")
    assert [v.verdict for v in evaluate([one], table)] == [cl.HOLDS]
    family = evaluate([one, other], table)
    assert [v.verdict for v in family] == [cl.NOT_SETTLED] * 2
    assert [v.p_adjusted for v in family] == pytest.approx([4 / 64] * 2)
    apart = evaluate([one, claim("c_beats_a", notebook="03", first="c")], table)
    assert [v.verdict for v in apart] == [cl.HOLDS] * 2


def test_a_claim_the_prose_calls_unsettled_is_as_stated_until_the_seeds_settle_it():
    unsettled = claim(unsettled=True)
    (v,) = evaluate([unsettled], {"02_x_seeds": rows({"a": A, "b": B_MIXED})})
    assert v.verdict == cl.AS_STATED
    (v,) = evaluate([unsettled], {"02_x_seeds": rows({"a": A, "b": B_AHEAD})})
    assert v.verdict.startswith(cl.NOW_SETTLED) and "b greater" in v.verdict


def test_an_unpaired_claim_uses_mann_whitney_on_disjoint_seeds_and_refuses_shared_ones():
    table = rows({"a": A}, seeds=range(6)) + rows({"b": B_AHEAD}, seeds=range(10, 16))
    (v,) = evaluate([claim(design="unpaired")], {"02_x_seeds": table})
    assert v.test.n == "6 + 6" and v.test.ahead is None
    assert 0.5 < v.test.share_ahead < 1 and v.verdict in (cl.HOLDS, cl.NOT_SETTLED)
    far = rows({"a": A}, seeds=range(6)) + rows({"b": [x + 500 for x in A]}, seeds=range(10, 16))
    (v,) = evaluate([claim(design="unpaired")], {"02_x_seeds": far})
    assert v.verdict == cl.HOLDS and v.test.share_ahead == 1.0 and v.test.p == pytest.approx(2 / 924)
    with pytest.raises(ClaimError, match=r"b_beats_a.*share seeds \[0, 1, 2, 3, 4, 5\].*design='paired'"):
        evaluate([claim(design="unpaired")], {"02_x_seeds": rows({"a": A, "b": B_AHEAD})})


def _times(ppo_solved: list[int]) -> dict[str, list[dict]]:
    """Steps to solve: arm "sac" at 2k-7k, every seed solved; arm "ppo" with ``ppo_solved`` (0: not solved by then)."""
    sac, ppo = [2000, 3000, 4000, 5000, 6000, 7000], [1500, 1500, 9000, 10000, 15000, 15000]
    solved = {"sac": [1] * 6, "ppo": ppo_solved}
    return {"05_t_seeds": rows({"sac": sac, "ppo": ppo}, metric="steps to solve", solved=solved)}


def _censored(**kw) -> Claim:
    return Claim(id="sac_solves_sooner", notebook="05", statement="SAC solves in fewer env steps than PPO",
                 table="05_t_seeds", metric="steps to solve", first="sac", second="ppo", design="censored",
                 censor="solved", direction=kw.pop("direction", "less"), **kw)


def test_a_censored_claim_uses_logrank_with_unsolved_seeds_as_lower_bounds():
    """Two ppo seeds stopped at 1500 steps unsolved are lower bounds, not early solves: SAC is then sooner."""
    (v,) = evaluate([_censored()], _times([0, 0, 1, 1, 0, 0]))
    assert v.verdict == cl.HOLDS and v.test.n == "6 + 6" and v.test.p < 0.01
    (v,) = evaluate([_censored(direction="greater")], _times([0, 0, 1, 1, 0, 0]))
    assert v.verdict == cl.REVERSED
    (v,) = evaluate([_censored()], _times([1, 1, 1, 1, 0, 0]))  # the same two seeds solved at 1500 steps
    assert v.verdict == cl.NOT_SETTLED and v.test.p > 0.05


def test_a_censor_column_must_be_zero_or_one():
    table = _times([0, 0, 1, 1, 0, 0])
    table["05_t_seeds"][7]["solved"] = 2
    with pytest.raises(ClaimError, match=r"sac_solves_sooner.*'solved'.*0 or 1"):
        evaluate([_censored()], table)


@pytest.mark.parametrize(("change", "message"), [
    (lambda t: {}, r"b_beats_a: no table '02_x_seeds'"),
    (lambda t: {"02_x_seeds": [r for r in t if r["arm"] != "b"]}, r"b_beats_a: .*no arm 'b'; it has \['a'\]"),
    (lambda t: {"02_x_seeds": [{k: v for k, v in r.items() if k != "test reward"} for r in t]},
     r"b_beats_a: table 02_x_seeds has no column 'test reward'"),
    (lambda t: {"02_x_seeds": [r for r in t if r["arm"] == "a" or r["seed"] in (0, 9)]},
     r"b_beats_a: .*share 1 seed\(s\).*at least 2"),
    (lambda t: {"02_x_seeds": [{**r, "test reward": "nan"} if r["seed"] == 3 else r for r in t]},
     r"b_beats_a: table 02_x_seeds, arm 'b', seed 3: 'test reward' is 'nan', not a number"),
    (lambda t: {"02_x_seeds": t + t[:1]}, r"b_beats_a: .*seed 0 of arm 'a' twice"),
])
def test_bad_input_is_a_clear_error_naming_the_claim(change, message):
    table = rows({"a": A, "b": B_AHEAD})
    with pytest.raises(ClaimError, match=message):
        evaluate([claim()], change(table))


def test_a_bad_claim_is_refused_when_written():
    with pytest.raises(ClaimError, match="x: design must be one of"):
        claim("x", design="wilcoxon")
    with pytest.raises(ClaimError, match="x: direction must be one of"):
        claim("x", direction="better")
    with pytest.raises(ClaimError, match="x: a censor column is needed by the design 'censored'"):
        claim("x", design="censored")
    with pytest.raises(ClaimError, match="x: first and second are the same arm"):
        claim("x", first="a")
    with pytest.raises(ClaimError, match=r"claims listed twice.*\('02', 'b_beats_a'\)"):
        evaluate([claim(), claim()], {"02_x_seeds": rows({"a": A, "b": B_AHEAD})})


def test_not_strict_lists_a_bad_claim_and_counts_it_in_holm_as_p_one():
    table = {"02_x_seeds": rows({"a": A, "b": B_AHEAD})}
    good, bad = evaluate([claim(), claim("c_beats_a", first="c")], table, strict=False)
    assert bad.verdict == cl.ERROR and bad.test is None and "no arm 'c'" in bad.error
    assert good.p_adjusted == pytest.approx(4 / 64) and good.verdict == cl.NOT_SETTLED


def test_the_family_of_the_studies_is_collected_and_checked(monkeypatch):
    from helpers import studies
    from helpers.studies import nb02, nb03

    on_a_table = replace(claim("x", notebook="03"), table="02_test_rewards")  # a table nb02 writes
    monkeypatch.delattr(nb02, "CLAIMS", raising=False)  # a module without CLAIMS has none
    monkeypatch.setattr(nb03, "CLAIMS", (on_a_table,), raising=False)
    assert [c.id for c in studies.claims() if c.notebook in ("02", "03")] == ["x"]
    monkeypatch.setattr(nb03, "CLAIMS", (on_a_table, replace(on_a_table, table="03_nothing_seeds")))
    with pytest.raises(ValueError, match="nb03.CLAIMS: claim 03/x reads table '03_nothing_seeds', which no study"):
        studies.claims()
    monkeypatch.setattr(nb03, "CLAIMS", (on_a_table, on_a_table))
    with pytest.raises(ValueError, match="nb03.CLAIMS: claim 03/x is listed twice"):
        studies.claims()
    monkeypatch.setattr(nb02, "CLAIMS", (on_a_table,), raising=False)
    with pytest.raises(ValueError, match="nb02.CLAIMS: claim 03/x belongs to notebook 03"):
        studies.claims()
    monkeypatch.setattr(nb02, "CLAIMS", ("b beats a",), raising=False)
    with pytest.raises(TypeError, match="nb02.CLAIMS holds 'b beats a', not a helpers.claims.Claim"):
        studies.claims()


# --- the report's list and header ----------------------------------------------------------------------------------


def _write(path: Path, table: list[dict]) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)


@pytest.fixture
def tiny_report(monkeypatch, tmp_path: Path):
    """The report with one synthetic per-seed table and two claims on it in place of the studies."""
    from helpers import report, studies

    table = rows({"a": A, "b": B_AHEAD, "c": B_MIXED})
    monkeypatch.setattr(report, "load_studies", lambda: ({}, {"02_x_seeds": lambda: table}))
    family = (claim(), claim("c_beats_a", first="c"), claim("d_beats_a", first="d"))
    monkeypatch.setattr(studies, "claims", lambda: family)
    monkeypatch.setenv("PG_CACHE_DIR", str(tmp_path / "cache"))
    return report, tmp_path / "out"


def test_the_report_prints_and_writes_the_claims_of_the_tables_it_wrote(tiny_report, capsys):
    report, out = tiny_report
    assert report.main(["--fast", "--out", str(out)]) == 0
    printed = capsys.readouterr().out.split("Claims of the prose:")[1].splitlines()
    assert printed[0].strip().startswith("on the tables this run wrote")
    b, c, d = printed[1:4]
    # Holm over three: b's 2/64 becomes 6/64, not below 0.05
    assert "02  b_beats_a: not settled (p adjusted = 0.0938, raw 0.0312, sign-flip, n = 6 paired" in b
    assert "02  c_beats_a: not settled" in c
    assert "02  d_beats_a: cannot be evaluated" in d and "no arm 'd'" in d
    md = (out / "claims.md").read_text()
    assert "| 02 | b_beats_a | b scores more than a | not settled | 0.0938 | 0.0312 | sign-flip | 6 paired |" in md
    assert "no arm 'd'" in md


def test_report_claims_reads_the_tables_already_written_and_runs_nothing(tiny_report, capsys, monkeypatch):
    report, out = tiny_report
    out.mkdir()
    table = rows({"a": A, "b": B_AHEAD, "c": B_MIXED, "d": [x + 1 for x in A]})
    _write(out / "02_x_seeds.csv", table)
    monkeypatch.setattr(report, "load_studies", lambda: pytest.fail("--claims ran the studies"))
    assert report.main(["--claims", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "run on a platform it did not record" in printed
    assert "02  d_beats_a: not settled (p adjusted = 0.0938, raw 0.0312" in printed
    (out / "02_x_seeds.csv").unlink()
    assert report.main(["--claims", "--out", str(out)]) == 1  # a claim that cannot be evaluated
    assert "no table '02_x_seeds'" in capsys.readouterr().out


def test_the_report_without_claims_says_so(tiny_report, monkeypatch, capsys):
    report, out = tiny_report
    from helpers import studies

    monkeypatch.setattr(studies, "claims", lambda: ())
    assert report.main(["--fast", "--out", str(out)]) == 0
    assert "(no claims registered)" in capsys.readouterr().out
    assert "(no claims registered)" in (out / "claims.md").read_text()


def test_results_md_records_the_cpu_and_the_simd_levels_of_torch_and_numpy(tiny_report):
    import platform

    import torch

    report, out = tiny_report
    assert report.main(["--fast", "--out", str(out)]) == 0
    md = (out / "results.md").read_text()
    recorded = report.recorded_platform(md)
    assert recorded == report.platform_line()
    simd = np.show_config(mode="dicts")["SIMD Extensions"]
    for part in (report.cpu_name(), f"torch {torch.__version__}", f"SIMD {torch.backends.cpu.get_cpu_capability()}",
                 f"numpy {np.__version__}", *simd["baseline"], *simd["found"], f"Python {platform.python_version()}"):
        assert part in recorded, part
    assert "s of wall time" in md and "Run: " in md and "at commit " in md


def test_the_cpu_name_comes_from_proc_cpuinfo(monkeypatch, tmp_path: Path):
    from helpers import report

    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nvendor_id\t: X\nmodel name\t: Some   CPU  9000\nflags\t: avx\n")
    real = Path

    monkeypatch.setattr(report, "Path", lambda p: info if p == "/proc/cpuinfo" else real(p))
    assert report.cpu_name() == "Some CPU 9000"
    monkeypatch.setattr(report, "Path", lambda p: tmp_path / "none" if p == "/proc/cpuinfo" else real(p))
    assert report.cpu_name()  # platform's name, never empty
