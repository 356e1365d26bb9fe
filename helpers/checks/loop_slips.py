"""Notebook 02's REINFORCE loop (exercise 3) as a table of steps, and the usual slips as changes to that table.

``RIGHT`` is the solved exercise cell step by step: ``play(config, seed, episodes)`` runs it and gives
``train``'s returns. A slip replaces some of its steps (``SLIPS``): ``play(..., slip="sign")`` is the loop
with that one slip. The check of exercise 3 (``helpers.checks.nb02``) replays the slips that have a hint
(``Slip.hint``) and names the one whose returns the student's loop gives; the slips without a hint it names
another way (the error they raise, the resets, actions and steps it watches, the form of what the loop
returns). The tests run every slip of the table as a wrong answer and expect its hint.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import numpy as np
import torch

from helpers.checks import Hint
from helpers.policies import ValueBaseline
from helpers.registry import POLICIES, make_policy
from helpers.reinforce import ReinforceConfig
from helpers.reinforce import reinforce_loss as reference_reinforce_loss
from helpers.returns import discounted_returns as reference_discounted_returns
from helpers.wrappers import make_env

__all__ = ["RIGHT", "SLIPS", "Run", "Seen", "Slip", "error_hint", "play", "replays", "reset_hint", "rng_hint",
           "watching"]

Step = Callable[..., Any]
Tools = tuple[Callable[..., Any], Callable[..., Any]]
"""The notebook's ``discounted_returns`` and ``reinforce_loss`` the loop calls (the references, or a student's)."""


@dataclass
class Run:
    """What the loop works with: the cell's given lines, then the current episode's lists and tensors.

    ``do`` is the table of steps this run takes (``RIGHT``, with one slip's steps put in).
    """

    config: ReinforceConfig
    seed: int
    do: Mapping[str, Step]
    tools: Tools = (reference_discounted_returns, reference_reinforce_loss)
    env: Any = None
    policy: Any = None
    opt: Any = None
    rng: Any = None
    value: Any = None
    value_opt: Any = None
    episode_returns: list = field(default_factory=list)
    running: Any = 0.0  # the "graph kept" slip's sum of the losses
    episode: int = 0
    done: bool = False
    obs: Any = None
    states: list = field(default_factory=list)  # (the "lists kept" slip: created once, outside the loop)
    zs: list = field(default_factory=list)
    rewards: list = field(default_factory=list)
    G: Any = None
    G_t: Any = None
    states_t: Any = None
    log_probs: Any = None
    values: Any = None
    value_loss: Any = None
    loss: Any = None


def set_up(run: Run) -> None:
    """The cell's given lines (``training_setup``): the seeds, the env, the policy, its optimiser, the critic."""
    config = run.config
    torch.manual_seed(run.seed)
    run.rng = np.random.default_rng(run.seed)
    run.env = make_env(config.env_id, config.env_kwargs, config.wrappers)
    n_obs = int(np.prod(run.env.observation_space.shape))
    run.policy = make_policy(config.policy, n_obs=n_obs, **config.policy_kwargs)
    run.opt = torch.optim.Adam(run.policy.parameters(), lr=config.lr)
    if config.baseline == "value":
        run.value = ValueBaseline(n_obs)
        run.value_opt = torch.optim.Adam(run.value.parameters(), lr=config.value_lr)


# ------------------------------------------------------------------ the steps
def reset(run: Run, seed: Callable[[Run], int | None] = lambda run: run.seed if run.episode == 0 else None) -> None:
    """The first episode from the seeded reset, each later one from a reset without a seed (``seed`` says which)."""
    s = seed(run)
    run.obs, _ = run.env.reset() if s is None else run.env.reset(seed=s)


def extra_reset(run: Run) -> None:
    """A seeded reset before the loop, then an unseeded one at the start of every episode."""
    if run.episode == 0:
        run.env.reset(seed=run.seed)
    run.obs, _ = run.env.reset()


def clear_lists(run: Run) -> None:
    run.states, run.zs, run.rewards = [], [], []


def clear(run: Run) -> None:
    clear_lists(run)
    run.done = False


def play_episode(run: Run) -> None:
    """One episode: act, step, store the state the action was chosen in, its z and the reward."""
    rng = run.do["rng"](run)
    while not run.done:
        z, action = run.do["act"](run, rng)
        before = run.obs
        run.obs, reward, terminated, truncated, _ = run.env.step(action)
        run.states.append(run.do["stored"](before, run.obs))
        run.zs.append(z)
        run.rewards.append(reward)
        run.done = run.do["done"](terminated, truncated)
        run.do["each_step"](run)


def deterministic(run: Run, rng: np.random.Generator) -> tuple[Any, Any]:
    z = action = run.policy.deterministic(run.obs)
    return z, action


def returns_to_go(run: Run, gamma: float | None = None) -> None:
    """G from the notebook's discounted_returns (with ``gamma`` for config.gamma, for the gamma slips)."""
    run.G = run.tools[0](run.rewards, run.config.gamma if gamma is None else gamma)


def total_return(run: Run) -> None:
    run.G = np.full(len(run.rewards), float(np.sum(run.rewards)))


def log_probs(run: Run, dtype: torch.dtype = torch.float32, flat: bool = False, grad: bool = True) -> None:
    """The states as a tensor (of ``dtype``), the z's (flattened to (T,) if ``flat``), log pi (under no_grad if not
    ``grad``) and G as a tensor."""
    run.states_t = torch.as_tensor(np.asarray(run.states), dtype=dtype)
    zs = np.asarray(run.zs)
    zs_t = torch.as_tensor(zs.reshape(-1) if flat else zs, dtype=torch.float32)
    with torch.no_grad() if not grad else contextlib.nullcontext():
        run.log_probs = run.policy.log_prob(run.states_t, zs_t)
    run.G_t = torch.as_tensor(run.G)


def mse(err: torch.Tensor) -> torch.Tensor:
    return (err**2).mean()


def critic(run: Run, loss: Callable[[torch.Tensor], torch.Tensor] = mse, zero_grad: bool = True, step: bool = True,
           again: bool = False) -> None:
    """The critic's values and its update: ``loss`` of the errors, with or without zero_grad and step; with
    ``again`` the values are computed again after the step."""
    if run.value is None:
        return
    run.values = run.value(run.states_t)
    run.value_loss = loss(torch.as_tensor(run.G, dtype=torch.float32) - run.values)
    if step:
        if zero_grad:
            run.value_opt.zero_grad()
        run.value_loss.backward()
        run.value_opt.step()
    if again:
        run.values = run.value(run.states_t)


def loss(run: Run, b: float | None = None, sign: float = 1.0) -> None:
    """The notebook's reinforce_loss (``b`` for config.baseline_value: the "b 20" slip; ``sign`` -1 flips it)."""
    b = run.config.baseline_value if b is None else b
    run.loss = sign * run.tools[1](run.log_probs, run.G_t, run.config.baseline, b, run.values)


def unbiased_std_loss(run: Run) -> None:
    w = (run.G_t - run.G_t.mean()) / (run.G_t.std() + 1e-8)
    run.loss = -(run.log_probs * w.float()).mean()


def values_not_detached_loss(run: Run) -> None:
    run.loss = -(run.log_probs * (run.G_t.float() - run.values)).mean()


def update(run: Run, order: tuple[str, ...] = ("zero_grad", "backward", "step")) -> None:
    """The policy's update, its calls in ``order`` (a slip leaves one out or swaps two)."""
    for call in order:
        run.loss.backward() if call == "backward" else getattr(run.opt, call)()


def joint_update(run: Run) -> None:
    """One backward through the policy's and the critic's losses, both steps, then the sync."""
    run.opt.zero_grad()
    run.value_opt.zero_grad()
    (run.loss + run.value_loss).backward()
    run.opt.step()
    run.value_opt.step()
    run.policy.sync()


def graph_kept(run: Run) -> None:
    run.running = run.running + run.loss
    run.opt.zero_grad()
    run.running.backward()
    run.opt.step()


def sync_before_step(run: Run) -> None:
    run.opt.zero_grad()
    run.loss.backward()
    run.policy.sync()
    run.opt.step()


def record(run: Run, what: Callable[[Run], Any] = lambda run: float(np.sum(run.rewards))) -> None:
    run.episode_returns.append(what(run))


def nothing(*args: Any) -> None:
    return None


RIGHT: dict[str, Step] = {
    "episodes": lambda run, episodes: episodes,
    "reset": reset,
    "clear": clear,
    "play": play_episode,
    "rng": lambda run: run.rng,
    "act": lambda run, rng: run.policy.sample(run.obs, rng),
    "stored": lambda before, after: before,
    "done": lambda terminated, truncated: terminated or truncated,
    "each_step": nothing,
    "returns": returns_to_go,
    "log_probs": log_probs,
    "critic": critic,
    "loss": loss,
    "update": update,
    "sync": lambda run: run.policy.sync(),
    "record": record,
    "result": lambda run: run.episode_returns,
}
"""The solved exercise cell, step by step."""

EPISODE = ("reset", "clear", "play", "returns", "log_probs", "critic", "loss", "update", "sync", "record")
"""The steps of ``RIGHT`` each episode takes, in this order."""


def _always(config: ReinforceConfig) -> bool:
    return True


@dataclass(frozen=True)
class Slip:
    """A usual slip of the loop: the steps of ``RIGHT`` it does otherwise, and its hint if the check replays it.

    ``baseline``: the slip changes the loop only for this baseline (with another it is the right loop).
    ``shows(config)``: whether the slip can change the returns with ``config`` (a hard-coded 0.98 cannot when
    ``config.gamma`` is 0.98), so that the check replays it only there.
    """

    steps: Mapping[str, Step]
    hint: Hint | None = None
    baseline: str | None = None
    shows: Callable[[ReinforceConfig], bool] = _always


def _gamma_is_not(g: float) -> Callable[[ReinforceConfig], bool]:
    return lambda config: abs(config.gamma - g) > 1e-9


def _gamma_slip(g: float) -> Slip:
    return Slip({"returns": partial(returns_to_go, gamma=g)}, Hint(
        "the returns-to-go use a discount written into the loop, not the one of the config it was given",
        f"the discount given to discounted_returns: {g}, while this case's config has another",
        "discounted_returns(rewards, config.gamma)"), shows=_gamma_is_not(g))


NO_STEP = Hint("the policy's weights never change: its gradient is computed but never used for a step",
               "the update: no opt.step(), or an opt.zero_grad() between backward() and step() that erases the "
               "gradient before the step uses it", "opt.zero_grad(), then loss.backward(), then opt.step(), in "
                                                   "this order, in every episode")
NO_SYNC = Hint("the policy kept acting with its initial weights: the copy of its network it acts with was never "
               "refreshed", "after the step: nothing copies the new weights into the numpy copy the policy acts "
                            "with (section 1)", "policy.sync() after opt.step(), in every episode")
VALUE_NOT_DETACHED = Hint(
    "the critic also learns from the policy's loss: for the policy the weights are constants, and the critic "
    "learns from its own loss alone", "the values in the policy's loss still carry the critic's gradient",
    "give the policy's loss values.detach() (as your reinforce_loss does); the critic's loss is the mean of "
    "(G_t - V(s_t))^2")
CRITIC_SQUARED = Hint("the critic's loss is not the mean squared error between the returns and the values",
                      "the critic's loss: its errors are not squared (an absolute value, or the errors as they are)",
                      "value_loss = ((torch.as_tensor(G, dtype=torch.float32) - values) ** 2).mean()")
RECORD_FIX = "episode_returns.append(float(np.sum(rewards))), after the episode has ended"


def _seed_plus_episode(run: Any) -> int:
    return run.seed + run.episode  # seed arithmetic: the student's slip this entry replays

SLIPS: dict[str, Slip] = {
    # the episodes
    "deterministic": Slip({"act": deterministic}, Hint(
        "the loop acts without exploring: training draws every action from the policy's distribution, not its mean",
        "the line that picks the action: policy.deterministic", "z, action = policy.sample(obs, rng), and keep z "
                                                                "for log_prob")),
    "state after": Slip({"stored": lambda before, after: after}, Hint(
        "each action's log-probability is taken in the state it led to, not in the state it was chosen in",
        "where the states are stored: after env.step(action) has replaced obs",
        "states.append(obs) before obs, reward, ... = env.step(action)")),
    "lists kept": Slip({"clear": lambda run: setattr(run, "done", False)}, Hint(
        "each update and each return count the earlier episodes too: an episode's update uses that episode alone",
        "the lists of states, actions and rewards: they carry over from episode to episode (created once, before "
        "the loop)", "states, zs, rewards = [], [], [] at the start of each episode")),
    "ignore truncated": Slip({"done": lambda terminated, truncated: terminated}, Hint(
        "your episodes run past the env's time limit: an episode ends when the pole falls or when its time is up",
        "the condition that ends the episode: it looks at terminated only", "done = terminated or truncated"),
        shows=lambda config: "max_episode_steps" in config.env_kwargs),
    "unseeded reset": Slip({"reset": partial(reset, seed=lambda run: None)}),  # the resets say it
    "reset seed 0": Slip({"reset": partial(reset, seed=lambda run: 0 if run.episode == 0 else None)}),
    "reseed every episode": Slip({"reset": partial(reset, seed=lambda run: run.seed)}),
    "reseed with seed + episode": Slip({"reset": partial(reset, seed=_seed_plus_episode)}),
    "no reset": Slip({"reset": lambda run: reset(run) if run.episode == 0 else None}),  # the env's error says it
    "extra reset": Slip({"reset": extra_reset}),
    "done set once": Slip({"clear": clear_lists}),  # the steps it watches say it: an episode with none
    "own rng": Slip({"rng": lambda run: run.__dict__.setdefault("own_rng", np.random.default_rng())}),  # a rerun
    "rng per episode": Slip({"rng": lambda run: np.random.default_rng(run.seed)}),  # the actions' rngs say it
    # the returns-to-go and the loss
    "gamma 1": Slip({"returns": partial(returns_to_go, gamma=1.0)}, Hint(
        "the returns-to-go are not discounted: the loop must take every setting from the config it was given",
        "the discount given to discounted_returns: 1", "discounted_returns(rewards, config.gamma)"),
        shows=_gamma_is_not(1.0)),
    "gamma 0.98": _gamma_slip(0.98),
    "gamma 0.99": _gamma_slip(0.99),
    "total return": Slip({"returns": total_return}, Hint(
        "every step is weighted by the whole episode's return: REINFORCE weighs each action by the return that "
        "follows it", "the weights: the returns-to-go are replaced by the sum of all the episode's rewards",
        "G = discounted_returns(rewards, config.gamma), the return-to-go from each step t on")),
    "b 20": Slip({"loss": partial(loss, b=20.0)}, Hint(
        "the constant baseline is written into the loop, not taken from the config it was given",
        "the b given to reinforce_loss: 20, while this case's config.baseline_value is another",
        "reinforce_loss(..., config.baseline, config.baseline_value, values)"), baseline="constant",
        shows=lambda config: config.baseline_value != 20.0),
    "z flat": Slip({"log_probs": partial(log_probs, flat=True)}, Hint(
        "the log-probabilities are taken of actions of the wrong shape, so each step's log-probability mixes "
        "every step's action", "the actions given to log_prob have shape (T,), not (T, 1) like the states: "
        "against the (T, 1) means they broadcast into a T x T table",
        "zs_t = torch.as_tensor(np.asarray(zs), dtype=torch.float32), the z's as policy.sample returned them")),
    "float64": Slip({"log_probs": partial(log_probs, dtype=torch.float64)}),  # torch's error says it
    "no grad": Slip({"log_probs": partial(log_probs, grad=False)}),  # torch's error says it
    # the update
    "sign": Slip({"loss": partial(loss, sign=-1.0)}, Hint(
        "the update goes the wrong way: it makes the actions with a positive weight less likely",
        "the sign of the loss given to backward(): your reinforce_loss is already the loss to minimise",
        "loss.backward() on the loss as reinforce_loss returns it, with no minus sign")),
    "no zero_grad": Slip({"update": partial(update, order=("backward", "step"))}, Hint(
        "the policy's gradients add up from episode to episode: each update uses this episode's gradient alone",
        "the update: nothing clears the gradients before backward()", "opt.zero_grad() before loss.backward(), "
                                                                      "in every episode")),
    "no step": Slip({"update": partial(update, order=("zero_grad", "backward"))}, NO_STEP),
    "zero_grad between": Slip({"update": partial(update, order=("backward", "zero_grad", "step"))}),  # = no step
    "step before backward": Slip({"update": partial(update, order=("step", "zero_grad", "backward"))}),  # an error
    "graph kept": Slip({"update": graph_kept}),  # torch's error says it
    "no sync": Slip({"sync": nothing}),  # = no step; the syncs it watches say which
    "sync before step": Slip({"update": sync_before_step, "sync": nothing}, Hint(
        "the policy acts one update behind: the copy it acts with is refreshed before its weights change",
        "the order of the update: policy.sync() comes before opt.step()", "opt.step(), then policy.sync()")),
    # the critic
    "unbiased std": Slip({"loss": unbiased_std_loss}, Hint(
        "the normalised weights divide by the spread over T - 1 steps, where the course takes it over the "
        "episode's T steps", "the std of the normalised weights: torch's std divides by T - 1 by default",
        "returns.std(unbiased=False), as np.std and train do"), baseline="normalised"),
    "value not detached": Slip({"critic": partial(critic, step=False), "loss": values_not_detached_loss,
                                "update": joint_update, "sync": nothing}, VALUE_NOT_DETACHED, baseline="value"),
    "value not detached after its step": Slip({"loss": values_not_detached_loss}, baseline="value"),  # an error
    "no critic step": Slip({"critic": partial(critic, step=False)}, Hint(
        "the critic never learns: it needs a step on its own loss in every episode",
        "the critic's update: value_opt.step() is missing",
        "value_opt.zero_grad(), value_loss.backward(), value_opt.step(), in every episode"), baseline="value"),
    "critic no zero_grad": Slip({"critic": partial(critic, zero_grad=False)}, Hint(
        "the critic's gradients add up from episode to episode", "the critic's update: nothing clears its "
        "gradients before its backward()", "value_opt.zero_grad() before value_loss.backward()"), baseline="value"),
    "critic sum": Slip({"critic": partial(critic, loss=lambda err: (err**2).sum())}, Hint(
        "the critic's loss grows with the length of the episode: the course takes the mean over its steps",
        "the critic's loss: a sum of the squared errors, not their mean",
        "value_loss = ((torch.as_tensor(G, dtype=torch.float32) - values) ** 2).mean()"), baseline="value"),
    "critic abs": Slip({"critic": partial(critic, loss=lambda err: err.abs().mean())}, CRITIC_SQUARED,
                       baseline="value"),
    "critic unsquared": Slip({"critic": partial(critic, loss=lambda err: err.mean())}, CRITIC_SQUARED,
                             baseline="value"),
    "values after step": Slip({"critic": partial(critic, again=True)}, Hint(
        "the policy's loss uses the critic's values from after the critic's step, where train uses those from "
        "before it", "the values given to reinforce_loss: computed again after value_opt.step()",
        "values = value(states_t) once, before the critic's step, and give those to reinforce_loss"),
        baseline="value"),
    # what it returns
    "length": Slip({"record": partial(record, what=lambda run: float(len(run.rewards)))}, Hint(
        "the list holds each episode's length, not its return: the two differ when the rewards are not all 1",
        "what is appended after each episode: the number of its steps", RECORD_FIX)),
    "G_0": Slip({"record": partial(record, what=lambda run: float(run.G[0]))}, Hint(
        "the list holds each episode's discounted return, where it should hold the undiscounted one, the sum of "
        "its rewards", "what is appended after each episode: G_0, its discounted return", RECORD_FIX)),
    "config.episodes": Slip({"episodes": lambda run, episodes: run.config.episodes}),  # the count says it
    "append per step": Slip({"each_step": record, "record": nothing}),
    "tensors": Slip({"record": partial(record, what=lambda run: torch.tensor(float(sum(run.rewards))))}),
    "no return": Slip({"result": nothing}),
}
"""Each usual slip: the steps of ``RIGHT`` it does otherwise; the check replays those with a hint."""


def steps_of(config: ReinforceConfig, slip: str | None) -> dict[str, Step]:
    """The table of steps of the loop with ``slip`` (None: the right loop) for ``config``."""
    if slip is None:
        return RIGHT
    s = SLIPS[slip]
    return {**RIGHT, **s.steps} if s.baseline in (None, config.baseline) else RIGHT


def play(config: ReinforceConfig, seed: int, episodes: int, slip: str | None = None,
         tools: Tools | None = None, steps: Mapping[str, Step] | None = None) -> Any:
    """The loop of exercise 3 with one ``slip`` (None: the right loop, ``train``'s returns), calling ``tools``
    (the notebook's two functions; None: the references), with ``steps`` done otherwise on top of the slip's."""
    run = Run(config, seed, {**steps_of(config, slip), **(steps or {})})
    if tools is not None:
        run.tools = tools
    set_up(run)
    for episode in range(run.do["episodes"](run, episodes)):
        run.episode = episode
        for step in EPISODE:
            run.do[step](run)
    run.env.close()
    return run.do["result"](run)


def replays(config: ReinforceConfig) -> list[str]:
    """The slips the check replays with ``config``: those with a hint that can show there."""
    return [name for name, s in SLIPS.items()
            if s.hint is not None and s.baseline in (None, config.baseline) and s.shows(config)]


# ---------------------------------------------- what the check watches, and the hints it gives
@dataclass
class Seen:
    """What the check saw the student's loop do: the seed of every env reset, the env steps after each reset,
    the generators the actions were drawn from, and how often a policy synced."""

    resets: list[int | None] = field(default_factory=list)
    steps: list[int] = field(default_factory=list)
    rngs: list[Any] = field(default_factory=list)
    syncs: int = 0

    def empty_episode(self, finished: bool = True) -> bool:
        """A reset after the first with no step before the next one: neither a reset before the loop nor, once the
        loop has ``finished``, one after its last episode is an episode."""
        return any(n == 0 for n in (self.steps[1:-1] if finished else self.steps[1:]))


@contextlib.contextmanager
def watching(config: ReinforceConfig) -> Iterator[Seen]:
    """Record the env's resets and steps, the policy's syncs and its actions' generators while the student's loop
    runs (the classes, patched briefly)."""
    seen = Seen()
    env_cls = type(make_env(config.env_id, config.env_kwargs).unwrapped)
    policy_cls = POLICIES[config.policy]
    names = ((env_cls, "reset"), (env_cls, "step"), (policy_cls, "sync"), (policy_cls, "sample"))
    saved = [(cls, name, cls.__dict__.get(name)) for cls, name in names]
    reset, step, sync, sample = (getattr(cls, name) for cls, name in names)

    def watched_reset(self: Any, *args: Any, **kwargs: Any) -> Any:
        seen.resets.append(kwargs.get("seed"))
        seen.steps.append(0)
        return reset(self, *args, **kwargs)

    def watched_step(self: Any, *args: Any, **kwargs: Any) -> Any:
        if seen.steps:
            seen.steps[-1] += 1
        return step(self, *args, **kwargs)

    def watched_sync(self: Any) -> None:
        seen.syncs += 1
        sync(self)

    def watched_sample(self: Any, obs: Any, rng: Any, *args: Any, **kwargs: Any) -> Any:
        if not any(r is rng for r in seen.rngs):
            seen.rngs.append(rng)
        return sample(self, obs, rng, *args, **kwargs)

    watchers: tuple[Callable[..., Any], ...] = (watched_reset, watched_step, watched_sync, watched_sample)
    for (cls, name), watched in zip(names, watchers, strict=True):
        setattr(cls, name, watched)
    try:
        yield seen
    finally:
        for cls, name, original in saved:
            if original is None:
                delattr(cls, name)
            else:
                setattr(cls, name, original)


EMPTY_EPISODE = Hint(
    "an episode had no steps at all, so there was nothing to learn from: each episode plays until the env says it "
    "is over", "the flag that ends the episode's while loop: it is set to False once, before the loop over the "
               "episodes, so from the second episode on it is already True",
    "done = False at the start of every episode, with the empty lists: states, zs, rewards, done = [], [], [], False")
BACKWARD_ORDER = "in each episode: the loss, then opt.zero_grad(), loss.backward(), opt.step(), policy.sync()"


def error_hint(exc: RuntimeError, config: ReinforceConfig) -> Hint | None:
    """A hint for the errors torch and the env raise at the usual slips, or None."""
    msg = str(exc)
    if "backward through the graph a second time" in msg or "modified by an inplace operation" in msg:
        if config.baseline == "value" and "inplace" in msg:
            return Hint("the gradient of a loss ran through the critic's weights after the critic's step had changed "
                        "them: for the policy the values are constants", "the critic's update, or the policy's loss "
                                                                        "reaching the critic through the values",
                        "the critic's backward() before value_opt.step(), and values.detach() in the policy's loss "
                        "(as your reinforce_loss does)")
        if config.baseline == "value":
            return VALUE_NOT_DETACHED
        if "inplace" in msg:
            return Hint("the gradient was computed through weights that the optimiser's step had already changed",
                        "the order of the update: step() before backward(), or a graph kept from an earlier episode",
                        BACKWARD_ORDER)
        return Hint("an earlier episode's graph is still part of this episode's loss: each update uses its own "
                    "episode alone", "a running sum of the losses over the episodes, or log-probabilities kept "
                                     "from an earlier episode",
                    "build each episode's loss from policy.log_prob(states_t, zs_t) of that episode, and call "
                    "backward() on it alone")
    if "does not require grad" in msg:
        return Hint("the loss carries no gradient, so the update cannot change the policy",
                    "the log-probabilities: computed under torch.no_grad(), detached, or through numpy",
                    "policy.log_prob(states_t, zs_t) as it is, with its gradient, into reinforce_loss")
    if "dtype" in msg and ("Double" in msg or "double" in msg):
        return Hint("numbers of double precision met the policy's single-precision weights",
                    "the states or the z's given to log_prob: float64 tensors, as numpy arrays are",
                    "torch.as_tensor(np.asarray(states), dtype=torch.float32), and the same for the z's")
    if "episode has terminated" in msg:
        return Hint("the env was not reset between episodes, so an episode starts after the end of the last one",
                    "the start of each episode: there is no env.reset()",
                    "obs, _ = env.reset(seed=seed) if episode == 0 else env.reset(), at the start of every episode")
    return None


RESET_EACH_EPISODE = ("the episodes do not follow on from one another as train's do: the env is reseeded at every "
                      "episode")


def reset_hint(resets: list[int | None], seed: int, episodes: int) -> Hint | None:
    """The hint if the env was not reset as ``train`` does (seed=seed first, then no seed), else None."""
    later = [s for s in resets[1:] if s is not None]
    fix = "reset with seed=seed for the first episode only, and with env.reset() (no seed) after it"
    if not resets:
        return None
    if resets[0] is None:
        return Hint("the first episode starts where chance puts it: the env's first reset is not seeded",
                    "the first env.reset() has no seed", fix)
    if resets[0] != seed:
        return Hint("the first episode starts from another seed than the one the loop was given",
                    f"the first reset used seed={resets[0]}, not the seed argument (= {seed} here)", fix)
    if len(resets) == episodes + 1 and not later:
        return Hint("the first episode does not start from the seeded reset: the env is reset once more than there "
                    "are episodes", f"{len(resets)} resets for {episodes} episodes: the seeded one is followed by "
                                    "another before the first step", fix + ", one reset per episode")
    if later and all(s == seed for s in later):
        return Hint(RESET_EACH_EPISODE + ", so every episode starts from the same state",
                    "the later resets: every episode was reset with seed=seed", fix)
    if later:
        return Hint(RESET_EACH_EPISODE + ", so the later episodes do not start where train's start",
                    f"the later resets have seeds of their own ({', '.join(map(str, later[:3]))}...)", fix)
    return None


def rng_hint(seen: Seen, episodes: int) -> Hint | None:
    if len(seen.rngs) < 2:
        return None
    return Hint("the action noise starts over: the random generator of the actions is made anew during training, so "
                "the episodes do not draw train's noise", f"the rng given to policy.sample: {len(seen.rngs)} "
                                                          f"different generators over {episodes} episodes",
                "create no generator in the loop: give policy.sample the rng training_setup returns, in every "
                "episode")


UNSEEDED = Hint("two runs from the same seed gave different returns: something in the loop is not seeded",
                "the actions' noise: some draw does not come from the rng made from seed",
                "draw every action with policy.sample(obs, rng), with the rng training_setup made from seed, and "
                "nothing else at random")
