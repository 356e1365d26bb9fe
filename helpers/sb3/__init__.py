"""PPO and SAC from Stable-Baselines3 on ``ContinuousCartPole-v0``, returned as plain data.

The two algorithms of the course's Task 4: PPO (Schulman, Wolski, Dhariwal, Radford &
Klimov 2017, arXiv:1707.06347; GAE: Schulman et al. 2016, arXiv:1506.02438) and SAC
(Haarnoja, Zhou, Abbeel & Levine 2018, arXiv:1801.01290; the automatic temperature of
Haarnoja et al. 2018, arXiv:1812.05905). Notebook 05, section 6, gives their equations
and explains how SB3 treats the actions and the time limit, and where in its source.

- :mod:`helpers.sb3.settings`: :class:`PPOConfig`/:class:`SACConfig`, SB3's defaults and
  our tuned settings (``SETTINGS``, and how they were found: ``TUNING``), ``get_config``,
  ``settings_table`` for a notebook;
- :mod:`helpers.sb3.training`: ``train`` runs one training and returns a
  ``helpers.results.TrainResult`` (as the course's own trainers; ``to_dict``/``from_dict``
  for a JSON cache), with ``make_model``, ``make_eval_env`` (both seed their env copies through
  ``seeded_copies``, from ``helpers.seeds``) and the ``EvalCallback`` it uses; ``summary``
  puts a result in one line.

Every public name of both is importable from ``helpers.sb3``.
"""

from helpers.envs import ENV_ID, MAX_EPISODE_STEPS
from helpers.sb3.settings import (
    ALGOS,
    SETTINGS,
    SETTINGS_NAMES,
    TUNING,
    Algo,
    Config,
    PPOConfig,
    SACConfig,
    SettingsName,
    Tuning,
    field_docs,
    get_config,
    settings_table,
)
from helpers.sb3.training import (
    EVAL_ENVS,
    SOLVED_RETURN,
    EvalCallback,
    FirstResetSeed,
    evaluation_episodes,
    make_eval_env,
    make_model,
    seeded_copies,
    summary,
    train,
)

__all__ = [
    "ALGOS",
    "ENV_ID",
    "EVAL_ENVS",
    "MAX_EPISODE_STEPS",
    "SETTINGS",
    "SETTINGS_NAMES",
    "SOLVED_RETURN",
    "TUNING",
    "Algo",
    "Config",
    "EvalCallback",
    "FirstResetSeed",
    "PPOConfig",
    "SACConfig",
    "SettingsName",
    "Tuning",
    "field_docs",
    "evaluation_episodes",
    "get_config",
    "make_eval_env",
    "make_model",
    "seeded_copies",
    "settings_table",
    "summary",
    "train",
]
