"""Training SB3's PPO and SAC: the model, the evaluation callback and envs, :func:`train`.

:func:`train` builds the model (:func:`make_model`) and the evaluation envs
(:func:`make_eval_env`), trains with an :class:`EvalCallback` (which runs the
``helpers.evaluation.Evaluator`` every trainer uses, with SB3's ``evaluate_policy``
for the episodes) and returns a ``helpers.results.TrainResult``, as the course's
own trainers do; :func:`summary` puts it in one line.

Timing: wall-clock seconds of training (environment steps and gradient updates), from
the start of ``learn`` (after the model is built), evaluation time excluded. Seeds fix
the curve on one machine (CPU, one torch thread); another machine or library version
may differ. How SB3 treats the actions and the time limit, and why evaluations run on
``EVAL_ENVS`` copies of the env: notebook 05, section 6.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import stable_baselines3
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import HumanOutputFormat, Logger
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from helpers import seeds
from helpers.envs import make
from helpers.evaluation import SOLVED_RETURN, Evaluator
from helpers.results import TrainResult
from helpers.sb3.settings import Algo, Config, PPOConfig, SettingsName, _check_algo, _check_positive_int, get_config

EVAL_ENVS = 10
"""Evaluation episodes run on up to this many copies of the env at once (one batched forward pass per step)."""

_ALGO_CLASSES: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC}


# -------------------------------------------------------------------------- callback
class EvalCallback(BaseCallback):
    """Runs ``evaluator`` (``helpers.evaluation.Evaluator``) every ``evaluator.every`` env steps during ``learn``.

    Also reads the training episodes off ``info["episode"]`` (SB3's ``Monitor``)
    into ``returns``, ``lengths``, ``episode_end_steps`` and
    ``episode_end_seconds``, and stops training (``_on_step`` returns False) at
    the target if ``stop_on_target``, or when the evaluator's training clock
    passes ``max_seconds``; ``stop_reason`` says which ("budget" otherwise).
    """

    def __init__(self, evaluator: Evaluator, stop_on_target: bool = False, max_seconds: float | None = None) -> None:
        super().__init__(verbose=0)
        self.evaluator = evaluator
        self.stop_on_target, self.max_seconds = stop_on_target, max_seconds
        self.returns: list[float] = []
        self.lengths: list[int] = []
        self.episode_end_steps: list[int] = []
        self.episode_end_seconds: list[float] = []
        self.stop_reason = "budget"
        self.train_steps, self.train_seconds, self.eval_wall_seconds = 0, 0.0, 0.0

    def _on_training_start(self) -> None:
        self.evaluator.start()
        self.evaluator(int(self.num_timesteps), self.model)  # the curve starts at step 0, before any update

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            episode = info.get("episode")
            if episode is not None:
                self.returns.append(float(episode["r"]))
                self.lengths.append(int(episode["l"]))
                self.episode_end_steps.append(int(self.num_timesteps))
                self.episode_end_seconds.append(float(self.evaluator.seconds()))
        solved = self.evaluator(int(self.num_timesteps), self.model)
        if self.stop_on_target and solved:
            # SB3 cannot stop before the first step: a target met at step 0 stops after it
            self.stop_reason = "target"
            return False
        if self.max_seconds is not None and self.evaluator.seconds() >= self.max_seconds:
            self.stop_reason = "time"
            return False
        return True

    def _on_training_end(self) -> None:
        self.train_seconds = float(self.evaluator.seconds())
        self.train_steps = int(self.num_timesteps)
        self.eval_wall_seconds = float(self.evaluator.paused)
        self.evaluator.finish(self.train_steps, self.model)  # the curve ends where training ended


def evaluation_episodes(eval_env: VecEnv, n_episodes: int) -> Callable[[BaseAlgorithm], np.ndarray]:
    """The returns of ``n_episodes`` deterministic episodes of a model on ``eval_env`` (SB3's ``evaluate_policy``)."""

    def episodes(model: BaseAlgorithm) -> np.ndarray:
        returns, _ = evaluate_policy(model, eval_env, n_eval_episodes=n_episodes, deterministic=True,
                                     return_episode_rewards=True, warn=False)
        return np.asarray(returns, dtype=np.float64)

    return episodes


def summary(result: TrainResult) -> str:
    """One line in the course's words about a :func:`train` result: test reward and episode length, steps, seconds."""
    x = result.extras
    solved = (f"solved at {result.solved_step} steps / {result.solved_seconds:.1f} s" if result.solved_step is not None
              else "not solved")
    test_std = float(np.std(result.test_returns)) if result.test_returns else float("nan")
    test_length = float(np.mean(x["test_lengths"])) if x["test_lengths"] else float("nan")
    return (
        f"{x['algo'].upper()} {x['settings']} seed {x['seed']}: Average test reward: {result.test_return:.2f} "
        f"+- {test_std:.2f} episode length: {test_length:.1f} "
        f"({result.steps} steps, {result.seconds:.1f} s of training, {solved})"
    )


# ------------------------------------------------------------------------------ envs
class FirstResetSeed(gym.Wrapper):
    """Resets its env with ``seed`` the first time, whatever seed that reset is given; later resets pass through.

    SB3 seeds the copies of a VecEnv ``s + rank`` (``VecEnv.seed(s)``, which the model's
    constructor calls with its own seed), so copy 1 of seed 0 would start as copy 0 of
    seed 1. This wrapper puts the stream's seed (``helpers.seeds``) in its place.
    """

    def __init__(self, env: gym.Env, seed: int) -> None:
        super().__init__(env)
        self.first_seed: int | None = int(seed)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        if self.first_seed is not None:
            seed, self.first_seed = self.first_seed, None
        return self.env.reset(seed=seed, options=options)


def seeded_copies(env_seeds: Sequence[int]) -> DummyVecEnv:
    """Monitor-wrapped copies of the env in a DummyVecEnv; copy i first reset from ``env_seeds[i]``.

    Each copy's action space is seeded alike. After its first reset a copy's random stream runs on.
    """
    def factory(env_seed: int) -> Callable[[], gym.Env]:
        def build() -> gym.Env:
            env = make()
            env.action_space.seed(env_seed)
            return Monitor(FirstResetSeed(env, env_seed))
        return build

    if not env_seeds:
        raise ValueError("seeded_copies needs at least one seed (one copy of the env)")
    return DummyVecEnv([factory(int(s)) for s in env_seeds])


def make_eval_env(seed: int, n_envs: int, stream: str = "evaluation") -> VecEnv:
    """``n_envs`` Monitor-wrapped copies of the env in a DummyVecEnv, for evaluation episodes of run ``seed``.

    Copy ``i`` is seeded ``helpers.seeds.seed_of(stream, seed, i)`` (``stream`` "evaluation" during
    training, "test" for the final test) for its first reset only (then its RNG runs on). SB3's
    ``evaluate_policy`` gives each copy a fixed share of the episodes and asks the policy for
    all the copies' actions in one call (why: notebook 05, section 6).
    """
    return seeded_copies(seeds.first(stream, seed, n_envs))


def make_model(algo: Algo, config: Config, seed: int, verbose: int = 0) -> BaseAlgorithm:
    """The SB3 model of ``algo`` with ``config`` on Monitor-wrapped ``ContinuousCartPole-v0``, on the CPU.

    ``seed`` seeds SB3 (python, numpy, torch, the action space); copy i of the training env
    starts from ``helpers.seeds.training(seed, i)`` (copy 0: ``seed`` itself). Its logger writes to the
    standard output with ``verbose`` >= 1 and nowhere otherwise; SB3's own would make an empty folder in the
    temporary directory at every ``learn`` (``stable_baselines3.common.logger.configure``).
    """
    algo = _check_algo(algo)
    n_envs = config.n_envs if isinstance(config, PPOConfig) else 1
    env = seeded_copies(seeds.first("training", seed, n_envs))
    model = _ALGO_CLASSES[algo]("MlpPolicy", env, seed=seed, device="cpu", verbose=verbose, **config.sb3_kwargs())
    model.set_logger(Logger(folder=None, output_formats=[HumanOutputFormat(sys.stdout)] if verbose else []))
    return model


# ----------------------------------------------------------------------------- train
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
) -> TrainResult:
    """Train SB3's ``algo`` on ``ContinuousCartPole-v0``; its curves and test as a ``helpers.results.TrainResult``.

    Args:
        algo: ``"ppo"`` (Schulman et al. 2017) or ``"sac"`` (Haarnoja et al. 2018).
        settings: ``"default"`` (SB3's defaults), ``"tuned"`` (ours, see ``helpers.sb3.SETTINGS``),
            or a :class:`PPOConfig`/:class:`SACConfig`.
        seed: the run seed, 0-99: seeds SB3 (python, numpy, torch) and, through ``helpers.seeds``,
            the training env's copies, the evaluation envs and the test envs; the same seed gives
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
        A ``TrainResult`` (``to_dict()`` is JSON-serialisable): ``steps``, ``seconds``, the training
        episodes (``returns``, ``lengths``, from SB3's ``Monitor``), ``evaluations`` (the first at
        step 0, the last where training ended), ``test_returns``. In ``extras``: the run's settings
        (``algo``, ``settings``: "default", "tuned", or "custom" for a config passed as is or with
        overrides, ``config``: the PPOConfig/SACConfig fields, ``seed``, ``total_timesteps``,
        ``eval_every``, ``n_eval_episodes``, ``target``, ``stop_on_target``, ``max_seconds``,
        ``eval_envs``: copies each evaluation and the test ran on, ``versions`` of the libraries),
        per training episode ``episode_end_steps`` and ``episode_end_seconds``, ``test_lengths``,
        ``stop_reason`` ("budget", "target" or "time") and ``eval_wall_seconds`` (seconds spent
        in the evaluations during training).
    """
    algo = _check_algo(algo)
    config = get_config(algo, settings, overrides)
    name = settings if isinstance(settings, str) and not overrides else "custom"
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    seeds.training(int(seed))  # a run seed of the streams' range, or a ValueError saying so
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
    eval_envs = int(eval_envs)
    extras: dict[str, Any] = {
        "algo": algo,
        "settings": name,
        "config": config_dict,
        "seed": int(seed),
        "total_timesteps": int(total_timesteps),
        "eval_every": int(eval_every),
        "n_eval_episodes": int(n_eval_episodes),
        "target": float(target),
        "stop_on_target": bool(stop_on_target),
        "max_seconds": None if max_seconds is None else float(max_seconds),
        "eval_envs": eval_envs,
        "versions": {
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
            "numpy": np.__version__,
        },
    }
    model = make_model(algo, config, int(seed), verbose=verbose)
    eval_env = make_eval_env(int(seed), min(eval_envs, int(n_eval_episodes)), "evaluation")
    evaluator = Evaluator(evaluation_episodes(eval_env, int(n_eval_episodes)), int(eval_every), float(target))
    callback = EvalCallback(evaluator, bool(stop_on_target), extras["max_seconds"])
    test_returns: list[float] = []
    test_lengths: list[int] = []
    stochastic_test_returns: list[float] = []
    try:
        model.learn(total_timesteps=int(total_timesteps), callback=callback, progress_bar=progress_bar)
        if n_test_episodes:  # the course's deterministic test, then the policy that acted in training
            for deterministic in (True, False):
                test_env = make_eval_env(int(seed), min(eval_envs, int(n_test_episodes)), "test")
                returns, lengths = evaluate_policy(model, test_env, n_eval_episodes=int(n_test_episodes),
                                                   deterministic=deterministic, return_episode_rewards=True)
                test_env.close()
                assert isinstance(returns, list) and isinstance(lengths, list)  # return_episode_rewards: per episode
                if deterministic:
                    test_returns, test_lengths = [float(r) for r in returns], [int(n) for n in lengths]
                else:
                    stochastic_test_returns = [float(r) for r in returns]
    finally:
        eval_env.close()
        train_env = model.get_env()
        if train_env is not None:
            train_env.close()
    extras.update(
        episode_end_steps=callback.episode_end_steps,
        episode_end_seconds=callback.episode_end_seconds,
        test_lengths=test_lengths,
        stop_reason=callback.stop_reason,
        eval_wall_seconds=callback.eval_wall_seconds,
    )
    return TrainResult(steps=callback.train_steps, seconds=callback.train_seconds, returns=callback.returns,
                       lengths=callback.lengths, evaluations=evaluator.evaluations, test_returns=test_returns,
                       stochastic_test_returns=stochastic_test_returns,
                       extras=extras)
