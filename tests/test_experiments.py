"""The cached multi-seed runner: caching, resuming, damaged files, reproducibility."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from helpers.experiments import DamagedCache, Job, cache_path, load, mean_and_spread, run, store
from helpers.results import TrainResult

CALLS: list = []


class Interrupted(Exception):
    """Stands for a sweep stopped by hand."""


INTERRUPT_AT: dict = {"seed": None}


def fake_train(config: dict, seed: int) -> dict:
    """A cheap deterministic job."""
    if INTERRUPT_AT["seed"] == seed:
        raise Interrupted("interrupted")
    return {"returns": [config["a"] * seed + i for i in range(3)], "seed": seed}


def counting_train(config: dict, seed: int) -> dict:
    CALLS.append((config["a"], seed))
    return fake_train(config, seed)


def record_train(config: dict, seed: int) -> TrainResult:
    """A cheap job that returns a record, as the trainers do."""
    CALLS.append((config["a"], seed))
    returns = [float(config["a"] * seed + i) for i in range(3)]
    return TrainResult(steps=30, seconds=0.5, returns=returns, lengths=[10, 10, 10], test_returns=[1.0, 2.0],
                       extras={"seed": seed})


def test_results_grid_and_cache_files(tmp_path: Path):
    res = run(fake_train, [{"a": 1}, {"a": 2}], seeds=[0, 1, 2], root=tmp_path, n_jobs=1, progress=False)
    assert [[r["seed"] for r in row] for row in res] == [[0, 1, 2]] * 2
    assert res[1][2]["returns"] == [4, 5, 6]
    files = sorted((tmp_path / "runs").glob("*.json"))
    assert len(files) == 6
    blob = json.loads(files[0].read_text())
    assert {"job", "result", "checksum"} <= blob.keys()


def test_second_run_reads_the_cache(tmp_path: Path):
    CALLS.clear()
    run(counting_train, [{"a": 1}], seeds=[0, 1], root=tmp_path, n_jobs=1, progress=False)
    assert len(CALLS) == 2
    again = run(counting_train, [{"a": 1}], seeds=[0, 1], root=tmp_path, n_jobs=1, progress=False)
    assert len(CALLS) == 2 and again[0][1]["seed"] == 1


def test_key_depends_on_config_seed_and_function():
    j = Job(fake_train, {"a": 1}, 0)
    assert j.key() == Job(fake_train, {"a": 1}, 0).key()
    assert j.key() != Job(fake_train, {"a": 2}, 0).key()
    assert j.key() != Job(fake_train, {"a": 1}, 1).key()
    assert j.key() != Job(counting_train, {"a": 1}, 0).key()


def test_interrupted_sweep_resumes_with_only_the_unfinished_jobs(tmp_path: Path):
    CALLS.clear()
    cfg = {"a": 3}
    INTERRUPT_AT["seed"] = 2
    try:
        with pytest.raises(Interrupted):
            run(counting_train, [cfg], seeds=[0, 1, 2, 3], root=tmp_path, n_jobs=1, progress=False)
    finally:
        INTERRUPT_AT["seed"] = None
    assert CALLS == [(3, 0), (3, 1), (3, 2)]  # seed 2 was interrupted, seed 3 never started
    assert len(list((tmp_path / "runs").glob("*.json"))) == 2
    assert not list((tmp_path / "runs").glob(".tmp-*"))  # no half-written file left
    CALLS.clear()
    res = run(counting_train, [cfg], seeds=[0, 1, 2, 3], root=tmp_path, n_jobs=1, progress=False)
    assert CALLS == [(3, 2), (3, 3)]  # only the unfinished jobs
    assert [r["seed"] for r in res[0]] == [0, 1, 2, 3]


@pytest.mark.parametrize(
    "damage",
    [
        lambda t: t[: len(t) // 2],  # truncated
        lambda t: t.replace('"returns": [0', '"returns": [7', 1),  # edited: checksum mismatch
        lambda t: "not json at all",
        lambda t: json.dumps({"hello": 1}),
        lambda t: "",
    ],
)
def test_damaged_cache_file_is_recomputed_never_used(tmp_path: Path, damage):
    CALLS.clear()
    run(counting_train, [{"a": 0}], seeds=[5], root=tmp_path, n_jobs=1, progress=False)
    path = next((tmp_path / "runs").glob("*.json"))
    good = path.read_text()
    path.write_text(damage(good))
    with pytest.warns(UserWarning, match="damaged cache"):
        res = run(counting_train, [{"a": 0}], seeds=[5], root=tmp_path, n_jobs=1, progress=False)
    assert res[0][0]["returns"] == [0, 1, 2]
    assert len(CALLS) == 2
    assert json.loads(path.read_text()) == json.loads(good)  # rewritten whole


def test_load_rejects_a_file_of_another_job(tmp_path: Path):
    a, b = Job(fake_train, {"a": 1}, 0), Job(fake_train, {"a": 1}, 1)
    p = cache_path(a, "x", tmp_path)
    store(p, a, fake_train({"a": 1}, 0))
    assert load(p, a)["seed"] == 0
    with pytest.raises(DamagedCache, match="another job"):
        load(p, b)


def test_pickle_free_plain_data_only(tmp_path: Path):
    with pytest.raises(TypeError, match="plain data"):
        store(tmp_path / "a.json", Job(fake_train, {"a": 1}, 0), {"x": object()})


def test_parallel_runs_give_the_same_results_as_inline(tmp_path: Path):
    from helpers.reinforce import ReinforceConfig, train

    cfg = ReinforceConfig(episodes=8, test_episodes=2)
    par = run(train, [cfg], seeds=[0, 1], root=tmp_path, n_jobs=2, progress=False, parse=TrainResult.from_dict)
    inline = train(cfg, 1)
    assert (par[0][1].returns, par[0][1].test_returns) == (inline.returns, inline.test_returns)


def test_a_record_is_stored_as_plain_data_and_parsed_back_computed_or_cached(tmp_path: Path):
    """A job may return a TrainResult: the cache holds its to_dict(), and parse gives the record back either way."""
    want = [[record_train({"a": 2}, 0), record_train({"a": 2}, 1)]]
    CALLS.clear()
    fresh = run(record_train, [{"a": 2}], seeds=[0, 1], root=tmp_path, n_jobs=1, progress=False,
                parse=TrainResult.from_dict)
    cached = run(record_train, [{"a": 2}], seeds=[0, 1], root=tmp_path, n_jobs=1, progress=False,
                 parse=TrainResult.from_dict)
    assert len(CALLS) == 2 and fresh == cached == want and isinstance(cached[0][0], TrainResult)
    blob = json.loads(next((tmp_path / "runs").glob("*.json")).read_text())
    assert blob["result"]["extras"] == {"seed": blob["job"]["seed"]}
    plain = run(record_train, [{"a": 2}], seeds=[0], root=tmp_path, n_jobs=1, progress=False)
    assert plain[0][0] == want[0][0].to_dict()  # no parse: the plain data


def test_mean_and_spread():
    assert mean_and_spread([1.0, 3.0]) == (2.0, pytest.approx(2**0.5))
    assert mean_and_spread([4.0]) == (4.0, 0.0)


def where_and_draws(config: dict, seed: int) -> dict:
    """Which process ran the job, and what it drew after seeding the global generators (as the trainers do)."""
    import os
    import random

    import numpy as np
    import torch

    torch.manual_seed(seed)
    np.random.seed(seed)
    random.seed(seed)
    torch.set_num_threads(1)
    return {"pid": os.getpid(), "draw": float(torch.rand(()))}


@pytest.mark.parametrize(("mode", "in_process"), [("fast", True), ("full", False)])
def test_fast_mode_runs_jobs_in_this_process_and_full_mode_in_workers(mode, in_process, tmp_path, monkeypatch):
    import os

    monkeypatch.setenv("PG_MODE", mode)
    res = run(where_and_draws, [{"a": 0}], seeds=[0, 1], root=tmp_path, cache=False, progress=False)
    assert [r["pid"] == os.getpid() for r in res[0]] == [in_process] * 2


def threads_of_the_job(config: dict, seed: int) -> dict:
    """The threads the job was given: torch's, and the BLAS/OpenMP limits of its process (it sets none itself)."""
    import os

    import torch

    return {"pid": os.getpid(), "torch": torch.get_num_threads(),
            **{var: os.environ.get(var) for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")}}


@pytest.mark.parametrize("mode", ["fast", "full"])
def test_every_job_runs_with_one_torch_thread_and_workers_with_one_blas_thread(mode, tmp_path, monkeypatch):
    """Two runs side by side on two cores must not each start a thread per core (SB3's SAC slows down then)."""
    import os

    monkeypatch.setenv("PG_MODE", mode)
    res = run(threads_of_the_job, [{"a": 0}], seeds=[0, 1, 2], root=tmp_path, cache=False, progress=False)
    assert [r["torch"] for r in res[0]] == [1, 1, 1]
    for r in res[0]:
        if r["pid"] != os.getpid() and (os.cpu_count() or 1) > 1:  # a worker process of several
            assert (r["OMP_NUM_THREADS"], r["OPENBLAS_NUM_THREADS"]) == ("1", "1"), r


def test_a_job_in_this_process_leaves_the_global_generators_and_threads_as_they_were(tmp_path, monkeypatch):
    import random

    import numpy as np
    import torch

    monkeypatch.setenv("PG_MODE", "fast")
    threads = torch.get_num_threads()
    torch.set_num_threads(2)  # the job sets 1
    torch.manual_seed(123)
    np.random.seed(123)
    random.seed(123)
    expected = float(torch.rand(())), float(np.random.rand()), random.random()
    torch.manual_seed(123)
    np.random.seed(123)
    random.seed(123)
    run(where_and_draws, [{"a": 0}], seeds=[0, 1], root=tmp_path, cache=False, progress=False)
    got = float(torch.rand(())), float(np.random.rand()), random.random()
    left, _ = torch.get_num_threads(), torch.set_num_threads(threads)
    assert got == expected
    assert left == 2


RACE_ROOT: dict = {}


def raced_train(config: dict, seed: int) -> dict:
    """A job that another process finishes first: its file appears while this one computes."""
    other = {"returns": [-1.0], "seed": seed}
    store(cache_path(Job(raced_train, config, seed), "runs", RACE_ROOT["root"]), Job(raced_train, config, seed), other)
    return {"returns": [float(seed)], "seed": seed}


def test_the_first_result_stored_wins_and_every_caller_gets_it(tmp_path: Path):
    RACE_ROOT["root"] = tmp_path
    res = run(raced_train, [{"a": 0}], seeds=[3], root=tmp_path, n_jobs=1, progress=False)
    assert res[0][0]["returns"] == [-1.0], "the caller should get the result already stored, not its own"
    path = cache_path(Job(raced_train, {"a": 0}, 3), "runs", tmp_path)
    assert load(path, Job(raced_train, {"a": 0}, 3))["returns"] == [-1.0]
    assert not list(tmp_path.rglob(".tmp-*")), "a temporary file was left behind"


def test_store_replaces_by_default_and_keeps_a_sound_file_when_asked(tmp_path: Path):
    job = Job(fake_train, {"a": 1}, 0)
    p = cache_path(job, "x", tmp_path)
    assert store(p, job, {"v": 1}) == {"v": 1}
    assert store(p, job, {"v": 2}, replace=False) == {"v": 1}
    assert load(p, job) == {"v": 1}
    p.write_text("{not json")
    assert store(p, job, {"v": 3}, replace=False) == {"v": 3}, "a damaged file is not kept"
    assert store(p, job, {"v": 4}) == {"v": 4} and load(p, job) == {"v": 4}


START_WITH_SEED_0: dict = {}


def starting_train(config: dict, seed: int) -> dict:
    """``counting_train`` that calls ``START_WITH_SEED_0["then"]()`` as seed 0 starts."""
    if seed == 0:
        START_WITH_SEED_0.pop("then")()
    return counting_train(config, seed)


def test_a_run_another_process_is_computing_is_waited_for_not_computed(tmp_path: Path, capsys):
    import os
    import socket
    import threading

    job = Job(starting_train, {"a": 7}, 1)
    path = cache_path(job, "runs", tmp_path)
    path.parent.mkdir(parents=True)
    path.with_suffix(".lock").write_text(f"{socket.gethostname()} {os.getpid()}")  # a live process's claim

    def the_other_process() -> None:
        store(path, job, {"returns": [42], "seed": 1})
        path.with_suffix(".lock").unlink()

    CALLS.clear()
    timer = threading.Timer(0.3, the_other_process)
    START_WITH_SEED_0["then"] = timer.start  # the other process finishes 0.3 s after seed 0 starts here
    res = run(starting_train, [{"a": 7}], seeds=[0, 1], root=tmp_path, n_jobs=1, progress=False)
    timer.join()
    assert res[0][1]["returns"] == [42] and CALLS == [(7, 0)], "seed 1 should have been read, not computed"
    assert "waiting for 1 runs another process is computing" in capsys.readouterr().err
    assert not list(tmp_path.rglob("*.lock")), "a claim was left behind"


def test_the_claim_of_a_process_that_died_is_taken_over(tmp_path: Path):
    import socket
    import subprocess
    import sys

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    job = Job(counting_train, {"a": 8}, 0)
    lock = cache_path(job, "runs", tmp_path).with_suffix(".lock")
    lock.parent.mkdir(parents=True)
    lock.write_text(f"{socket.gethostname()} {dead.stdout.strip()}")
    CALLS.clear()
    res = run(counting_train, [{"a": 8}], seeds=[0], root=tmp_path, n_jobs=1, progress=False)
    assert CALLS == [(8, 0)] and res[0][0]["seed"] == 0 and not lock.exists()


SHARED: dict = {}


def sharing_train(config: dict, seed: int) -> dict:
    """Seed 0 sees which of the sweep's jobs are claimed while it runs, and finishes seed 1 as another process
    would (its file appears); seed 2 is computed here."""
    CALLS.append((config["a"], seed))
    root = SHARED["root"]
    if seed == 0:
        SHARED["locks"] = sorted(p.name for p in root.rglob("*.lock"))
        other = Job(sharing_train, config, 1)
        store(cache_path(other, "runs", root), other, {"returns": [-1.0], "seed": 1})
    return fake_train(config, seed)


def test_in_this_process_each_job_is_claimed_as_it_starts_and_one_finished_meanwhile_is_read(tmp_path: Path):
    SHARED["root"] = tmp_path
    CALLS.clear()
    res = run(sharing_train, [{"a": 3}], seeds=[0, 1, 2], root=tmp_path, n_jobs=1, progress=False)
    first = cache_path(Job(sharing_train, {"a": 3}, 0), "runs", tmp_path).with_suffix(".lock").name
    assert SHARED["locks"] == [first], "only the running job is claimed: another process may take the others"
    assert CALLS == [(3, 0), (3, 2)], "seed 1, stored by another process meanwhile, is read, not computed"
    assert res[0][1]["returns"] == [-1.0]
    assert not list(tmp_path.rglob("*.lock")), "a claim was left behind"
