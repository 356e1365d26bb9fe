"""A small one-step actor-critic (Sutton & Barto, section 13.5), batched, on the course's env.

The critic V_w(s) replaces REINFORCE's Monte-Carlo return by a one-step
bootstrapped target, and the TD error is the advantage of the actor:

    delta_t = r_t + gamma V_w(s_{t+1}) (1 - terminated_t) - V_w(s_t)      (one-step TD advantage)
    critic: minimise  mean_t (r_t + gamma V_w(s_{t+1}) (1 - terminated_t) - V_w(s_t))^2
            (semi-gradient: the target is held fixed)
    actor:  minimise  -mean_t delta_t log pi_theta(a_t | s_t)   (delta_t held fixed)

``terminated_t`` is 1 only when the pole fell or the cart left the track. The
500-step time limit (``truncated``) is not a failure: the state after it is as
good as any balanced state, so the target bootstraps there, with V_w of the
real last observation (not of the next episode's first one).

Box of Sutton & Barto, batched: instead of one update per step, the agent acts
``n_steps`` times with a numpy copy of the policy (helpers/policies.py), across
episode boundaries, then takes one Adam step of each loss on the batch. Shapes
for a batch of N transitions: ``obs, next_obs (N, 4)``, ``z (N, 1)``,
``rewards, terminated (N,)``, ``values, next_values, delta (N,)``.

During training the deterministic policy (action = the Gaussian's mean) is
evaluated every ``eval_every`` env steps (``helpers.evaluation.Evaluator``), with a clock
that stops while it evaluates, on the same evaluation episodes as ``helpers.sb3``'s
(:class:`EvalCopies`: one copy of the env per episode, seeded as SB3's evaluation copies
are), so curves over env steps and over wall seconds compare with those of PPO and SAC.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from functools import partial
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
import torch
from tqdm.auto import tqdm

from helpers import seeds
from helpers.evaluation import SOLVED_RETURN, Evaluator, course_test, run_episode
from helpers.policies import Policy, ValueBaseline
from helpers.registry import make_policy
from helpers.results import TrainResult
from helpers.wrappers import make_env


# --------------------------------------------------------------------- the TD advantage
def td_advantage(
    rewards: np.ndarray,
    values: np.ndarray,
    next_values: np.ndarray,
    terminated: np.ndarray,
    truncated: np.ndarray,
    gamma: float,
) -> np.ndarray:
    """One-step TD advantage delta_t = r_t + gamma V(s_{t+1}) (1 - terminated_t) - V(s_t), shape (N,).

    Only ``terminated`` (the pole fell, the cart left the track) stops the
    bootstrap. ``truncated`` (the 500-step time limit) does not: the state
    after it is as good as any balanced state, so the target keeps
    gamma V(s_{t+1}), with ``next_values[t]`` the value of the real last
    observation. When both are set (a fall on the last allowed step) the fall
    decides. ``truncated`` is taken to make that choice explicit; it changes
    nothing in the formula.
    """
    if not 0.0 <= gamma <= 1.0:
        raise ValueError(f"gamma must be in [0, 1], got {gamma}")
    r = np.asarray(rewards, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    v_next = np.asarray(next_values, dtype=np.float64)
    term, trunc = np.asarray(terminated), np.asarray(truncated)
    if r.ndim != 1 or not (r.shape == v.shape == v_next.shape == term.shape == trunc.shape):
        raise ValueError(
            "rewards, values, next_values, terminated and truncated must all have shape (N,), got "
            f"{r.shape}, {v.shape}, {v_next.shape}, {term.shape}, {trunc.shape}"
        )
    return r + gamma * v_next * (1.0 - term.astype(np.float64)) - v


# ----------------------------------------------------------------------------- config
@dataclass(frozen=True)
class ActorCriticConfig:
    """Settings of the batched one-step actor-critic."""

    total_steps: int = 100_000
    """Training budget in env steps."""
    n_steps: int = 32
    """Transitions per update (one Adam step of the actor and one of the critic)."""
    gamma: float = 0.99
    """Discount factor of the TD target."""
    lr: float = 1e-3
    """Adam learning rate of the actor."""
    critic_lr: float = 5e-3
    """Adam learning rate of the critic V_w(s)."""
    critic_hidden: int = 64
    """Hidden units of the critic, Linear(4, h) - ReLU - Linear(h, 1), PyTorch's init."""
    policy: str = "gaussian"
    """Name in ``helpers.registry.POLICIES``."""
    policy_kwargs: dict[str, Any] = field(
        default_factory=lambda: {"hidden": 64, "sigma2": 1.0, "init": "default", "learn_sigma": True}
    )
    """Keyword arguments of the policy: notebook 02's Gaussian, PyTorch's init, a learned sigma from 1."""
    env_id: str = "ContinuousCartPole-v0"
    """Gymnasium id of the environment."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments of ``gymnasium.make``."""
    wrappers: tuple[Any, ...] = ()
    """``(name, kwargs)`` pairs from ``helpers.wrappers.WRAPPERS``."""
    eval_every: int = 2500
    """Env steps between two evaluations of the deterministic policy."""
    eval_episodes: int = 10
    """Deterministic episodes per evaluation."""
    bootstrap_truncation: bool = True
    """Bootstrap at the time limit (right). False treats truncation as a failure (the usual slip), to measure it."""
    target: float = SOLVED_RETURN
    """Mean deterministic return counted as solved."""
    stop_on_target: bool = False
    """Stop training at the first evaluation that reaches ``target``."""
    test_episodes: int = 100
    """Deterministic test episodes after training (the course: 100)."""

    def __post_init__(self) -> None:
        for name in ("total_steps", "n_steps", "critic_hidden", "eval_every", "eval_episodes"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if not isinstance(self.test_episodes, int) or self.test_episodes < 0:
            raise ValueError(f"test_episodes must be a non-negative integer, got {self.test_episodes!r}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {self.gamma}")
        if not (self.lr > 0 and self.critic_lr > 0):
            raise ValueError(f"lr and critic_lr must be positive, got {self.lr}, {self.critic_lr}")

    def to_dict(self) -> dict[str, Any]:
        """Plain data (the cache key), with the layout of the evaluation episodes (``EvalCopies``), which decides
        the curve as much as the settings do."""
        d = asdict(self)
        d["wrappers"] = [list(w) if not isinstance(w, str) else w for w in self.wrappers]
        d["evaluation"] = "copies"
        return d


# ------------------------------------------------------------------------ collecting
class Batch(NamedTuple):
    """N transitions; ``next_obs[t]`` is the observation the step returned, even at an episode's end."""

    obs: np.ndarray  # (N, n)
    z: np.ndarray  # (N, d)
    rewards: np.ndarray  # (N,)
    next_obs: np.ndarray  # (N, n)
    terminated: np.ndarray  # (N,) bool: failures only
    truncated: np.ndarray  # (N,) bool: time limits


class Collector:
    """Steps one env with a policy's numpy copy, across episode boundaries, and keeps the episode returns."""

    def __init__(self, env: Any, seed: int) -> None:
        self.env = env
        self.obs, _ = env.reset(seed=seed)
        self.episode_return = 0.0
        self.episode_length = 0
        self.finished: list[tuple[float, int]] = []  # (return, length) of each finished episode

    def collect(self, policy: Policy, n: int, rng: np.random.Generator) -> Batch:
        """The next ``n`` transitions; an episode that ends is reset and the next one begins."""
        obs, zs, rewards, next_obs, term, trunc = [], [], [], [], [], []
        for _ in range(n):
            z, action = policy.sample(self.obs, rng)
            nxt, r, terminated, truncated, _ = self.env.step(action)
            obs.append(self.obs)
            zs.append(z)
            rewards.append(float(r))
            next_obs.append(nxt)  # the real last observation, also when the episode ends here
            term.append(bool(terminated))
            trunc.append(bool(truncated))
            self.episode_return += float(r)
            self.episode_length += 1
            if terminated or truncated:
                self.finished.append((self.episode_return, self.episode_length))
                self.episode_return, self.episode_length = 0.0, 0
                nxt, _ = self.env.reset()
            self.obs = nxt
        return Batch(np.asarray(obs), np.asarray(zs), np.asarray(rewards), np.asarray(next_obs),
                     np.asarray(term), np.asarray(trunc))


# ------------------------------------------------------------------------ evaluation
class EvalCopies:
    """The evaluation episodes of ``helpers.sb3.train``, for a policy that is no SB3 model.

    SB3's ``evaluate_policy`` with n episodes on n copies of the env (``helpers.sb3.make_eval_env``) runs one
    episode on each copy per evaluation: copy i is reset at the evaluation's start (from
    ``helpers.seeds.evaluation(seed, i)`` the first time, then its random stream runs on), plays its episode, and
    is reset once more by the VecEnv when the episode ends. This class does the same, copy by copy, so that
    evaluation k of every method of notebook 05 starts its n episodes from the same n states.
    """

    def __init__(self, make: Callable[[], gym.Env], episodes: int, seed: int) -> None:
        self.envs = [make() for _ in range(episodes)]
        self.seeds = seeds.first("evaluation", seed, episodes)
        self._seeded = False

    def __call__(self, policy: Any) -> np.ndarray:
        out = np.empty(len(self.envs))
        for i, env in enumerate(self.envs):
            out[i] = run_episode(env, policy, seed=None if self._seeded else self.seeds[i]).ret
            env.reset()  # the VecEnv's automatic reset after an episode: the next evaluation starts after it
        self._seeded = True
        return out

    def close(self) -> None:
        for env in self.envs:
            env.close()


# ------------------------------------------------------------------------ the update
def losses(
    policy: Policy, critic: ValueBaseline, batch: Batch, gamma: float, bootstrap_truncation: bool = True
) -> tuple[torch.Tensor, torch.Tensor]:
    """(actor loss, critic loss) of one batch (module docstring); both are differentiable.

    ``bootstrap_truncation=False`` passes ``terminated or truncated`` as the
    failure flag: the slip whose cost notebook 05 measures.
    """
    obs = torch.as_tensor(batch.obs, dtype=torch.float32)  # (N, n)
    values = critic(obs)  # (N,)
    with torch.no_grad():
        next_values = critic(torch.as_tensor(batch.next_obs, dtype=torch.float32))  # (N,)
    terminated = batch.terminated if bootstrap_truncation else batch.terminated | batch.truncated
    delta = td_advantage(batch.rewards, values.detach().numpy(), next_values.numpy(), terminated, batch.truncated,
                         gamma)
    delta_t = torch.as_tensor(delta, dtype=torch.float32)
    target = delta_t + values.detach()  # r + gamma V(s') (1 - terminated), held fixed (semi-gradient)
    critic_loss = ((target - values) ** 2).mean()
    log_prob = policy.log_prob(obs, torch.as_tensor(batch.z, dtype=torch.float32))  # (N,)
    actor_loss = -(delta_t * log_prob).mean()
    return actor_loss, critic_loss


def critic_values_mean(critic: ValueBaseline, batch: Batch) -> float:
    """Mean V_w(s) over the batch's states (for balanced states it tends to 1 / (1 - gamma))."""
    with torch.no_grad():
        return float(critic(torch.as_tensor(batch.obs, dtype=torch.float32)).mean())


# --------------------------------------------------------------------------- trainer
def train(config: ActorCriticConfig, seed: int = 0, progress: bool = False) -> TrainResult:
    """Train the batched one-step actor-critic with ``config`` from ``seed``; a ``helpers.results.TrainResult``.

    Returns the evaluation curve (``evaluations``; the first point at step 0,
    ``solved_step``/``solved_seconds`` None if never solved), the training
    episodes (``returns``, ``lengths``), ``steps``, ``seconds`` (evaluation
    left out) and the course's test (``test_returns``). In ``extras``: per
    episode ``episode_end_steps`` and ``episode_end_seconds``; per update
    ``critic_losses``, ``values`` (mean V_w(s) over the batch, after the
    update) and ``sigmas`` (the policy's standard deviation); ``stop_reason``
    ("budget" or "target"); ``seed``.

    ``seed`` (0-99) seeds torch and numpy; the env's seeds come from ``helpers.seeds``:
    training from ``training(seed)``, evaluation copy i from ``evaluation(seed, i)`` (seeded
    once, then its stream runs on: :class:`EvalCopies`), test episode i from ``test(seed, i)``.
    """
    torch.set_num_threads(1)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    env = make_env(config.env_id, config.env_kwargs, config.wrappers)
    n_obs = int(np.prod(env.observation_space.shape or ()))
    policy = make_policy(config.policy, n_obs=n_obs, **config.policy_kwargs)
    critic = ValueBaseline(n_obs, config.critic_hidden)
    actor_opt = torch.optim.Adam(policy.parameters(), lr=config.lr, foreach=True)
    critic_opt = torch.optim.Adam(critic.parameters(), lr=config.critic_lr, foreach=True)
    make = partial(make_env, config.env_id, config.env_kwargs, config.wrappers)
    eval_episodes = EvalCopies(make, config.eval_episodes, seed)
    evaluator = Evaluator(eval_episodes, config.eval_every, target=config.target)
    collector = Collector(env, seeds.training(seed))
    log: dict[str, list[float]] = {k: [] for k in (
        "returns", "lengths", "episode_end_steps", "episode_end_seconds", "critic_losses", "values", "sigmas")}

    evaluator.start()
    evaluator(0, policy)  # the curve starts before any update
    steps, stop_reason = 0, "budget"
    bar = tqdm(total=config.total_steps, disable=not progress, desc="actor-critic")
    while steps < config.total_steps:
        n = min(config.n_steps, config.total_steps - steps)
        n_done = len(collector.finished)
        batch = collector.collect(policy, n, rng)
        steps += n
        # --- one Adam step of each loss on the batch
        actor_loss, critic_loss = losses(policy, critic, batch, config.gamma, config.bootstrap_truncation)
        critic_opt.zero_grad()
        critic_loss.backward()
        critic_opt.step()
        actor_opt.zero_grad()
        actor_loss.backward()
        actor_opt.step()
        policy.sync()

        log["critic_losses"].append(float(critic_loss.detach()))
        log["values"].append(float(critic_values_mean(critic, batch)))
        log_sigma = getattr(policy, "log_sigma", None)
        log["sigmas"].append(float(log_sigma.detach().exp()) if isinstance(log_sigma, torch.Tensor) else float("nan"))
        now = evaluator.seconds()
        for ret, length in collector.finished[n_done:]:
            log["returns"].append(ret)
            log["lengths"].append(length)
            log["episode_end_steps"].append(steps)  # at the batch's end: the update that follows it
            log["episode_end_seconds"].append(now)
        bar.update(n)
        if evaluator(steps, policy) and config.stop_on_target:
            stop_reason = "target"
            break
    bar.close()
    train_seconds = evaluator.seconds()
    evaluator.finish(steps, policy)  # the curve ends where training ended
    eval_episodes.close()
    env.close()

    test = sampled = np.array([])
    if config.test_episodes:  # the course's deterministic test, then the policy that acted in training
        test = course_test(make, policy, config.test_episodes, seed)
        sampled = course_test(make, policy, config.test_episodes, seed, deterministic=False)
    extras = {k: v for k, v in log.items() if k not in ("returns", "lengths")}
    return TrainResult(steps=steps, seconds=train_seconds, returns=log["returns"],
                       lengths=[int(n) for n in log["lengths"]], evaluations=evaluator.evaluations,
                       test_returns=test.tolist(), stochastic_test_returns=sampled.tolist(),
                       extras={**extras, "stop_reason": stop_reason, "seed": int(seed)})
