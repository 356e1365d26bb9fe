"""Rollouts, the inline episode player, episode plots and the widget with its static fallback."""

from __future__ import annotations

import base64
import re

import ipywidgets as W
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import nbformat  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from nbconvert import HTMLExporter  # noqa: E402

import helpers  # noqa: E402
from helpers.render import ICON_PATHS, animate_frames, offline_player, play_episode, plot_episodes, plot_returns  # noqa: E402
from helpers.rollout import (  # noqa: E402
    DEFAULT_GAINS,
    episode_returns,
    linear_controller,
    random_policy,
    rollout,
)
from helpers.widgets import WIDGET_VIEW_MIME, WithStaticFallback, controller_tuner, interactive_plot  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


# ------------------------------------------------------------------- rollout
@pytest.mark.parametrize("seed", range(5))
def test_linear_controller_default_survives_500_steps(seed):
    ep = rollout(helpers.make(), linear_controller(), seed=seed)
    assert ep.length == 500 and ep.ret == 500.0
    assert ep.truncated and not ep.terminated
    assert np.all(np.abs(ep.states[:, 2]) < 12 * 2 * np.pi / 360)


def test_linear_controller_is_k_dot_s():
    k = (0.5, -1.0, 20.0, 3.0)
    s = np.array([0.1, 0.2, -0.03, 0.4])
    a = linear_controller(k)(s)
    assert a.shape == (1,) and a.dtype == np.float32
    assert a[0] == pytest.approx(np.dot(k, s), rel=1e-6)
    assert linear_controller()(s)[0] == pytest.approx(np.dot(DEFAULT_GAINS, s), rel=1e-6)


@pytest.mark.parametrize("gains", [(1.0, 2.0, 30.0), (1.0, 2.0, np.nan, 5.0), "abcd"])
def test_linear_controller_rejects_bad_gains(gains):
    with pytest.raises(ValueError, match="4 finite numbers"):
        linear_controller(gains)


def test_linear_controller_rejects_a_batch():
    with pytest.raises(ValueError, match=r"shape \(4,\)"):
        linear_controller()(np.zeros((2, 4)))


def test_rollout_forces_match_info():
    """Requested and applied forces are the env's info, step by step (clipped at +-1 N)."""
    policy = linear_controller((0.0, 0.0, 100.0, 10.0))  # asks for large forces
    ep = rollout(helpers.make(), policy, seed=3)
    env = helpers.make()
    obs, _ = env.reset(seed=3)
    requested, applied = [], []
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(policy(obs))
        requested.append(info["requested_force"])
        applied.append(info["force"])
        done = term or trunc
    np.testing.assert_array_equal(ep.actions, requested)
    np.testing.assert_array_equal(ep.forces, applied)
    assert ep.clipped.any() and np.all(np.abs(ep.forces) <= 1.0)
    np.testing.assert_array_equal(ep.clipped, np.abs(ep.actions) > 1.0)
    assert ep.states.shape == (ep.length + 1, 4)


def test_rollout_with_a_wider_bound_applies_what_was_asked():
    ep = rollout(helpers.make(force_bound=10.0), linear_controller(), options={"state": [0.0, 0.0, 0.1, 0.0]})
    assert not ep.clipped.any() and np.abs(ep.actions).max() > 1.0
    assert ep.ret == 500.0


def test_rollout_options_start_state_and_max_steps():
    ep = rollout(helpers.make(), linear_controller(), options={"state": [0.0, 0.0, 0.1, 0.0]}, max_steps=7)
    np.testing.assert_array_equal(ep.states[0], [0.0, 0.0, 0.1, 0.0])
    assert ep.length == 7 and not ep.terminated and not ep.truncated


@pytest.mark.parametrize("max_steps", [0, -3])
def test_rollout_rejects_bad_max_steps(max_steps):
    with pytest.raises(ValueError, match="max_steps"):
        rollout(helpers.make(), linear_controller(), max_steps=max_steps)


def test_rollout_render_needs_rgb_array():
    with pytest.raises(ValueError, match="render_mode='rgb_array'"):
        rollout(helpers.make(), linear_controller(), render=True)


def test_random_policy_repeats_with_a_seed_and_falls_fast():
    env = helpers.make()
    a = episode_returns(env, random_policy(env, seed=0), seeds=range(3))
    b = episode_returns(env, random_policy(env, seed=0), seeds=range(3))
    np.testing.assert_array_equal(a, b)
    assert a.shape == (3,) and np.all(a < 200)


def test_episode_returns_rejects_no_seeds():
    with pytest.raises(ValueError, match="seeds"):
        episode_returns(helpers.make(), linear_controller(), seeds=[])


# -------------------------------------------------------------------- player
def _frames_in(html: str) -> list[str]:
    return re.findall(r"data:image/png;base64,([A-Za-z0-9+/=\\\n]+)", html)


def test_play_episode_is_an_animation_with_controls_and_png_frames():
    html = play_episode(linear_controller(), max_steps=20, every=2).data
    assert re.search(r"<img id=\"_anim_img\w+\"", html)
    for control in ("play_animation", "pause_animation", "next_frame", "previous_frame"):
        assert control in html
    assert "new Animation(frames" in html
    frames = _frames_in(html)
    assert len(frames) == 11  # 21 states (start + 20 steps), every second one
    assert base64.b64decode(frames[0].replace("\\\n", "").replace("\n", "")).startswith(PNG_MAGIC)


EXTERNAL = re.compile(r"(?:https?:)?//[\w.-]+\.[a-z]{2,}|@import|url\(", re.I)


def test_player_holds_no_external_reference_and_an_icon_per_button():
    """Offline the player must not need the network: no URL, no web font; every button draws an inline icon."""
    html = play_episode(linear_controller(), max_steps=10).data
    assert EXTERNAL.search(html) is None, EXTERNAL.search(html)
    assert "font-awesome" not in html and 'class="fa ' not in html
    buttons = re.findall(r"<button\b.*?</button>", html, flags=re.S)
    assert len(buttons) == 9 and all(re.search(r"<svg\b.*<path [^>]*d=\"M", b, flags=re.S) for b in buttons)


def test_the_url_test_sees_matplotlibs_cdn_link():
    """The test above can fail: matplotlib's own player links its icon font from a CDN."""
    fig, ax = plt.subplots(figsize=(1, 1))
    image = ax.imshow(np.zeros((2, 2)))
    raw = animation.FuncAnimation(fig, lambda i: [image], frames=2).to_jshtml()
    plt.close(fig)
    assert EXTERNAL.search(raw) is not None
    assert EXTERNAL.search(offline_player(raw)) is None


def test_offline_player_refuses_an_icon_it_cannot_replace():
    assert set(ICON_PATHS) >= {"fa-play", "fa-pause"}
    with pytest.raises(RuntimeError, match="no offline replacement"):
        offline_player('<button><i class="fa fa-rocket"></i></button>')
    with pytest.raises(RuntimeError, match="external"):
        offline_player('<link rel="stylesheet" href="https://example.org/other.css">')


def test_player_ends_on_the_last_frame_when_every_skips_it():
    env = helpers.make(render_mode="rgb_array")
    ep = rollout(env, linear_controller(), seed=0, max_steps=20, render=True)
    assert len(_frames_in(animate_frames(ep.frames, every=3).data)) == 8  # 0, 3, ..., 18, then 20


def test_play_episode_shows_the_fall_from_a_tilted_start():
    html = play_episode(linear_controller(), options={"state": [0.0, 0.0, 0.1, 0.0]}, max_steps=500, every=10).data
    assert len(_frames_in(html)) == 6  # falls after 45 steps: 46 states, every 10th and the last


def test_player_rejects_bad_input():
    with pytest.raises(ValueError, match="no frames"):
        animate_frames([])
    with pytest.raises(ValueError, match="every"):
        animate_frames([np.zeros((4, 4, 3), np.uint8)], every=0)
    with pytest.raises(ValueError, match="rgb_array"):
        play_episode(linear_controller(), env=helpers.make())


# --------------------------------------------------------------------- plots
def test_plot_episodes_one_and_two():
    env = helpers.make()
    ep = rollout(env, linear_controller(), seed=0, max_steps=30)
    fig = plot_episodes(ep)
    assert isinstance(fig, Figure) and len(fig.axes) == 3
    assert "return 30" in fig._suptitle.get_text()
    force_lines = fig.axes[2].get_lines()
    np.testing.assert_array_equal(force_lines[0].get_ydata(), ep.actions)
    np.testing.assert_array_equal(force_lines[1].get_ydata(), ep.forces)
    plt.close(fig)
    fig = plot_episodes({"a": ep, "b": ep}, title="two")
    assert len(fig.axes[2].get_lines()) == 4
    plt.close(fig)
    with pytest.raises(ValueError):
        plot_episodes({})


def test_plot_returns():
    fig = plot_returns({"random": [20.0, 30.0], "controller": [500.0, 500.0]})
    bars = fig.axes[0].patches
    assert [b.get_height() for b in bars] == [25.0, 500.0]
    plt.close(fig)
    with pytest.raises(ValueError):
        plot_returns({"empty": []})


# ------------------------------------------------------------------- widgets
def _small_figure() -> Figure:
    fig, ax = plt.subplots(figsize=(2, 1))
    ax.plot([0, 1], [0, 1])
    return fig


def test_static_fallback_bundle_has_widget_view_and_png():
    bundle = WithStaticFallback(W.IntSlider(), _small_figure())._repr_mimebundle_()
    assert set(bundle) >= {WIDGET_VIEW_MIME, "image/png", "text/plain"}
    assert re.fullmatch(r"[0-9a-f]{32}", bundle[WIDGET_VIEW_MIME]["model_id"])
    assert base64.b64decode(bundle["image/png"]).startswith(PNG_MAGIC)


def test_static_fallback_rejects_non_widgets():
    with pytest.raises(ValueError, match="ipywidgets"):
        WithStaticFallback("slider", _small_figure())
    with pytest.raises(ValueError, match="Figure"):
        WithStaticFallback(W.IntSlider(), "picture")


def test_nbconvert_without_widget_state_shows_the_png():
    """A static HTML export (no widget state saved) falls back to the picture."""
    bundle = WithStaticFallback(W.IntSlider(), _small_figure())._repr_mimebundle_()
    nb = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell("controller_tuner()")
    cell.outputs = [nbformat.v4.new_output("display_data", data=bundle)]
    nb.cells = [cell]
    html, _ = HTMLExporter().from_notebook_node(nb)
    assert "data:image/png;base64," + bundle["image/png"][:40] in html


def test_interactive_plot_redraws_on_change():
    calls = []

    def draw(a: float) -> Figure:
        calls.append(a)
        fig = _small_figure()
        fig.axes[0].set_title(f"a = {a}")
        return fig

    slider = W.FloatSlider(value=1.0, min=0.0, max=5.0)
    open_before = set(plt.get_fignums())
    shown = interactive_plot(draw, {"a": slider})
    assert calls == [1.0]  # drawn once, for the image and the fallback
    image = shown.widget.children[1]
    first = bytes(image.value)
    assert first.startswith(PNG_MAGIC)
    slider.value = 2.5
    assert calls == [1.0, 2.5]
    assert bytes(image.value).startswith(PNG_MAGIC) and bytes(image.value) != first
    assert base64.b64decode(shown.png).startswith(PNG_MAGIC)
    assert set(plt.get_fignums()) == open_before  # every drawn figure was closed
    with pytest.raises(ValueError, match="controls"):
        interactive_plot(draw, {})


def _widget_tree(w: W.Widget) -> list[W.Widget]:
    return [w] + [d for c in getattr(w, "children", ()) for d in _widget_tree(c)]


@pytest.mark.parametrize("make", [lambda: controller_tuner(seed=0), lambda: interactive_plot(
    lambda a: _small_figure(), {"a": W.FloatSlider(value=1.0)})], ids=["controller_tuner", "interactive_plot"])
def test_widgets_hold_no_output_widget(make):
    """An Output widget makes nbclient send on the shell socket mid-cell, which stalls executors (nbclient#312)."""
    kinds = {type(w).__name__ for w in _widget_tree(make().widget)}
    assert "Output" not in kinds and "Image" in kinds, kinds
    plt.close("all")


def test_controller_tuner_has_four_gain_sliders_and_a_png():
    tuner = controller_tuner(seed=1)
    sliders = tuner.widget.children[0].children
    assert [s.description for s in sliders] == ["k_x", "k_xdot", "k_theta", "k_thetadot"]
    assert tuple(s.value for s in sliders) == DEFAULT_GAINS
    assert all(not s.continuous_update for s in sliders)
    bundle = tuner._repr_mimebundle_()
    assert WIDGET_VIEW_MIME in bundle and base64.b64decode(bundle["image/png"]).startswith(PNG_MAGIC)
    sliders[2].value = 0.0  # no angle feedback: redraws without error
    plt.close("all")


def test_controller_tuner_rejects_a_bad_start_state():
    with pytest.raises(ValueError, match="4 finite numbers"):
        controller_tuner(start_state=[0.0, np.nan, 0.0, 0.0])
