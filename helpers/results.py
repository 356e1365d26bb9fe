"""What every trainer returns: :class:`TrainResult`, plain data with ``to_dict``/``from_dict`` for a JSON cache.

``helpers.reinforce.train``, ``helpers.actor_critic.train`` and
``helpers.sb3.train`` all return one, with the same names for the same things:

=================  =============================================================
``steps``          env steps trained
``seconds``        wall-clock seconds of training, evaluation excluded
``returns``        undiscounted return of each training episode (the course's 'reward')
``lengths``        length of each training episode (steps)
``evaluations``    the curve of the periodic evaluation during training
                   (:class:`Evaluations`), or None if the trainer evaluated only at the end
``test_returns``   returns of the final deterministic test episodes (the course's test)
``extras``         what only one trainer records, by name (e.g. ``grad_norms``,
                   ``critic_losses``, ``sigmas``, ``entropy``, ``clip_fraction``,
                   ``stop_reason``); each trainer's docstring lists its own
=================  =============================================================
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np


def _check_keys(cls: type, data: Any) -> None:
    """A ``ValueError`` unless ``data`` is a dict with exactly the fields of the dataclass ``cls``."""
    if not isinstance(data, dict):
        raise ValueError(f"{cls.__name__}.from_dict needs a dict, got {type(data).__name__}")
    names = {f.name for f in dataclasses.fields(cls)}
    missing, unknown = sorted(names - set(data)), sorted(set(data) - names)
    if missing or unknown:
        raise ValueError(f"not a {cls.__name__} dict: missing {missing}, unknown {unknown}")


@dataclass
class Evaluations:
    """The periodic evaluation of the deterministic policy during training, one entry per evaluation.

    Written by ``helpers.evaluation.Evaluator``: the first point before training
    (or after the first update), the last where training ended.
    """

    steps: list[int] = field(default_factory=list)
    """Env steps done at each evaluation."""
    seconds: list[float] = field(default_factory=list)
    """Training seconds at each evaluation (evaluation time excluded)."""
    mean: list[float] = field(default_factory=list)
    """Mean return of the deterministic policy's episodes at each evaluation."""
    std: list[float] = field(default_factory=list)
    """Standard deviation of those returns (numpy's, ddof = 0)."""
    solved_step: int | None = None
    """Env steps at the first evaluation whose mean reached the target, or None."""
    solved_seconds: float | None = None
    """Training seconds at that evaluation, or None."""

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Evaluations:
        """The inverse of :meth:`to_dict`; missing or unknown keys, or lists of different lengths, raise."""
        _check_keys(cls, data)
        ev = cls(**data)
        if len({len(ev.steps), len(ev.seconds), len(ev.mean), len(ev.std)}) != 1:
            raise ValueError("not an Evaluations dict: curve lists of different lengths")
        return ev


@dataclass
class TrainResult:
    """One training run: its size, its training episodes, its evaluation curve and its test (module docstring)."""

    steps: int
    """Env steps trained."""
    seconds: float
    """Wall-clock seconds of training, evaluation excluded."""
    returns: list[float] = field(default_factory=list)
    """Undiscounted return of each training episode (the behaviour policy, exploration included)."""
    lengths: list[int] = field(default_factory=list)
    """Length of each training episode (steps)."""
    evaluations: Evaluations | None = None
    """The evaluation curve during training, or None."""
    test_returns: list[float] = field(default_factory=list)
    """Returns of the final deterministic test episodes (empty without a test)."""
    stochastic_test_returns: list[float] = field(default_factory=list)
    """Returns of the same test starts with the policy sampling its actions, as in training (empty if not run)."""
    extras: dict[str, Any] = field(default_factory=dict)
    """Trainer-specific records, by name (the trainer's docstring lists them)."""

    @property
    def test_return(self) -> float:
        """The course's test reward: the mean of ``test_returns`` (NaN without a test)."""
        return float(np.mean(self.test_returns)) if self.test_returns else float("nan")

    @property
    def stochastic_test_return(self) -> float:
        """The mean of ``stochastic_test_returns``: the test of the policy that acted in training (NaN if not run)."""
        return float(np.mean(self.stochastic_test_returns)) if self.stochastic_test_returns else float("nan")

    @property
    def solved_step(self) -> int | None:
        """Env steps at the first evaluation that reached the target (None if never, or not evaluated)."""
        return None if self.evaluations is None else self.evaluations.solved_step

    @property
    def solved_seconds(self) -> float | None:
        """Training seconds at that evaluation (None if never, or not evaluated)."""
        return None if self.evaluations is None else self.evaluations.solved_seconds

    def to_dict(self) -> dict[str, Any]:
        """Plain data for ``json.dumps`` (lists, numbers, strings, None; ``extras`` as the trainer stored them)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainResult:
        """The inverse of :meth:`to_dict`; missing or unknown keys, or inconsistent lists, raise a ``ValueError``."""
        _check_keys(cls, data)
        d = dict(data)
        if d["evaluations"] is not None:
            d["evaluations"] = Evaluations.from_dict(d["evaluations"])
        if not isinstance(d["extras"], dict):
            raise ValueError(f"not a TrainResult dict: extras is a {type(d['extras']).__name__}, not a dict")
        result = cls(**d)
        if len(result.returns) != len(result.lengths):
            raise ValueError("not a TrainResult dict: returns and lengths of different lengths")
        if not (isinstance(result.steps, int) and result.steps >= 0 and math.isfinite(result.seconds)):
            raise ValueError(f"not a TrainResult dict: steps {result.steps!r}, seconds {result.seconds!r}")
        return result
