"""Settings of SB3's PPO and SAC: the configs, SB3's defaults and our tuned settings, and their table.

:class:`PPOConfig` and :class:`SACConfig` hold the keyword arguments of SB3's ``PPO``
and ``SAC``; :data:`SETTINGS` holds SB3's defaults and our tuned settings, and
:data:`TUNING` how the tuned ones were found; :func:`get_config` picks one and applies
overrides; :func:`settings_table` lays them side by side for a notebook. Each config
field carries its one-line documentation as data (``doc_field``), so the table reads it
from ``dataclasses.fields`` and no source is parsed.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from typing import Any, Literal, cast

import numpy as np
import torch

Algo = Literal["ppo", "sac"]
SettingsName = Literal["default", "tuned"]

ALGOS: tuple[str, ...] = ("ppo", "sac")
SETTINGS_NAMES: tuple[str, ...] = ("default", "tuned")

_ACTIVATIONS: dict[str, type[torch.nn.Module]] = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}


def doc_field(default: Any, doc: str) -> Any:
    """A dataclass field with ``default`` and its one-line documentation in ``metadata["doc"]``."""
    return field(default=default, metadata={"doc": doc})


def field_docs(cls: type) -> dict[str, str]:
    """The documentation of each field of a config class: ``{name: metadata["doc"]}``."""
    return {f.name: f.metadata.get("doc", "") for f in dataclasses.fields(cls)}


# ---------------------------------------------------------------------------- checks
def _check_positive_int(name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")


def _check_unit_interval(name: str, value: Any, *, open_left: bool = True) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a number in {'(' if open_left else '['}0, 1], got {value!r}")
    if value > 1 or value < 0 or (open_left and value == 0):
        raise ValueError(f"{name} must be in {'(' if open_left else '['}0, 1], got {value!r}")


def _check_net(net_arch: Any, activation: Any) -> None:
    if not isinstance(net_arch, tuple) or not all(
        isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in net_arch
    ):
        raise ValueError(f"net_arch must be a tuple of positive layer sizes, e.g. (64, 64), got {net_arch!r}")
    if activation not in _ACTIVATIONS:
        raise ValueError(f"activation must be one of {sorted(_ACTIVATIONS)}, got {activation!r}")


def _check_algo(algo: Any) -> Algo:
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {list(ALGOS)}, got {algo!r}")
    return cast(Algo, str(algo))  # one of ALGOS, checked above


# ---------------------------------------------------------------------------- configs
@dataclass(frozen=True)
class PPOConfig:
    """SB3 ``PPO("MlpPolicy", ...)`` settings (Schulman et al. 2017); field defaults are SB3's."""

    learning_rate: float = doc_field(3e-4, "Adam step size, shared by the actor and the critic.")
    n_steps: int = doc_field(2048, "Env steps collected per env between two updates (the rollout length).")
    batch_size: int = doc_field(64, "Transitions per minibatch in each gradient step of an update.")
    n_epochs: int = doc_field(10, "Passes over the rollout per update.")
    gamma: float = doc_field(0.99, "Discount factor of the returns and of the value targets.")
    gae_lambda: float = doc_field(
        0.95, "GAE(lambda): 0 gives one-step TD advantages, 1 Monte Carlo returns minus V(s)."
    )
    clip_range: float = doc_field(
        0.2, "epsilon of the clipped surrogate: the probability ratio is clipped to [1 - eps, 1 + eps]."
    )
    ent_coef: float = doc_field(0.0, "Weight of the entropy bonus in the loss.")
    vf_coef: float = doc_field(0.5, "Weight of the value-function loss in the loss.")
    max_grad_norm: float = doc_field(0.5, "Gradient norm clipping threshold.")
    use_sde: bool = doc_field(
        False, "State-dependent exploration noise (gSDE) instead of independent Gaussian noise per step."
    )
    log_std_init: float = doc_field(
        0.0, "Initial log standard deviation of the Gaussian policy (learned, state-independent)."
    )
    net_arch: tuple[int, ...] = doc_field((64, 64), "Hidden layer sizes of the actor and, separately, of the critic.")
    activation: str = doc_field("tanh", 'Activation of the hidden layers: "tanh" or "relu".')
    n_envs: int = doc_field(
        1, "Copies of the env stepped in turn (DummyVecEnv, one process); a rollout holds n_steps * n_envs steps."
    )

    def __post_init__(self) -> None:
        for name in ("n_steps", "batch_size", "n_epochs", "n_envs"):
            _check_positive_int(name, getattr(self, name))
        _check_unit_interval("gamma", self.gamma)
        _check_unit_interval("gae_lambda", self.gae_lambda, open_left=False)
        if not (isinstance(self.learning_rate, (int, float)) and self.learning_rate > 0):
            raise ValueError(f"learning_rate must be a positive number, got {self.learning_rate!r}")
        if not (isinstance(self.clip_range, (int, float)) and self.clip_range > 0):
            raise ValueError(f"clip_range must be a positive number, got {self.clip_range!r}")
        _check_net(self.net_arch, self.activation)

    def sb3_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of ``stable_baselines3.PPO`` (``n_envs`` goes to the env instead)."""
        kwargs = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for name in ("log_std_init", "net_arch", "activation", "n_envs"):
            kwargs.pop(name)
        kwargs["policy_kwargs"] = {
            "net_arch": {"pi": list(self.net_arch), "vf": list(self.net_arch)},
            "activation_fn": _ACTIVATIONS[self.activation],
            "log_std_init": self.log_std_init,
        }
        return kwargs


@dataclass(frozen=True)
class SACConfig:
    """SB3 ``SAC("MlpPolicy", ...)`` settings (Haarnoja et al. 2018); field defaults are SB3's."""

    learning_rate: float = doc_field(3e-4, "Adam step size of the actor, the critics and the temperature.")
    buffer_size: int = doc_field(1_000_000, "Capacity of the replay buffer, in transitions.")
    learning_starts: int = doc_field(100, "Env steps of uniformly random actions before the first gradient step.")
    batch_size: int = doc_field(256, "Transitions sampled from the buffer per gradient step.")
    tau: float = doc_field(0.005, "Polyak coefficient of the target critics: Q' <- tau Q + (1 - tau) Q'.")
    gamma: float = doc_field(0.99, "Discount factor of the TD target.")
    train_freq: int = doc_field(1, "Env steps between two training phases.")
    gradient_steps: int = doc_field(
        1, "Gradient steps per training phase (so gradient_steps / train_freq updates per env step)."
    )
    n_steps: int = doc_field(
        1,
        "Rewards summed in the TD target (n-step return, cut at a fall or a truncation); 1 is SAC's one-step target.",
    )
    ent_coef: str | float = doc_field(
        "auto", 'Temperature alpha: a number, or "auto" to learn it (start value with "auto_0.1").'
    )
    target_entropy: str | float = doc_field(
        "auto", 'Entropy the learned temperature aims at; "auto" is -dim(action) = -1.'
    )
    use_sde: bool = doc_field(
        False, "State-dependent exploration noise (gSDE) instead of independent Gaussian noise per step."
    )
    net_arch: tuple[int, ...] = doc_field((256, 256), "Hidden layer sizes of the actor and of each of the two critics.")
    activation: str = doc_field("relu", 'Activation of the hidden layers: "relu" or "tanh".')

    def __post_init__(self) -> None:
        for name in ("buffer_size", "batch_size", "train_freq", "gradient_steps", "n_steps"):
            _check_positive_int(name, getattr(self, name))
        if isinstance(self.learning_starts, bool) or not isinstance(self.learning_starts, int) or (
            self.learning_starts < 0
        ):
            raise ValueError(f"learning_starts must be a non-negative integer, got {self.learning_starts!r}")
        _check_unit_interval("gamma", self.gamma)
        _check_unit_interval("tau", self.tau)
        if not (isinstance(self.learning_rate, (int, float)) and self.learning_rate > 0):
            raise ValueError(f"learning_rate must be a positive number, got {self.learning_rate!r}")
        if isinstance(self.ent_coef, str):
            if not re.fullmatch(r"auto(_\d+(\.\d*)?(e-?\d+)?)?", self.ent_coef):
                raise ValueError(f"ent_coef must be a number, 'auto' or 'auto_<start>', got {self.ent_coef!r}")
        elif not (isinstance(self.ent_coef, (int, float)) and self.ent_coef >= 0):
            raise ValueError(f"ent_coef must be a non-negative number or 'auto', got {self.ent_coef!r}")
        _check_net(self.net_arch, self.activation)

    def sb3_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of ``stable_baselines3.SAC``."""
        kwargs = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for name in ("net_arch", "activation"):
            kwargs.pop(name)
        kwargs["policy_kwargs"] = {"net_arch": list(self.net_arch), "activation_fn": _ACTIVATIONS[self.activation]}
        return kwargs


Config = PPOConfig | SACConfig
_CONFIG_CLASSES: dict[str, type[PPOConfig] | type[SACConfig]] = {"ppo": PPOConfig, "sac": SACConfig}

# --------------------------------------------------------------------------- settings
SETTINGS: dict[str, dict[str, Config]] = {
    "ppo": {
        "default": PPOConfig(),
        # Rollouts of 4 envs x 256 steps (half the default's 2048 steps, so twice the
        # updates per env step) and a larger step size. Four envs also batch the policy's
        # forward pass: about twice the env steps per second of one env.
        "tuned": PPOConfig(
            learning_rate=1e-3,
            n_steps=256,
            batch_size=64,
            n_envs=4,
        ),
    },
    "sac": {
        "default": SACConfig(),
        # The failure left after a few thousand steps is slow drift: the pole is balanced,
        # the cart creeps off the 2.4 m track after 300-400 steps. Seeing that needs a long
        # horizon (gamma 0.995, about 200 steps) and fast value propagation (3-step
        # returns, tau 0.02); small networks make each gradient step cheap.
        "tuned": SACConfig(
            learning_rate=1e-3,
            buffer_size=100_000,
            learning_starts=1000,
            batch_size=256,
            tau=0.02,
            gamma=0.995,
            train_freq=1,
            gradient_steps=1,
            n_steps=3,
            net_arch=(64, 64),
        ),
    },
}
"""SB3's defaults and our tuned settings, ``SETTINGS[algo][settings]``.

The tuned settings come from about a dozen short runs on this env (seed 0, then seeds
1 and 2; 20k steps at most; stopped at a mean deterministic return of 475 over 5
episodes). SAC, starting from small networks (2.3x SB3's default steps per second),
lr 1e-3, gamma 0.98 and one gradient step per two env steps: seed 0 plateaued near
450 (the cart drifts off the track); ``tau=0.02`` solved seed 0 at 11k steps but not
seeds 1 and 2; ``gamma=0.995`` with 3-step returns solved seeds 1 and 2 at 4-5k
steps but not seed 0 (``gamma=0.99``, ``0.998`` or 10-step returns were no better);
one gradient step per env step then solved all three at 4-8k steps, at about half
the steps per second. PPO: four envs and rollouts of 256 steps per env with lr 1e-3
solved seeds 0-2 at 10-20k steps, against 39k for the defaults on seed 0.
``benchmarks/time_to_solve.py`` measures the result.
"""


@dataclass(frozen=True)
class Tuning:
    """How the tuned settings of one algorithm were found: the data of :data:`SETTINGS`' docstring."""

    seeds: tuple[int, ...]
    """Seeds the tuning runs used (seed 0 first, then seeds 1 and 2)."""
    max_steps: int
    """Env steps of a tuning run at most."""
    stop_return: float
    """Mean deterministic return that stopped a tuning run (over ``stop_episodes`` episodes)."""
    stop_episodes: int
    """Episodes of that mean."""
    trials: tuple[str, ...]
    """What was tried and what it gave, in order; the last is the tuned setting."""


TUNING: dict[str, Tuning] = {
    "ppo": Tuning(
        seeds=(0, 1, 2),
        max_steps=20_000,
        stop_return=475.0,
        stop_episodes=5,
        trials=(
            "four envs and rollouts of 256 steps per env with lr 1e-3: seeds 0-2 solved at 10-20k steps,"
            " against 39k for the defaults on seed 0",
        ),
    ),
    "sac": Tuning(
        seeds=(0, 1, 2),
        max_steps=20_000,
        stop_return=475.0,
        stop_episodes=5,
        trials=(
            "small networks (2.3x SB3's default steps per second), lr 1e-3, gamma 0.98 and one gradient step per"
            " two env steps: seed 0 plateaued near 450 (the cart drifts off the track)",
            "tau=0.02: seed 0 solved at 11k steps, seeds 1 and 2 not",
            "gamma=0.995 with 3-step returns: seeds 1 and 2 solved at 4-5k steps, seed 0 not"
            " (gamma=0.99, 0.998 or 10-step returns were no better)",
            "one gradient step per env step: all three solved at 4-8k steps, at about half the steps per second",
        ),
    ),
}
"""How :data:`SETTINGS`' tuned settings were found, ``TUNING[algo]``: about a dozen short runs on this env in all."""


def get_config(
    algo: Algo, settings: SettingsName | Config = "default", overrides: dict[str, Any] | None = None
) -> Config:
    """The config of ``algo`` for a named setting (or a config given as is), with ``overrides`` applied.

    ``overrides`` maps field names of :class:`PPOConfig`/:class:`SACConfig` to values,
    e.g. ``{"learning_rate": 1e-3}``; an unknown name raises a ``ValueError``.
    ``get_config(x["algo"], "default", x["config"])`` rebuilds the config of a ``train`` result's ``extras`` x.
    """
    algo = _check_algo(algo)
    cls = _CONFIG_CLASSES[algo]
    if isinstance(settings, (PPOConfig, SACConfig)):
        if not isinstance(settings, cls):
            raise ValueError(f"algo {algo!r} needs a {cls.__name__}, got a {type(settings).__name__}")
        config: Config = settings
    elif isinstance(settings, str) and settings in SETTINGS_NAMES:
        config = SETTINGS[algo][settings]
    else:
        raise ValueError(f"settings must be one of {list(SETTINGS_NAMES)} or a {cls.__name__}, got {settings!r}")
    if overrides:
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(overrides) - names)
        if unknown:
            raise ValueError(f"unknown {cls.__name__} field(s) {unknown}; valid: {sorted(names)}")
        values: dict[str, Any] = {
            k: tuple(v) if k == "net_arch" and isinstance(v, list) else v for k, v in overrides.items()
        }
        config = dataclasses.replace(config, **values)
    return config


# ------------------------------------------------------------------------------ table
def _show(value: Any) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(str(v) for v in value) + "]"
    if isinstance(value, float) and value != 0 and (abs(value) < 1e-2 or abs(value) >= 1e5):
        return f"{value:g}"
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10_000:
        return f"{value:,}"
    return str(value)


def settings_table(algo: Algo | None = None) -> list[dict[str, str]]:
    """The default and tuned settings side by side, one row per field, as strings.

    Each row: ``{"algo", "setting", "default", "tuned", "changed", "meaning"}``
    (``changed`` is ``"*"`` where tuned differs from SB3's default; ``meaning`` is the
    field's ``metadata["doc"]``). ``algo=None`` gives the rows of both algorithms, PPO first.
    """
    algos = ALGOS if algo is None else (_check_algo(algo),)
    rows: list[dict[str, str]] = []
    for a in algos:
        default, tuned = SETTINGS[a]["default"], SETTINGS[a]["tuned"]
        for f in dataclasses.fields(_CONFIG_CLASSES[a]):
            d, t = getattr(default, f.name), getattr(tuned, f.name)
            rows.append(
                {
                    "algo": a.upper(),
                    "setting": f.name,
                    "default": _show(d),
                    "tuned": _show(t),
                    "changed": "*" if d != t else "",
                    "meaning": f.metadata.get("doc", ""),
                }
            )
    return rows
