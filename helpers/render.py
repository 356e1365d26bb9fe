"""Episodes played inside the notebook, with no ffmpeg and no display.

The animation is matplotlib's JavaScript HTML player (``to_jshtml``): the
frames are embedded as PNGs with play/pause/step controls, so it works in
JupyterLab, in an exported HTML file and in a headless test.
"""

from __future__ import annotations

import matplotlib

from helpers.rollout import Episode, Policy, rollout

matplotlib.rcParams["animation.embed_limit"] = 60.0  # MB; a 200-frame episode is ~5 MB

import gymnasium as gym  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
from IPython.display import HTML  # noqa: E402
from matplotlib import animation  # noqa: E402


def animate_frames(
    frames: list, fps: int = 50, every: int = 2, title: str | None = None
) -> HTML:
    """An HTML/JavaScript player of RGB frames (every ``every``-th frame shown)."""
    if not frames:
        raise ValueError("no frames to animate: roll out with render=True")
    shown = frames[::every]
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
) -> HTML:
    """Roll out ``policy`` once (short by default) and return an inline player.

    ``env`` defaults to ``ContinuousCartPole-v0`` with ``render_mode="rgb_array"``.
    """
    from helpers.envs import make

    env = env if env is not None else make(render_mode="rgb_array")
    episode: Episode = rollout(env, policy, seed=seed, max_steps=max_steps, render=True)
    label = title or f"return {episode.ret:.0f} in {episode.length} steps"
    return animate_frames(episode.frames, fps=env.metadata.get("render_fps", 50), every=every, title=label)
