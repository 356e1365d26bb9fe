"""The seed streams, in one place: which integer seeds run ``s``'s i-th episode (or env copy) of each kind.

Every seed an env is reset with comes from here, so that no two kinds of
episode, and no two run seeds, ever share one:

============  =====================================  ==================  ============================
stream        seed of (run seed s, index i)          range               what it seeds
============  =====================================  ==================  ============================
training      s + 100 i                              0 - 99 999          the training env (i = 0);
                                                                         copy i of a vectorised one
test          100 000 + 1000 s + i                   100 000 - 199 999   episode i of the final test
evaluation    200 000 + 1000 s + i                   200 000 - 299 999   the evaluations during
                                                                         training (env copy i)
probe         300 000 + 1000 s + i                   300 000 - 399 999   episode i of the extra
                                                                         episodes a study runs on a
                                                                         policy (e.g. notebook 04's
                                                                         log ratios)
============  =====================================  ==================  ============================

with ``0 <= s < 100`` (``SEEDS``) and ``0 <= i < 1000`` (``INDICES``); anything
else raises a ``ValueError``, since past those bounds two streams (or two run
seeds) would overlap. A run seed's training seed is the seed itself, and its
test episodes are ``100 000 + 1000 s + i``. The streams seed
``env.reset``; the run's own generators (torch, numpy) are seeded with ``s`` by
the trainers. An env seeded once whose stream then runs on (an evaluation env,
as SB3's ``EvalCallback`` has it) uses index 0 of its stream, or index i for
its i-th copy.

    >>> from helpers import seeds
    >>> seeds.test(3), seeds.test(3, 99), seeds.training(2, copy=1), seeds.evaluation(0), seeds.probe(1, 5)
    (103000, 103099, 102, 200000, 301005)
"""

from __future__ import annotations

import numbers

SEEDS = 100
"""Run seeds are 0, 1, ..., ``SEEDS - 1``."""
INDICES = 1000
"""Indices (episodes, env copies) of each stream are 0, 1, ..., ``INDICES - 1`` per run seed."""

STREAMS: dict[str, int] = {"test": 100_000, "evaluation": 200_000, "probe": 300_000}
"""The offset of each stream laid out as ``offset + INDICES * s + i`` (training is ``s + SEEDS * i``, below them)."""


def _check(name: str, value: object, bound: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer in [0, {bound}), got {value!r}")
    number = int(value)
    if not 0 <= number < bound:
        raise ValueError(f"{name} must be in [0, {bound}) so that no two seed streams overlap, got {value}")
    return number


def seed_of(stream: str, seed: int, i: int = 0) -> int:
    """The env seed of index ``i`` of ``stream`` ("training", "test", "evaluation", "probe") for run seed ``seed``."""
    s, i = _check("seed", seed, SEEDS), _check("index", i, INDICES)
    if stream == "training":
        return s + SEEDS * i
    if stream not in STREAMS:
        raise ValueError(f"unknown seed stream {stream!r}: one of {['training', *STREAMS]}")
    return STREAMS[stream] + INDICES * s + i


def training(seed: int, copy: int = 0) -> int:
    """The training env's seed (``copy`` 0: the run seed itself), or that of copy ``copy`` of a vectorised env."""
    return seed_of("training", seed, copy)


def test(seed: int, i: int = 0) -> int:
    """Episode ``i`` of the final test of run ``seed``: ``100 000 + 1000 seed + i``."""
    return seed_of("test", seed, i)


test.__test__ = False  # type: ignore[attr-defined]  # not a pytest test, whoever imports it


def evaluation(seed: int, i: int = 0) -> int:
    """The evaluation env (copy ``i``) of run ``seed``, seeded once during training: ``200 000 + 1000 seed + i``."""
    return seed_of("evaluation", seed, i)


def probe(seed: int, i: int = 0) -> int:
    """Episode ``i`` of a study's extra episodes on a policy of run ``seed``: ``300 000 + 1000 seed + i``."""
    return seed_of("probe", seed, i)


def first(stream: str, seed: int, n: int) -> list[int]:
    """The seeds of indices 0, ..., n - 1 of ``stream`` for run ``seed`` (``n`` at most ``INDICES``)."""
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or not 0 <= n <= INDICES:
        raise ValueError(f"n must be an integer in [0, {INDICES}] (indices of one stream), got {n!r}")
    seed_of(stream, seed)  # checks the stream and the seed, also for n = 0
    return [seed_of(stream, seed, i) for i in range(n)]
