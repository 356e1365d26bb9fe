"""Training SB3's PPO and SAC: the model, the evaluation callback and envs, :func:`train`, and its record.

:func:`train` builds the model (:func:`make_model`) and the evaluation envs
(:func:`make_eval_env`), trains with an :class:`EvalCallback` and returns an
:class:`SB3Run`: lists and numbers only, ``to_dict``/``from_dict`` for a JSON cache.

Timing: wall-clock seconds of training (environment steps and gradient updates), from
the start of ``learn`` (after the model is built), evaluation time excluded. Seeds fix
the curve on one machine (CPU, one torch thread); another machine or library version
may differ. How SB3 treats the actions and the time limit, and why evaluations run on
``EVAL_ENVS`` copies of the env: notebook 05, section 6.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import stable_baselines3
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from helpers.envs import make
from helpers.sb3.settings import Algo, Config, PPOConfig, SettingsName, _check_algo, _check_positive_int, get_config

SOLVED_RETURN = 475.0
"""The usual "solved" threshold for 500-step CartPole: mean deterministic return >= 475."""
EVAL_ENVS = 10
"""Evaluation episodes run on up to this many copies of the env at once (one batched forward pass per step)."""

_ALGO_CLASSES: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC}


# ---------------------------------------------------------------------------- result
@dataclass
class SB3Run:
    """One training run of :func:`train`: its settings, learning curves and final test, as plain data.

    Evaluation curve (one entry per evaluation, the first at step 0, before training):
    ``eval_steps``, ``eval_seconds``, ``eval_mean``, ``eval_std``. Training episodes
    (from SB3's ``Monitor``, in the order they ended): ``episode_returns``,
    ``episode_lengths``, ``episode_end_steps``, ``episode_end_seconds``. Seconds are
    wall-clock seconds of training, evaluation time excluded.
    """

    algo: str
    """"ppo" or "sac"."""
    settings: str
    """"default", "tuned", or "custom" for a config passed as is or with overrides."""
    config: dict[str, Any]
    """The PPOConfig/SACConfig fields used (net_arch as a list)."""
    seed: int
    """Seed of SB3 (python, numpy, torch) and of the training env; eval/test copy i uses seed + 10_000/20_000 + i."""
    total_timesteps: int
    """The training budget in env steps (training may stop earlier)."""
    eval_every: int
    """Env steps between two evaluations."""
    n_eval_episodes: int
    """Deterministic episodes per evaluation."""
    target: float
    """Mean deterministic return counted as solved."""
    stop_on_target: bool
    """Whether training stopped at the first evaluation reaching ``target``."""
    max_seconds: float | None
    """Training-time cap in seconds, or None."""
    eval_envs: int = 1
    """Copies of the env each evaluation and the test ran on at once."""
    eval_steps: list[int] = field(default_factory=list)
    """Env steps done at each evaluation."""
    eval_seconds: list[float] = field(default_factory=list)
    """Training seconds at each evaluation (evaluation time excluded)."""
    eval_mean: list[float] = field(default_factory=list)
    """Mean return of the deterministic policy at each evaluation."""
    eval_std: list[float] = field(default_factory=list)
    """Standard deviation of those returns."""
    episode_returns: list[float] = field(default_factory=list)
    """Return of each training episode (stochastic policy, exploration included)."""
    episode_lengths: list[int] = field(default_factory=list)
    """Length of each training episode."""
    episode_end_steps: list[int] = field(default_factory=list)
    """Env steps done when each training episode ended."""
    episode_end_seconds: list[float] = field(default_factory=list)
    """Training seconds when each training episode ended."""
    solved_step: int | None = None
    """Env steps at the first evaluation with mean >= target, or None."""
    solved_seconds: float | None = None
    """Training seconds at that evaluation, or None."""
    stop_reason: str = "budget"
    """Why training ended: "budget" (total_timesteps), "target" or "time" (max_seconds)."""
    train_steps: int = 0
    """Env steps done in all."""
    train_seconds: float = 0.0
    """Training seconds in all (evaluation time excluded)."""
    eval_wall_seconds: float = 0.0
    """Seconds spent in the evaluations during training."""
    test_returns: list[float] = field(default_factory=list)
    """Returns of the final test: n_test_episodes deterministic episodes on fresh envs."""
    test_lengths: list[int] = field(default_factory=list)
    """Lengths of the final test episodes."""
    versions: dict[str, str] = field(default_factory=dict)
    """Library versions the run was made with."""

    @property
    def solved(self) -> bool:
        return self.solved_step is not None

    @property
    def test_mean(self) -> float:
        """The course's "Average test reward" (NaN without a test)."""
        return float(np.mean(self.test_returns)) if self.test_returns else float("nan")

    @property
    def test_std(self) -> float:
        return float(np.std(self.test_returns)) if self.test_returns else float("nan")

    @property
    def test_mean_length(self) -> float:
        """The course's "episode length" (NaN without a test)."""
        return float(np.mean(self.test_lengths)) if self.test_lengths else float("nan")

    def summary(self) -> str:
        """One line in the course's words: test reward and episode length, steps, seconds."""
        solved = f"solved at {self.solved_step} steps / {self.solved_seconds:.1f} s" if self.solved else "not solved"
        return (
            f"{self.algo.upper()} {self.settings} seed {self.seed}: Average test reward: {self.test_mean:.2f} "
            f"+- {self.test_std:.2f} episode length: {self.test_mean_length:.1f} "
            f"({self.train_steps} steps, {self.train_seconds:.1f} s of training, {solved})"
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain data for ``json.dumps`` (lists, numbers, strings, None)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SB3Run:
        """The inverse of :meth:`to_dict`; missing or unknown keys raise a ``ValueError``."""
        if not isinstance(data, dict):
            raise ValueError(f"SB3Run.from_dict needs a dict, got {type(data).__name__}")
        names = {f.name for f in dataclasses.fields(cls)}
        missing, unknown = sorted(names - set(data)), sorted(set(data) - names)
        if missing or unknown:
            raise ValueError(f"not an SB3Run dict: missing {missing}, unknown {unknown}")
        run = cls(**data)
        lengths = {len(run.eval_steps), len(run.eval_seconds), len(run.eval_mean), len(run.eval_std)}
        ep = {len(run.episode_returns), len(run.episode_lengths), len(run.episode_end_steps)}
        if len(lengths) != 1 or len(ep | {len(run.episode_end_seconds)}) != 1:
            raise ValueError("not an SB3Run dict: curve lists of different lengths")
        return run


# -------------------------------------------------------------------------- callback
class EvalCallback(BaseCallback):
    """Every ``eval_every`` env steps, evaluate the deterministic policy and record it into ``run``.

    Also reads the training episodes off ``info["episode"]`` (SB3's ``Monitor``),
    keeps a training clock that stops during evaluations, and stops training
    (``_on_step`` returns False) at the target if ``run.stop_on_target``, or when the
    clock passes ``run.max_seconds``.
    """

    def __init__(self, run: SB3Run, eval_env: VecEnv) -> None:
        super().__init__(verbose=0)
        self.run = run
        self.eval_env = eval_env
        self._t0 = 0.0
        self._eval_time = 0.0
        self._next_eval = run.eval_every
        self._last_eval_step = -1

    def train_seconds(self) -> float:
        """Wall seconds since training started, minus the time spent evaluating."""
        return time.perf_counter() - self._t0 - self._eval_time

    def _evaluate(self) -> None:
        run = self.run
        seconds = self.train_seconds()
        start = time.perf_counter()
        mean, std = evaluate_policy(
            self.model, self.eval_env, n_eval_episodes=run.n_eval_episodes, deterministic=True, warn=False
        )
        self._eval_time += time.perf_counter() - start
        run.eval_steps.append(int(self.num_timesteps))
        run.eval_seconds.append(float(seconds))
        run.eval_mean.append(float(mean))
        run.eval_std.append(float(std))
        self._last_eval_step = int(self.num_timesteps)
        if run.solved_step is None and mean >= run.target:
            run.solved_step, run.solved_seconds = int(self.num_timesteps), float(seconds)

    def _on_training_start(self) -> None:
        self._t0 = time.perf_counter()
        self._evaluate()  # the curve starts at step 0, before any update

    def _on_step(self) -> bool:
        run = self.run
        for info in self.locals["infos"]:
            episode = info.get("episode")
            if episode is not None:
                run.episode_returns.append(float(episode["r"]))
                run.episode_lengths.append(int(episode["l"]))
                run.episode_end_steps.append(int(self.num_timesteps))
                run.episode_end_seconds.append(float(self.train_seconds()))
        if self.num_timesteps >= self._next_eval:
            self._evaluate()
            while self._next_eval <= self.num_timesteps:
                self._next_eval += run.eval_every
        if run.stop_on_target and run.solved_step is not None:
            # SB3 cannot stop before the first step: a target met at step 0 stops after it
            run.stop_reason = "target"
            return False
        if run.max_seconds is not None and self.train_seconds() >= run.max_seconds:
            run.stop_reason = "time"
            return False
        return True

    def _on_training_end(self) -> None:
        self.run.train_seconds = float(self.train_seconds())
        self.run.train_steps = int(self.num_timesteps)
        self.run.eval_wall_seconds = float(self._eval_time)
        if self._last_eval_step != self.num_timesteps:
            self._evaluate()  # the curve ends where training ended


# ----------------------------------------------------------------------------- train
def make_eval_env(seed: int, n_envs: int) -> VecEnv:
    """``n_envs`` Monitor-wrapped copies of the env in a DummyVecEnv, for evaluation episodes.

    Copy ``i`` is seeded ``seed + i`` for its first reset only (then its RNG runs on). SB3's
    ``evaluate_policy`` gives each copy a fixed share of the episodes and asks the policy for
    all the copies' actions in one call (why: notebook 05, section 6).
    """
    return make_vec_env(make, n_envs=n_envs, seed=seed, vec_env_cls=DummyVecEnv)


def make_model(algo: Algo, config: Config, seed: int, verbose: int = 0) -> BaseAlgorithm:
    """The SB3 model of ``algo`` with ``config`` on Monitor-wrapped ``ContinuousCartPole-v0``, on the CPU."""
    algo = _check_algo(algo)
    n_envs = config.n_envs if isinstance(config, PPOConfig) else 1
    env = make_vec_env(make, n_envs=n_envs, seed=seed)  # each env wrapped in Monitor, seeded seed + rank
    return _ALGO_CLASSES[algo]("MlpPolicy", env, seed=seed, device="cpu", verbose=verbose, **config.sb3_kwargs())


def train(
    algo: Algo,
    settings: SettingsName | Config = "default",
    *,
    seed: int = 0,
    total_timesteps: int,
    eval_every: int = 1000,
    n_eval_episodes: int = 10,
    target: float = SOLVED_RETURN,
    stop_on_target: bool = False,
    max_seconds: float | None = None,
    n_test_episodes: int = 100,
    eval_envs: int = EVAL_ENVS,
    overrides: dict[str, Any] | None = None,
    progress_bar: bool = False,
    verbose: int = 0,
) -> SB3Run:
    """Train SB3's ``algo`` on ``ContinuousCartPole-v0`` and return its curves and test as an :class:`SB3Run`.

    Args:
        algo: ``"ppo"`` (Schulman et al. 2017) or ``"sac"`` (Haarnoja et al. 2018).
        settings: ``"default"`` (SB3's defaults), ``"tuned"`` (ours, see ``helpers.sb3.SETTINGS``),
            or a :class:`PPOConfig`/:class:`SACConfig`.
        seed: seeds SB3 (python, numpy, torch) and the training env; the same seed gives
            the same run on the same machine.
        total_timesteps: training budget in env steps. PPO collects whole rollouts, so it
            may run up to ``n_steps * n_envs - 1`` steps past it.
        eval_every: env steps between evaluations of the deterministic policy (SB3's
            ``evaluate_policy``, ``n_eval_episodes`` episodes on separate Monitor-wrapped envs).
            The curve also has a point at step 0 and one where training ended.
        target: mean deterministic return that counts as solved (475 by default).
        stop_on_target: stop training at the first evaluation that reaches ``target`` (one
            met at step 0, before any update, stops after the first env step).
        max_seconds: stop once training (evaluation excluded) has taken this many seconds.
        n_test_episodes: episodes of the final test by the course's protocol (100
            deterministic episodes with ``evaluate_policy`` on fresh envs); 0 skips it.
        eval_envs: copies of the env that evaluations and the test run on at once (at most
            one per episode). The episodes' start states depend on it, the policy does not.
        overrides: fields of the config to change, e.g. ``{"learning_rate": 1e-3}``.
        progress_bar: SB3's progress bar (tqdm + rich).
        verbose: SB3's verbosity (0 silent, 1 training logs).

    Returns:
        An :class:`SB3Run`; ``run.to_dict()`` is JSON-serialisable.
    """
    algo = _check_algo(algo)
    config = get_config(algo, settings, overrides)
    name = settings if isinstance(settings, str) and not overrides else "custom"
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    _check_positive_int("total_timesteps", total_timesteps)
    _check_positive_int("eval_every", eval_every)
    _check_positive_int("n_eval_episodes", n_eval_episodes)
    _check_positive_int("eval_envs", eval_envs)
    if isinstance(n_test_episodes, bool) or not isinstance(n_test_episodes, (int, np.integer)) or n_test_episodes < 0:
        raise ValueError(f"n_test_episodes must be a non-negative integer, got {n_test_episodes!r}")
    if isinstance(target, bool) or not isinstance(target, (int, float)) or not math.isfinite(target):
        raise ValueError(f"target must be a finite number (a mean return), got {target!r}")
    if max_seconds is not None and not (isinstance(max_seconds, (int, float)) and max_seconds > 0):
        raise ValueError(f"max_seconds must be a positive number of seconds or None, got {max_seconds!r}")
    if verbose not in (0, 1, 2):
        raise ValueError(f"verbose must be 0, 1 or 2, got {verbose!r}")

    torch.set_num_threads(1)
    config_dict = dataclasses.asdict(config)
    config_dict["net_arch"] = list(config.net_arch)
    run = SB3Run(
        algo=algo,
        settings=name,
        config=config_dict,
        seed=int(seed),
        total_timesteps=int(total_timesteps),
        eval_every=int(eval_every),
        n_eval_episodes=int(n_eval_episodes),
        target=float(target),
        stop_on_target=bool(stop_on_target),
        max_seconds=None if max_seconds is None else float(max_seconds),
        eval_envs=int(eval_envs),
        versions={
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
            "numpy": np.__version__,
        },
    )
    model = make_model(algo, config, int(seed), verbose=verbose)
    eval_env = make_eval_env(int(seed) + 10_000, min(run.eval_envs, int(n_eval_episodes)))
    try:
        model.learn(
            total_timesteps=int(total_timesteps), callback=EvalCallback(run, eval_env), progress_bar=progress_bar
        )
        if n_test_episodes:
            test_env = make_eval_env(int(seed) + 20_000, min(run.eval_envs, int(n_test_episodes)))
            returns, lengths = evaluate_policy(
                model, test_env, n_eval_episodes=int(n_test_episodes), deterministic=True, return_episode_rewards=True
            )
            test_env.close()
            run.test_returns = [float(r) for r in returns]  # type: ignore[union-attr]
            run.test_lengths = [int(n) for n in lengths]  # type: ignore[union-attr]
    finally:
        eval_env.close()
        model.get_env().close()  # type: ignore[union-attr]
    return run
