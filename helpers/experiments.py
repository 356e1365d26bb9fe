"""The multi-seed runner: (config, seed) jobs across cores, cached on disk as JSON.

* Jobs run through joblib (``n_jobs`` processes; ``backend`` can be any joblib
  backend, so a Ray or Dask cluster can take over, see the README), with a
  progress bar over finished jobs. By default, full mode uses every core and
  fast mode runs the jobs one after another in this process: a fast-mode job
  takes less time than starting a worker process (which imports torch). Each
  job runs with one torch thread, and each worker process with one BLAS and
  OpenMP thread (joblib's loky backend sets ``OMP_NUM_THREADS`` and
  ``OPENBLAS_NUM_THREADS`` to cores // workers): two runs side by side on two
  cores then do not fight over them, which matters most for SB3's SAC, whose
  many small updates a second thread only slows down. A job
  run in this process leaves its global state as it found it (the random
  generators of torch, numpy and ``random``, torch's thread count), so a
  notebook's later cells do not depend on whether a study was cached.
* Runs of REINFORCE's ``train`` whose configs ``helpers.side_by_side`` supports (notebook 02's: the Gaussian
  policy with a fixed sigma, no wrappers) are computed up to ``SIDE_BY_SIDE`` at a time in one process, side by
  side (``train_many``): every number as ``train`` gives it (tested bit for bit), in less time. Their
  ``seconds`` are then each run's share of the group's training seconds.
* Each result is cached in its own file ``<cache>/<name>/<key>.json``, where
  the key is the SHA-256 of the job's full description (the function's name,
  the config as plain data, the seed and ``CACHE_VERSION``). Files are written
  atomically (a temporary file, then ``os.replace``), by the worker that
  computed them, so an interrupted sweep keeps every finished job and resumes
  with the rest. When two processes compute the same job at once (two
  notebooks, the test suite's workers), the first file written wins: the
  second process drops its own result and returns the stored one, so whatever
  reads the cache later sees the numbers its first reader saw. Before it
  computes a job, a process claims it (a ``.lock`` file beside the result; in
  this process, each job just before it starts, so that two processes share a
  sweep; through joblib, all of a sweep's at once); a
  job claimed by another live process of the machine is waited for and read
  instead of computed twice, and the claim of a process that died is taken over.
* A cache file is trusted only if it parses, names the same job, and its
  checksum matches its result; otherwise it is reported, recomputed and
  overwritten, never plotted. Plain data only: never pickle.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import random
import socket
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Collection, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar, overload

from joblib import Parallel, delayed
from tqdm.auto import tqdm

from helpers.config import budget, cache_dir

CACHE_VERSION = 3
"""Bump to invalidate every cached result (e.g. after a change of the trainers). 2: ``helpers.results.TrainResult``.
3: env seeds from ``helpers.seeds`` (evaluation, probe and SB3 env-copy seeds changed, the keys did not)."""

SIDE_BY_SIDE = 16
"""At most this many of a sweep's runs are computed together when ``helpers.side_by_side`` can (REINFORCE's
``train`` on the configs it supports: the same numbers, faster; module docstring); 1 computes every run alone."""

DEFAULT_JOBS: int | None = None
"""The ``n_jobs`` of a :func:`run` that passes none: None is every core in full mode and this process in fast mode;
1 computes in this process, one job at a time (``python -m helpers.report`` sets it: each of its processes
computes its own share, see its docstring)."""

JobFn = Callable[..., Any]
"""``fn(config, seed)``: a dict of plain data, or a record with ``to_dict()`` (a ``helpers.results.TrainResult``)."""

T = TypeVar("T")

SEEN: dict[str, set[str]] = {"computed": set(), "cached": set()}
"""Keys of the jobs :func:`run` computed, and read from a cache it did not write, in this process."""


def counts(others: Collection[str] = ()) -> dict[str, int]:
    """How many different jobs this process computed, and how many it only read from the cache; ``others``, the
    keys of the jobs other processes computed for it (the report's, ``helpers.report.Assistants``), count as
    computed, not as read."""
    computed = SEEN["computed"] | set(others)
    return {"computed": len(computed), "cached": len(SEEN["cached"] - computed)}


@dataclass(frozen=True)
class Job:
    """One run: ``fn(config, seed)``; ``fn`` must be importable (module-level)."""

    fn: JobFn
    config: Any
    seed: int

    def description(self) -> dict[str, Any]:
        cfg = self.config.to_dict() if hasattr(self.config, "to_dict") else self.config
        return {
            "fn": f"{self.fn.__module__}:{self.fn.__qualname__}",
            "config": cfg,
            "seed": self.seed,
            "version": CACHE_VERSION,
        }

    def key(self) -> str:
        return hashlib.sha256(_canonical(self.description()).encode()).hexdigest()[:24]


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True, default=_jsonable)


def _jsonable(obj: Any) -> Any:
    if hasattr(obj, "to_dict"):
        return obj.to_dict()
    if hasattr(obj, "tolist"):
        return obj.tolist()
    if isinstance(obj, tuple):
        return list(obj)
    raise TypeError(f"cannot store a {type(obj).__name__} in the cache (plain data only)")


def _checksum(result: Any) -> str:
    return hashlib.sha256(_canonical(result).encode()).hexdigest()


class DamagedCache(ValueError):
    """A cache file that cannot be trusted."""


def cache_path(job: Job, name: str, root: Path | None = None) -> Path:
    return (root or cache_dir()) / name / f"{job.key()}.json"


def load(path: Path, job: Job) -> dict[str, Any]:
    """The cached result of ``job`` at ``path``; ``DamagedCache`` if it is not sound."""
    try:
        blob = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DamagedCache(f"{path.name}: not readable JSON ({exc})") from exc
    if not isinstance(blob, dict) or not {"job", "result", "checksum"} <= blob.keys():
        raise DamagedCache(f"{path.name}: missing fields")
    if blob["job"] != json.loads(_canonical(job.description())):
        raise DamagedCache(f"{path.name}: describes another job")
    if _checksum(blob["result"]) != blob["checksum"]:
        raise DamagedCache(f"{path.name}: checksum mismatch (edited or truncated)")
    return blob["result"]


def store(path: Path, job: Job, result: Any, replace: bool = True) -> dict[str, Any]:
    """Write ``result`` atomically (a reader sees no file or a whole one); return the plain result now stored.

    With ``replace=False`` a sound file already there (another process finished
    the same job first) is kept, and its result returned instead of ``result``.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    plain = json.loads(_canonical(result))
    blob = {"job": json.loads(_canonical(job.description())), "result": plain, "checksum": _checksum(plain)}
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".json")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(blob, f, allow_nan=True)
            f.flush()
            os.fsync(f.fileno())
        if not replace:
            try:
                os.link(tmp, path)  # atomic, and fails if the file exists
                return plain
            except FileExistsError:
                try:
                    return load(path, job)
                except DamagedCache:
                    pass  # not sound: replaced below
            except OSError:
                pass  # no hard links on this file system: replace
        os.replace(tmp, path)
        return plain
    finally:
        Path(tmp).unlink(missing_ok=True)


@contextlib.contextmanager
def isolated() -> Iterator[None]:
    """Restore the global random generators (torch, numpy, ``random``) and torch's threads on exit."""
    import numpy as np
    import torch

    states = torch.random.get_rng_state(), np.random.get_state(), random.getstate(), torch.get_num_threads()
    try:
        yield
    finally:
        torch.random.set_rng_state(states[0])
        np.random.set_state(states[1])
        random.setstate(states[2])
        torch.set_num_threads(states[3])


def _run_and_store(job: Job, path: Path | None, replace: bool) -> dict[str, Any]:
    """The job's result as the plain data a cache file holds (stored there too, if ``path``)."""
    import torch

    with isolated():
        torch.set_num_threads(1)  # one thread per job, whatever the backend (module docstring)
        result = job.fn(job.config, job.seed)
    return store(path, job, result, replace) if path is not None else json.loads(_canonical(result))


def claim(path: Path) -> bool:
    """Take the job whose result goes to ``path``: False if a live process of this machine is computing it.

    The claim is the file ``<key>.lock`` beside the result (this machine's name and the process id), made
    atomically; a claim whose process has died (an interrupted run) is taken over.
    """
    lock = path.with_suffix(".lock")
    lock.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            if _claimed(lock):
                return False
            lock.unlink(missing_ok=True)
            continue
        with os.fdopen(fd, "w") as f:
            f.write(f"{socket.gethostname()} {os.getpid()}")
        return True
    return False


def _claimed(lock: Path) -> bool:
    """Whether the process that wrote ``lock`` may still be computing (True when this machine cannot tell)."""
    try:
        host, pid = lock.read_text().split()
    except FileNotFoundError:
        return False
    except (OSError, ValueError):  # being written this instant, or cut short: old means cut short
        try:
            return time.time() - lock.stat().st_mtime < 10
        except FileNotFoundError:
            return False
    if host != socket.gethostname():
        return True
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    return True


def release(path: Path) -> None:
    """Drop the claim of ``claim(path)``."""
    path.with_suffix(".lock").unlink(missing_ok=True)


@overload
def run(fn: JobFn, configs: Sequence[Any] | Any, seeds: Sequence[int], name: str = ..., n_jobs: int | None = ...,
        backend: str | None = ..., cache: bool = ..., root: Path | None = ..., progress: bool = ..., *,
        parse: Callable[[dict[str, Any]], T]) -> list[list[T]]: ...


@overload
def run(fn: JobFn, configs: Sequence[Any] | Any, seeds: Sequence[int], name: str = ..., n_jobs: int | None = ...,
        backend: str | None = ..., cache: bool = ..., root: Path | None = ..., progress: bool = ..., *,
        parse: None = ...) -> list[list[dict[str, Any]]]: ...


def run(
    fn: JobFn,
    configs: Sequence[Any] | Any,
    seeds: Sequence[int],
    name: str = "runs",
    n_jobs: int | None = None,
    backend: str | None = None,
    cache: bool = True,
    root: Path | None = None,
    progress: bool = True,
    parse: Callable[[dict[str, Any]], T] | None = None,
) -> list[list[T]] | list[list[dict[str, Any]]]:
    """Run ``fn(config, seed)`` for every config and seed; results[i][j] is config i, seed j.

    Cached results are loaded, damaged ones recomputed, missing ones computed
    in parallel. A missing one that another process of this machine is
    computing (``claim``) is waited for and read, not computed twice.
    ``configs`` may be a single config (then the outer list has one element).
    ``n_jobs`` is joblib's; None means ``DEFAULT_JOBS`` (unless set: every core in full mode, this process
    in fast mode; module docstring); 1 computes in this process (``_run_here``). Every result, computed or
    cached, is the plain data of the cache file; ``parse`` turns each into what the caller
    reads (the studies pass ``TrainResult.from_dict``).
    """
    single = not isinstance(configs, (list, tuple))
    configs = [configs] if single else list(configs)
    jobs = [Job(fn, c, int(s)) for c in configs for s in seeds]
    paths = [cache_path(job, name, root) if cache else None for job in jobs]
    results, damaged = _cached(jobs, paths)
    bar = tqdm(total=len(jobs), initial=len(results), desc=name, disable=not progress)
    n_jobs = DEFAULT_JOBS if n_jobs is None else n_jobs
    workers = budget(fast=1, full=-1) if n_jobs is None else n_jobs
    while len(results) < len(jobs):
        todo = [i for i in range(len(jobs)) if i not in results]
        if workers == 1:
            _run_here(jobs, paths, _tasks(jobs, todo, SIDE_BY_SIDE), damaged, results, name, bar)
        else:
            per_task = max(1, min(SIDE_BY_SIDE, -(-len(todo) // (workers if workers > 0 else os.cpu_count() or 1))))
            _run_parallel(jobs, paths, _tasks(jobs, todo, per_task), damaged, results, name, bar, workers, backend)
        theirs = [i for i in todo if i not in results]
        if theirs:
            print(f"{name}: waiting for {len(theirs)} runs another process is computing", file=sys.stderr, flush=True)
            results.update(_wait_for(jobs, paths, theirs))
            bar.update(len(results) - bar.n)
    bar.close()
    SEEN["cached"].update(f"{name}/{jobs[i].key()}" for i in results)
    n = len(seeds)
    grid = [[results[k * n + j] for j in range(n)] for k in range(len(configs))]
    return grid if parse is None else [[parse(r) for r in row] for row in grid]


def _run_here(jobs: list[Job], paths: list[Path | None], tasks: list[list[int]], damaged: set[int],
              results: dict[int, dict[str, Any]], name: str, bar: Any) -> None:
    """Compute ``tasks`` (lists of job indices, ``_tasks``) in this process, one task at a time, each task's jobs
    claimed just before it starts.

    Claiming one task at a time lets other processes computing the same sweep (another notebook, the report's
    second process) take the jobs this one has not reached: they share the sweep instead of one waiting for the
    other. A job whose result appeared after the sweep started (another process finished it) is read, not
    recomputed; one another process holds is left for the caller to wait for.
    """
    for task in tasks:
        mine = [i for i in task if (path := paths[i]) is None or claim(path)]
        try:
            for i in mine:
                path = paths[i]
                if path is not None and path.exists() and i not in damaged:
                    try:
                        results[i] = load(path, jobs[i])
                        bar.update(1)
                    except DamagedCache:
                        damaged.add(i)
            compute = [i for i in mine if i not in results]
            SEEN["computed"].update(f"{name}/{jobs[i].key()}" for i in compute)
            if len(compute) == 1:
                results[compute[0]] = _run_and_store(jobs[compute[0]], paths[compute[0]], compute[0] in damaged)
            elif compute:
                outs = _run_side_by_side([jobs[i] for i in compute], [paths[i] for i in compute],
                                         [i in damaged for i in compute])
                results.update(zip(compute, outs, strict=True))
            bar.update(len(compute))
        finally:
            for i in mine:
                if (path := paths[i]) is not None:
                    release(path)


def _run_parallel(jobs: list[Job], paths: list[Path | None], tasks: list[list[int]], damaged: set[int],
                  results: dict[int, dict[str, Any]], name: str, bar: Any, workers: int, backend: str | None) -> None:
    """Compute the jobs of ``tasks`` that no other process holds through joblib, one task per call, all claimed
    first."""
    mine = [[i for i in task if (path := paths[i]) is None or claim(path)] for task in tasks]
    mine = [task for task in mine if task]
    SEEN["computed"].update(f"{name}/{jobs[i].key()}" for task in mine for i in task)

    def call(task: list[int]) -> Any:
        if len(task) == 1:
            return delayed(_run_and_store)(jobs[task[0]], paths[task[0]], task[0] in damaged)
        return delayed(_run_side_by_side)([jobs[i] for i in task], [paths[i] for i in task],
                                          [i in damaged for i in task])

    try:
        parallel = Parallel(n_jobs=1 if len(mine) == 1 else workers, backend=backend, return_as="generator")
        for task, out in zip(mine, parallel(call(task) for task in mine), strict=True):
            results.update(zip(task, [out] if len(task) == 1 else out, strict=True))
            bar.update(len(task))
    finally:
        for task in mine:
            for i in task:
                if (path := paths[i]) is not None:
                    release(path)


def _side_by_side(job: Job) -> tuple[Any, ...] | None:
    """The key of the jobs this job can be computed with side by side (``helpers.side_by_side``: REINFORCE's
    ``train`` on a config it supports, the same numbers), or None."""
    from helpers import reinforce, side_by_side  # on first use: importing this module imports no torch

    if job.fn is reinforce.train and side_by_side.supports(job.config):
        return side_by_side.batch_key(job.config)
    return None


def _tasks(jobs: list[Job], todo: list[int], per_task: int) -> list[list[int]]:
    """``todo`` in tasks: the jobs that can be computed side by side (``_side_by_side``) in groups of at most
    ``per_task``, each group where its first job was; every other job alone."""
    tasks: list[list[int]] = []
    open_: dict[tuple[Any, ...], list[int]] = {}
    for i in todo:
        key = _side_by_side(jobs[i]) if per_task > 1 else None
        if key is None:
            tasks.append([i])
            continue
        task = open_.get(key)
        if task is None or len(task) >= per_task:
            task = open_[key] = []
            tasks.append(task)
        task.append(i)
    return tasks


def _run_side_by_side(jobs: list[Job], paths: list[Path | None], replace: list[bool]) -> list[dict[str, Any]]:
    """``_run_and_store`` for jobs computed together by ``helpers.side_by_side.train_many`` (``_tasks``)."""
    import torch

    from helpers import side_by_side

    with isolated():
        torch.set_num_threads(1)
        outs = side_by_side.train_many([(job.config, job.seed) for job in jobs])
    return [store(path, job, out, again) if path is not None else json.loads(_canonical(out))
            for job, path, out, again in zip(jobs, paths, outs, replace, strict=True)]


def _cached(jobs: list[Job], paths: list[Path | None]) -> tuple[dict[int, dict[str, Any]], set[int]]:
    """The results already in the cache, by job index, and the indices of damaged files."""
    results: dict[int, dict[str, Any]] = {}
    damaged: set[int] = set()
    for i, (job, path) in enumerate(zip(jobs, paths, strict=True)):
        if path is not None and path.exists():
            try:
                results[i] = load(path, job)
            except DamagedCache as exc:
                warnings.warn(f"recomputing a damaged cache file: {exc}", stacklevel=3)
                damaged.add(i)
    return results, damaged


def _wait_for(jobs: list[Job], paths: list[Path | None], waiting: list[int]) -> dict[int, dict[str, Any]]:
    """The results of the jobs another process claimed, as they arrive; those it gave up are left to the caller."""
    got: dict[int, dict[str, Any]] = {}
    while waiting:
        for i in list(waiting):
            path = paths[i]
            assert path is not None
            if path.exists():
                try:
                    got[i] = load(path, jobs[i])
                except DamagedCache:
                    pass  # the caller computes it
                waiting.remove(i)
            elif not _claimed(path.with_suffix(".lock")) and not path.exists():
                waiting.remove(i)  # its process stopped without a result: the caller computes it
        time.sleep(0.05)
    return got


def mean_and_spread(values: Collection[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for one value)."""
    vals = [float(v) for v in values]
    m = sum(vals) / len(vals)
    s = math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1)) if len(vals) > 1 else 0.0
    return m, s
