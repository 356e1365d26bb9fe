"""Pictures of episodes: an inline player, and plots of states, forces and returns.

The player is matplotlib's JavaScript HTML animation (``to_jshtml``): the
frames are embedded as PNGs behind play/pause/step controls, so it works in
JupyterLab, in an exported HTML file and in a headless test, with no ffmpeg
and no display. matplotlib draws the buttons' icons with a web font loaded
from a CDN; ``offline_player`` replaces them with inline SVG icons, so the
player holds no external reference and its buttons show without a network.
"""

from __future__ import annotations

import re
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


_SVG = (
    '<svg class="anim-icon" viewBox="0 0 16 16" width="14" height="14" aria-hidden="true" focusable="false">'
    '<path fill="currentColor" d="{d}"/></svg>'
)
ICON_PATHS: dict[str, str] = {
    "fa-play": "M4 2 L14 8 L4 14 Z",
    "fa-play fa-flip-horizontal": "M12 2 L2 8 L12 14 Z",
    "fa-pause": "M3 2 H7 V14 H3 Z M9 2 H13 V14 H9 Z",
    "fa-step-forward": "M2 2 L11 8 L2 14 Z M11 2 H14 V14 H11 Z",
    "fa-step-backward": "M14 2 L5 8 L14 14 Z M2 2 H5 V14 H2 Z",
    "fa-fast-forward": "M1 2 L8 8 L1 14 Z M8 2 L15 8 L8 14 Z",
    "fa-fast-backward": "M15 2 L8 8 L15 14 Z M8 2 L1 8 L8 14 Z",
    "fa-plus": "M7 2 H9 V7 H14 V9 H9 V14 H7 V9 H2 V7 H7 Z",
    "fa-minus": "M2 7 H14 V9 H2 Z",
}
"""The player's icons as SVG paths on a 16 x 16 grid, keyed by the font-awesome classes matplotlib uses."""

_ICON = re.compile(r'<i class="fa ([^"]+)"></i>')
_FONT_LINK = re.compile(r'<link rel="stylesheet"\s+href="https?://[^"]*font-awesome[^"]*">')


def offline_player(html: str) -> str:
    """matplotlib's player with its CDN icon font replaced by inline SVG icons: no external reference left.

    Raises ``RuntimeError`` if matplotlib's template has changed so that an icon or a URL would remain.
    """

    def icon(m: re.Match[str]) -> str:
        if m.group(1) not in ICON_PATHS:
            raise RuntimeError(f"the episode player has an icon with no offline replacement: {m.group(1)!r}")
        return _SVG.format(d=ICON_PATHS[m.group(1)])

    out = _ICON.sub(icon, _FONT_LINK.sub("", html))
    left = re.findall(r"https?://[^\s\"'>]+", out)
    if left or "fa fa-" in out:
        raise RuntimeError(f"the episode player still refers to external resources: {left or 'font-awesome'}")
    return out


def animate_frames(frames: Sequence[np.ndarray], fps: int = 50, every: int = 2, title: str | None = None) -> HTML:
    """An HTML/JavaScript player of RGB frames (every ``every``-th frame shown), with no external resource."""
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
    return HTML(offline_player(html))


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
