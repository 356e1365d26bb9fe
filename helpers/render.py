"""Pictures of episodes: an inline player, and plots of states, forces and returns.

The player is matplotlib's JavaScript HTML animation (``to_jshtml``): the
frames are embedded as PNGs behind play/pause/step controls, so it works in
JupyterLab, in an exported HTML file and in a headless test, with no ffmpeg
and no display.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import HTML
from matplotlib import animation
from matplotlib.figure import Figure

from helpers.rollout import Episode, Policy, rollout

EMBED_LIMIT_MB = 60.0
"""matplotlib's limit on an embedded animation (20 MB by default); a 200-frame episode is about 1 MB."""

TAU = 0.02  # seconds per step of ContinuousCartPole-v0
X_LIMIT = 2.4  # m
THETA_LIMIT_DEG = 12.0


def animate_frames(frames: Sequence[np.ndarray], fps: int = 50, every: int = 2, title: str | None = None) -> HTML:
    """An HTML/JavaScript player of RGB frames (every ``every``-th frame shown)."""
    if len(frames) == 0:
        raise ValueError("no frames to animate: roll out with render=True")
    if every < 1:
        raise ValueError(f"every must be a positive integer, got {every!r}")
    if any(f is None for f in frames):
        raise ValueError("some frames are None: make the env with render_mode='rgb_array'")
    shown = list(frames[::every])
    if (len(frames) - 1) % every:
        shown.append(frames[-1])  # always end on the last state (the fall, if any)
    fig, ax = plt.subplots(figsize=(4.5, 3.0), dpi=72)
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=10)
    image = ax.imshow(shown[0])
    fig.tight_layout()

    def update(i: int) -> list:
        image.set_data(shown[i])
        return [image]

    anim = animation.FuncAnimation(fig, update, frames=len(shown), interval=1000 * every / fps, blit=True)
    with plt.rc_context({"animation.embed_limit": EMBED_LIMIT_MB}):
        html = anim.to_jshtml(default_mode="once")
    plt.close(fig)
    return HTML(html)


def play_episode(
    policy: Policy,
    env: gym.Env | None = None,
    seed: int = 0,
    max_steps: int = 150,
    every: int = 2,
    title: str | None = None,
    options: dict[str, Any] | None = None,
) -> HTML:
    """Roll out ``policy`` once (short by default) and return an inline player.

    ``env`` defaults to ``ContinuousCartPole-v0`` with ``render_mode="rgb_array"``;
    ``options`` goes to ``env.reset`` (e.g. ``{"state": [0, 0, 0.1, 0]}``).
    """
    from helpers.envs import make

    env = env if env is not None else make(render_mode="rgb_array")
    episode: Episode = rollout(env, policy, seed=seed, max_steps=max_steps, render=True, options=options)
    end = "fell" if episode.terminated else ("truncated" if episode.truncated else "stopped")
    label = title or f"return {episode.ret:.0f} in {episode.length} steps ({end})"
    return animate_frames(episode.frames, fps=env.metadata.get("render_fps", 50), every=every, title=label)


def plot_episodes(episodes: Episode | Mapping[str, Episode], title: str | None = None) -> Figure:
    """Cart position, pole angle and force against time, one colour per episode.

    The force panel shows the force the policy requested (dashed,
    ``info["requested_force"]``) and the force the env applied (solid,
    ``info["force"]``); where they differ the env clipped it. Dotted lines are
    the failure limits |x| = 2.4 m and |theta| = 12 deg.
    """
    runs = {"": episodes} if isinstance(episodes, Episode) else dict(episodes)
    if not runs:
        raise ValueError("no episodes to plot")
    fig, axes = plt.subplots(1, 3, figsize=(11, 2.8))
    for i, (name, ep) in enumerate(runs.items()):
        c = f"C{i}"
        t = np.arange(len(ep.states)) * TAU
        prefix = f"{name}: " if name else ""
        axes[0].plot(t, ep.states[:, 0], c=c, label=name or None)
        axes[1].plot(t, np.degrees(ep.states[:, 2]), c=c)
        axes[2].plot(t[1:], ep.actions, c=c, ls="--", lw=1, label=f"{prefix}requested")
        axes[2].plot(t[1:], ep.forces, c=c, lw=1.5, label=f"{prefix}applied")
    for lim in (X_LIMIT, -X_LIMIT):
        axes[0].axhline(lim, ls=":", c="k", lw=0.8)
    for lim in (THETA_LIMIT_DEG, -THETA_LIMIT_DEG):
        axes[1].axhline(lim, ls=":", c="k", lw=0.8)
    axes[0].set(xlabel="time (s)", ylabel="cart position x (m)")
    axes[1].set(xlabel="time (s)", ylabel="pole angle theta (deg)")
    axes[2].set(xlabel="time (s)", ylabel="force F (N)")
    axes[2].legend(fontsize=7)
    if len(runs) > 1:
        axes[0].legend(fontsize=7)
    if title is None and len(runs) == 1:
        ep = next(iter(runs.values()))
        title = f"return {ep.ret:.0f} ({'fell' if ep.terminated else 'did not fall'})"
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def plot_returns(returns: Mapping[str, Sequence[float] | np.ndarray], max_return: float = 500.0) -> Figure:
    """Bar chart of the mean return per policy, with each episode's return as a dot."""
    if not returns:
        raise ValueError("no returns to plot")
    fig, ax = plt.subplots(figsize=(4.5, 3.0))
    for i, (name, values) in enumerate(returns.items()):
        r = np.asarray(values, dtype=np.float64).reshape(-1)
        if r.size == 0:
            raise ValueError(f"no returns for {name!r}")
        ax.bar(i, r.mean(), color=f"C{i}", alpha=0.6)
        ax.plot(np.full(r.size, i) + np.linspace(-0.15, 0.15, r.size), r, "k.", ms=4)
    ax.axhline(max_return, ls=":", c="k", lw=0.8)
    ax.set_xticks(range(len(returns)), list(returns))
    ax.set(ylabel="return (steps survived)", ylim=(0, max_return * 1.08))
    fig.tight_layout()
    return fig
