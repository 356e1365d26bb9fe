"""Interactive controls that degrade to a static picture.

A control is displayed as one output with two representations: the live
ipywidgets view (``application/vnd.jupyter.widget-view+json``) and a PNG of
its initial state (``image/png``). JupyterLab with the widget manager renders
the widget; a viewer without a widget frontend (nbconvert without saved
widget state, a static HTML export, GitHub) shows the picture instead.

The live plot is an ``ipywidgets.Image`` whose PNG bytes are replaced on every
change, not an ``ipywidgets.Output`` that figures are displayed into. An Output
widget makes every executor built on nbclient (nbmake, nbconvert, nbgrader)
send a ``comm_msg`` on the kernel's shell socket from its IOPub handler, while
the same executor awaits the cell's ``execute_reply`` on that socket; on a busy
machine the reply's wake-up is then lost and the cell waits until the cell
timeout before it finishes, as passed (jupyter/nbclient#312). With no Output
widget nothing is ever sent during a cell, and the stall cannot happen
(``benchmarks/notebook_stalls.py`` measures it).
"""

from __future__ import annotations

import base64
import io
from collections.abc import Callable, Sequence
from typing import Any

import ipywidgets as W
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

WIDGET_VIEW_MIME = "application/vnd.jupyter.widget-view+json"


def figure_bytes(fig: Figure, dpi: float = 80) -> bytes:
    """A figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return buf.getvalue()


def figure_png(fig: Figure) -> str:
    """A figure as base64-encoded PNG, for a display bundle."""
    return base64.b64encode(figure_bytes(fig)).decode("ascii")


class WithStaticFallback:
    """Displays ``widget`` where widgets work, and ``fallback`` (a figure) elsewhere.

    ``fallback`` is rendered to PNG once and closed.
    """

    def __init__(self, widget: W.Widget, fallback: Figure) -> None:
        if not isinstance(widget, W.Widget):
            raise ValueError(f"widget must be an ipywidgets widget, got {type(widget).__name__}")
        if not isinstance(fallback, Figure):
            raise ValueError(f"fallback must be a matplotlib Figure, got {type(fallback).__name__}")
        self.widget = widget
        self.png = figure_png(fallback)
        plt.close(fallback)

    def _repr_mimebundle_(self, **kwargs: Any) -> dict[str, Any]:
        bundle = self.widget._repr_mimebundle_(**kwargs)
        data = bundle[0] if isinstance(bundle, tuple) else bundle
        data = dict(data or {})
        data["image/png"] = self.png
        data["text/plain"] = "(interactive control; a static picture is shown where widgets cannot run)"
        return data


LIVE_DPI = 100
"""Resolution of the live plot's PNG (the static fallback uses 80)."""


def interactive_plot(draw: Callable[..., Figure], controls: dict[str, W.ValueWidget]) -> WithStaticFallback:
    """Controls that redraw ``draw(**values)`` into an image on every change.

    ``draw`` returns a matplotlib figure. It is called once at the start, for
    both the image and the static fallback, then again whenever a control's
    value changes. The figure is shown as an ``ipywidgets.Image`` (PNG bytes),
    never through an ``Output`` widget: see the module's docstring.
    """
    if not controls:
        raise ValueError("controls is empty: give at least one widget")

    def values() -> dict[str, Any]:
        return {name: c.value for name, c in controls.items()}

    first = draw(**values())
    image = W.Image(value=figure_bytes(first, LIVE_DPI), format="png", layout=W.Layout(max_width="100%"))

    def redraw(_change: Any = None) -> None:
        fig = draw(**values())
        image.value = figure_bytes(fig, LIVE_DPI)
        plt.close(fig)

    for c in controls.values():
        c.observe(redraw, names="value")
    box = W.VBox([W.HBox(list(controls.values()), layout=W.Layout(flex_flow="row wrap")), image])
    return WithStaticFallback(box, first)  # renders the fallback PNG and closes the figure


def controller_tuner(
    seed: int = 0,
    force_bound: float | None = 1.0,
    start_state: Sequence[float] | None = None,
) -> WithStaticFallback:
    """Sliders for the gains of F = k . s that redraw the episode they give.

    ``seed`` picks the start state (or ``start_state`` sets it), ``force_bound``
    is the env's bound in newtons (the course: 1.0). Releasing a slider rolls
    out a whole episode (at most 500 steps) and redraws
    :func:`helpers.render.plot_episodes`.
    """
    from helpers.envs import make
    from helpers.render import plot_episodes
    from helpers.rollout import DEFAULT_GAINS, linear_controller, rollout

    env = make(force_bound=force_bound)
    options = None if start_state is None else {"state": list(start_state)}
    env.reset(seed=seed, options=options)  # a bad start state fails here, with the env's message

    def draw(k_x: float, k_xdot: float, k_theta: float, k_thetadot: float) -> Figure:
        gains = (k_x, k_xdot, k_theta, k_thetadot)
        ep = rollout(env, linear_controller(gains), seed=seed, options=options)
        clipped = int(ep.clipped.sum())
        return plot_episodes(
            ep,
            title=f"k = {gains}: return {ep.ret:.0f} ({'fell' if ep.terminated else 'did not fall'}), "
            f"force clipped on {clipped} of {ep.length} steps",
        )

    def slider(value: float, hi: float, name: str) -> W.FloatSlider:
        return W.FloatSlider(
            value=value, min=-hi, max=hi, step=0.5, description=name, continuous_update=False, readout_format=".1f"
        )

    k = DEFAULT_GAINS
    controls = {
        "k_x": slider(k[0], 10.0, "k_x"),
        "k_xdot": slider(k[1], 20.0, "k_xdot"),
        "k_theta": slider(k[2], 80.0, "k_theta"),
        "k_thetadot": slider(k[3], 30.0, "k_thetadot"),
    }
    return interactive_plot(draw, controls)
