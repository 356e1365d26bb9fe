"""PPO and SAC from Stable-Baselines3 on ``ContinuousCartPole-v0``, returned as plain data.

The two algorithms the course's Task 4 asks about:

- PPO, Proximal Policy Optimization (Schulman, Wolski, Dhariwal, Radford & Klimov
  2017, arXiv:1707.06347): on-policy; collects ``n_steps`` transitions, then takes
  ``n_epochs`` passes of minibatch Adam steps on the clipped surrogate

      L(theta) = E_t[ min(r_t(theta) A_t, clip(r_t(theta), 1 - eps, 1 + eps) A_t) ],
      r_t(theta) = pi_theta(a_t|s_t) / pi_theta_old(a_t|s_t),

  with GAE(lambda) advantages A_t (Schulman et al. 2016, arXiv:1506.02438) from a
  learned value function V(s). The policy is an unbounded Gaussian with a learned,
  state-independent standard deviation.
- SAC, Soft Actor-Critic (Haarnoja, Zhou, Abbeel & Levine 2018, arXiv:1801.01290;
  the automatic temperature of Haarnoja et al. 2018, arXiv:1812.05905): off-policy;
  a replay buffer, two Q networks and their slowly moving targets, and a tanh-squashed
  Gaussian policy trained to maximise ``E[min_i Q_i(s, a) - alpha log pi(a|s)]``,
  with the TD target

      y = r + gamma (1 - d) (min_i Q'_i(s', a') - alpha log pi(a'|s')),  a' ~ pi(.|s').

Entry points: :func:`train` runs one training and returns a :class:`SB3Run` (lists
and numbers only, ``to_dict``/``from_dict`` for a JSON cache); :data:`SETTINGS` holds
SB3's defaults and our tuned settings as :class:`PPOConfig`/:class:`SACConfig`;
:func:`settings_table` lays them side by side for a notebook.

Actions. The env declares ``Box(-1, 1)`` and the force it applies is the action in
newtons. PPO samples from an unbounded Gaussian and SB3 clips the sample to the Box
before stepping (``np.clip`` in ``OnPolicyAlgorithm.collect_rollouts`` and in
``predict``); the rollout buffer keeps the *unclipped* sample, so the log-probability
in the PPO ratio is that of the Gaussian, not of the force applied. SAC squashes with
tanh into [-1, 1] and rescales to the Box (here the identity), so its actions never
leave the bound and its log-probability carries the tanh correction. Either way the
env's own clipping never triggers.

Truncation (the 500-step time limit) versus termination (the pole fell), as SB3 2.x
treats them (checked in the SB3 source, ``stable_baselines3/common``):

1. The registration's ``TimeLimit`` sets ``truncated=True`` on step 500; failure sets
   ``terminated=True``. The observation holds no clock, so a good critic should value
   state 500 like any other balanced state: the episode was cut, not ended.
2. ``Monitor`` ends an episode on ``terminated or truncated`` and puts
   ``info["episode"] = {"r": return, "l": length, "t": seconds}`` on the last step
   (this module reads the training curve from there).
3. ``DummyVecEnv.step_wait`` merges the two flags into the one ``done`` of the VecEnv
   API, and keeps the difference in ``info["TimeLimit.truncated"] = truncated and not
   terminated``; it stores the real last observation in ``info["terminal_observation"]``
   before its automatic reset.
4. PPO (``OnPolicyAlgorithm.collect_rollouts``): on a step with ``done`` and
   ``TimeLimit.truncated``, the reward is replaced by ``r + gamma V(terminal_observation)``
   (SB3 issue #633); GAE then cuts at the episode boundary. So the value target of a
   truncated step is bootstrapped as if the episode went on, and that of a failing step
   is ``r`` alone. The end of a rollout (every ``n_steps``) bootstraps with ``V`` of the
   next observation.
5. SAC (``OffPolicyAlgorithm._store_transition`` and ``ReplayBuffer``): the transition
   stores ``terminal_observation`` as ``s'``; the buffer's ``handle_timeout_termination``
   (on by default) records the ``TimeLimit.truncated`` flag, and sampling returns
   ``done * (1 - timeout)``. So in the TD target above ``d = 0`` after truncation
   (bootstrap from ``s'``) and ``d = 1`` after a fall. With ``n_steps > 1`` (the tuned
   setting) SB3's ``NStepReplayBuffer`` sums up to n discounted rewards, stops at the
   first fall or truncation, and bootstraps with ``gamma^k`` from the last ``s'`` unless
   that step was a fall (the same ``done * (1 - timeout)``). These n-step targets use
   the behaviour policy's actions without correction and leave out the entropy terms of
   the intermediate steps: a bias SB3 accepts for faster propagation of values.

Timing. ``train`` measures wall-clock seconds of training (environment steps and
gradient updates) and leaves out the time spent on evaluation, from the start of
``learn`` (after the model is built) to each evaluation. Seeds fix the curve on one
machine (CPU, one torch thread); another machine or library version may differ.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import math
import re
import textwrap
import time
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import stable_baselines3
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from helpers.envs import ENV_ID, MAX_EPISODE_STEPS, make

Algo = Literal["ppo", "sac"]
SettingsName = Literal["default", "tuned"]

ALGOS: tuple[str, ...] = ("ppo", "sac")
SETTINGS_NAMES: tuple[str, ...] = ("default", "tuned")
SOLVED_RETURN = 475.0
"""The usual "solved" threshold for 500-step CartPole: mean deterministic return >= 475."""
EVAL_ENVS = 10
"""Evaluation episodes run on up to this many copies of the env at once (one batched forward pass per step)."""

_ACTIVATIONS: dict[str, type[torch.nn.Module]] = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}


# ---------------------------------------------------------------------------- configs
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


@dataclass(frozen=True)
class PPOConfig:
    """SB3 ``PPO("MlpPolicy", ...)`` settings (Schulman et al. 2017); field defaults are SB3's."""

    learning_rate: float = 3e-4
    """Adam step size, shared by the actor and the critic."""
    n_steps: int = 2048
    """Env steps collected per env between two updates (the rollout length)."""
    batch_size: int = 64
    """Transitions per minibatch in each gradient step of an update."""
    n_epochs: int = 10
    """Passes over the rollout per update."""
    gamma: float = 0.99
    """Discount factor of the returns and of the value targets."""
    gae_lambda: float = 0.95
    """GAE(lambda): 0 gives one-step TD advantages, 1 Monte Carlo returns minus V(s)."""
    clip_range: float = 0.2
    """epsilon of the clipped surrogate: the probability ratio is clipped to [1 - eps, 1 + eps]."""
    ent_coef: float = 0.0
    """Weight of the entropy bonus in the loss."""
    vf_coef: float = 0.5
    """Weight of the value-function loss in the loss."""
    max_grad_norm: float = 0.5
    """Gradient norm clipping threshold."""
    use_sde: bool = False
    """State-dependent exploration noise (gSDE) instead of independent Gaussian noise per step."""
    log_std_init: float = 0.0
    """Initial log standard deviation of the Gaussian policy (learned, state-independent)."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layer sizes of the actor and, separately, of the critic."""
    activation: str = "tanh"
    """Activation of the hidden layers: "tanh" or "relu"."""
    n_envs: int = 1
    """Copies of the env stepped in turn (DummyVecEnv, one process); a rollout holds n_steps * n_envs steps."""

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

    learning_rate: float = 3e-4
    """Adam step size of the actor, the critics and the temperature."""
    buffer_size: int = 1_000_000
    """Capacity of the replay buffer, in transitions."""
    learning_starts: int = 100
    """Env steps of uniformly random actions before the first gradient step."""
    batch_size: int = 256
    """Transitions sampled from the buffer per gradient step."""
    tau: float = 0.005
    """Polyak coefficient of the target critics: Q' <- tau Q + (1 - tau) Q'."""
    gamma: float = 0.99
    """Discount factor of the TD target."""
    train_freq: int = 1
    """Env steps between two training phases."""
    gradient_steps: int = 1
    """Gradient steps per training phase (so gradient_steps / train_freq updates per env step)."""
    n_steps: int = 1
    """Rewards summed in the TD target (n-step return, cut at a fall or a truncation); 1 is SAC's one-step target."""
    ent_coef: str | float = "auto"
    """Temperature alpha: a number, or "auto" to learn it (start value with "auto_0.1")."""
    target_entropy: str | float = "auto"
    """Entropy the learned temperature aims at; "auto" is -dim(action) = -1."""
    use_sde: bool = False
    """State-dependent exploration noise (gSDE) instead of independent Gaussian noise per step."""
    net_arch: tuple[int, ...] = (256, 256)
    """Hidden layer sizes of the actor and of each of the two critics."""
    activation: str = "relu"
    """Activation of the hidden layers: "relu" or "tanh"."""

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
_ALGO_CLASSES: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC}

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


def _check_algo(algo: Any) -> str:
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {list(ALGOS)}, got {algo!r}")
    return str(algo)


def get_config(
    algo: Algo, settings: SettingsName | Config = "default", overrides: dict[str, Any] | None = None
) -> Config:
    """The config of ``algo`` for a named setting (or a config given as is), with ``overrides`` applied.

    ``overrides`` maps field names of :class:`PPOConfig`/:class:`SACConfig` to values,
    e.g. ``{"learning_rate": 1e-3}``; an unknown name raises a ``ValueError``.
    ``get_config(run.algo, "default", run.config)`` rebuilds the config of an :class:`SB3Run`.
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
        values = {k: tuple(v) if k == "net_arch" and isinstance(v, list) else v for k, v in overrides.items()}
        config = dataclasses.replace(config, **values)
    return config


def field_docs(cls: type) -> dict[str, str]:
    """The one-line docstring under each field of a dataclass, read from its source."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs: dict[str, str] = {}
    for prev, node in zip(body, body[1:], strict=False):
        if (
            isinstance(prev, ast.AnnAssign)
            and isinstance(prev.target, ast.Name)
            and isinstance(node, ast.Expr)
            and isinstance(node.value, ast.Constant)
            and isinstance(node.value.value, str)
        ):
            docs[prev.target.id] = " ".join(node.value.value.split())
    return docs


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
    (``changed`` is ``"*"`` where tuned differs from SB3's default). ``algo=None``
    gives the rows of both algorithms, PPO first.
    """
    algos = ALGOS if algo is None else (_check_algo(algo),)
    rows: list[dict[str, str]] = []
    for a in algos:
        cls = _CONFIG_CLASSES[a]
        docs = field_docs(cls)
        default, tuned = SETTINGS[a]["default"], SETTINGS[a]["tuned"]
        for f in dataclasses.fields(cls):
            d, t = getattr(default, f.name), getattr(tuned, f.name)
            rows.append(
                {
                    "algo": a.upper(),
                    "setting": f.name,
                    "default": _show(d),
                    "tuned": _show(t),
                    "changed": "*" if d != t else "",
                    "meaning": docs.get(f.name, ""),
                }
            )
    return rows


def format_table(rows: list[dict[str, str]], columns: tuple[str, ...] | None = None) -> str:
    """A Markdown table of ``rows`` (a list of dicts with the same keys), for ``IPython.display.Markdown``."""
    if not rows:
        raise ValueError("format_table needs at least one row")
    cols = tuple(rows[0]) if columns is None else columns
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    lines += ["| " + " | ".join(str(r[c]) for c in cols) + " |" for r in rows]
    return "\n".join(lines)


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
    ``evaluate_policy`` gives each copy a fixed share of the episodes, so short episodes are
    not over-represented, and asks the policy for all the copies' actions in one call: with
    10 copies, 7.4 times less wall time than one env at a time (``benchmarks/eval_speed.py``).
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
        settings: ``"default"`` (SB3's defaults), ``"tuned"`` (ours, see :data:`SETTINGS`),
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


__all__ = [
    "ALGOS",
    "ENV_ID",
    "EVAL_ENVS",
    "MAX_EPISODE_STEPS",
    "SETTINGS",
    "SETTINGS_NAMES",
    "SOLVED_RETURN",
    "EvalCallback",
    "PPOConfig",
    "SACConfig",
    "SB3Run",
    "field_docs",
    "format_table",
    "get_config",
    "make_eval_env",
    "make_model",
    "settings_table",
    "train",
]
