"""Interactive controls that degrade to a static picture.

A widget is displayed as one output with two representations: the live
ipywidgets view, and a PNG of its initial state. JupyterLab (with the widget
manager) renders the widget; a viewer without a widget frontend (nbconvert,
a static HTML export, GitHub) shows the picture instead of an error.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Callable
from typing import Any

import ipywidgets as W
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure


def figure_png(fig: Figure) -> str:
    """A figure as base64-encoded PNG, for a display bundle."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80, bbox_inches="tight")
    return base64.b64encode(buf.getvalue()).decode("ascii")


class WithStaticFallback:
    """Displays ``widget`` where widgets work, and ``fallback`` (a figure) elsewhere."""

    def __init__(self, widget: W.Widget, fallback: Figure) -> None:
        self.widget = widget
        self.png = figure_png(fallback)
        plt.close(fallback)

    def _repr_mimebundle_(self, **kwargs: Any) -> dict[str, Any]:
        bundle = self.widget._repr_mimebundle_(**kwargs)
        data = bundle[0] if isinstance(bundle, tuple) else bundle
        data = dict(data)
        data["image/png"] = self.png
        data["text/plain"] = "(interactive control; a static picture is shown where widgets cannot run)"
        return data


def interactive_plot(
    draw: Callable[..., Figure], controls: dict[str, W.ValueWidget]
) -> WithStaticFallback:
    """Sliders (``controls``) that redraw ``draw(**values)`` into an output area.

    ``draw`` returns a matplotlib figure; it is called once for the static
    fallback and again on every change of a control.
    """
    out = W.Output()

    def redraw(**values: Any) -> None:
        with out:
            out.clear_output(wait=True)
            fig = draw(**values)
            plt.show(fig) if fig is not None else None

    W.interactive_output(redraw, controls)
    box = W.VBox([W.HBox(list(controls.values()), layout=W.Layout(flex_flow="row wrap")), out])
    initial = {name: c.value for name, c in controls.items()}
    return WithStaticFallback(box, draw(**initial))


def controller_tuner(seed: int = 0) -> WithStaticFallback:
    """Tune the hand-written controller's gains and see the episode it gives."""
    from helpers.envs import make
    from helpers.rollout import linear_controller, rollout

    env = make()

    def draw(k_x: float, k_xdot: float, k_theta: float, k_thetadot: float) -> Figure:
        ep = rollout(env, linear_controller((k_x, k_xdot, k_theta, k_thetadot)), seed=seed)
        t = np.arange(len(ep.states)) * 0.02
        fig, axes = plt.subplots(1, 3, figsize=(11, 2.8))
        axes[0].plot(t, ep.states[:, 0], label="x (m)")
        axes[0].axhline(2.4, ls=":", c="k")
        axes[0].axhline(-2.4, ls=":", c="k")
        axes[0].set(xlabel="time (s)", ylabel="cart position x (m)")
        axes[1].plot(t, np.degrees(ep.states[:, 2]), c="C1")
        for lim in (12, -12):
            axes[1].axhline(lim, ls=":", c="k")
        axes[1].set(xlabel="time (s)", ylabel="pole angle (deg)")
        axes[2].plot(t[1:], ep.actions, c="C2", ls="--", label="requested")
        axes[2].plot(t[1:], ep.forces, c="C3", label="applied")
        axes[2].set(xlabel="time (s)", ylabel="force (N)")
        axes[2].legend(fontsize=8)
        fig.suptitle(f"return {ep.ret:.0f} ({'fell' if ep.terminated else 'survived'})", fontsize=10)
        fig.tight_layout()
        return fig

    def slider(value: float, hi: float, name: str) -> W.FloatSlider:
        return W.FloatSlider(value=value, min=-hi, max=hi, step=0.1, description=name, continuous_update=False)

    controls = {
        "k_x": slider(1.0, 5.0, "k_x"),
        "k_xdot": slider(2.0, 10.0, "k_xdot"),
        "k_theta": slider(30.0, 60.0, "k_theta"),
        "k_thetadot": slider(5.0, 20.0, "k_thetadot"),
    }
    return interactive_plot(draw, controls)
