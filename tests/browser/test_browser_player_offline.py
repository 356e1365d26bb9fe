"""The episode player works with no network: its buttons show their icons and play advances the frame.

The page is served from loopback and every request to another host is aborted (and recorded), as in a
classroom without internet. The same checks run on matplotlib's own player, whose icons come from a CDN
font, and must find its icons missing: the checks can fail.
"""

from __future__ import annotations

import functools
import io
import threading
from collections.abc import Iterator
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import urlparse

import numpy as np
import pytest
from labdriver import ACTION_MS, PLAYER_BUTTONS, require_browser

require_browser()

LOCAL_HOSTS = {"127.0.0.1", "localhost"}
DARK = 0.6  # a pixel darker than this (luminance 0-1) belongs to a drawn icon, not the button's light face
MIN_INK_PIXELS = 6


class QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:  # noqa: A002 - the base class's name
        pass


@pytest.fixture(scope="module")
def pages(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A loopback server of two pages: the collection's player, and matplotlib's own (``raw.html``)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import animation
    from matplotlib import pyplot as plt

    from helpers.render import play_episode
    from helpers.rollout import linear_controller

    root = tmp_path_factory.mktemp("player")
    html = play_episode(linear_controller(), max_steps=40).data
    (root / "player.html").write_text(f"<!doctype html><html><body>{html}</body></html>")
    fig, ax = plt.subplots(figsize=(2, 1.5), dpi=50)
    image = ax.imshow(np.zeros((4, 4)))
    anim = animation.FuncAnimation(fig, lambda i: [image], frames=5, interval=40)
    raw = anim.to_jshtml(default_mode="once")
    plt.close(fig)
    (root / "raw.html").write_text(f"<!doctype html><html><body>{raw}</body></html>")
    server = ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(QuietHandler, directory=str(root)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()


def _open_offline(browser, url: str):
    """A page at ``url`` with every request outside loopback aborted; returns (page, the aborted URLs)."""
    page = browser.new_page()
    page.set_default_timeout(ACTION_MS)
    blocked: list[str] = []

    def route(r) -> None:
        if urlparse(r.request.url).hostname in LOCAL_HOSTS:
            r.continue_()
        else:
            blocked.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    page.goto(url, wait_until="load")
    page.wait_for_timeout(500)  # let the player's setTimeout build the Animation and any font load fail
    return page, blocked


_JS_ICON_BOX = """
(button) => {
  const range = document.createRange();
  range.selectNodeContents(button);
  const r = range.getBoundingClientRect();
  return {x: r.x, y: r.y, width: r.width, height: r.height};
}
"""


def _ink(page, box: dict) -> int:
    """How many dark pixels the page shows inside ``box`` (the contents of one button)."""
    from PIL import Image

    if box["width"] < 1 or box["height"] < 1:
        return 0
    png = page.screenshot(clip=box)
    grey = np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=np.float64) / 255.0
    return int((grey < DARK).sum())


def _icon_problems(page) -> list[str]:
    """The player's buttons that are missing, of zero size, or show no drawn icon."""
    problems = []
    for title in PLAYER_BUTTONS:
        button = page.locator(f"div.animation button[title='{title}']")
        if button.count() != 1:
            problems.append(f"{title}: {button.count()} buttons")
            continue
        outer = button.bounding_box()
        if not button.is_visible() or outer is None or outer["width"] < 1 or outer["height"] < 1:
            problems.append(f"{title}: the button is not visible")
            continue
        box = button.evaluate(_JS_ICON_BOX)
        ink = _ink(page, box)
        if ink < MIN_INK_PIXELS:
            problems.append(f"{title}: no icon drawn (contents {box['width']:.0f}x{box['height']:.0f} px, {ink} dark)")
    return problems


def test_player_buttons_show_and_play_with_the_network_blocked(browser, pages: str, tmp_path: Path):
    page, blocked = _open_offline(browser, f"{pages}/player.html")
    try:
        assert blocked == [], f"the player asked for external resources: {blocked}"
        assert _icon_problems(page) == []
        slider = page.locator("div.animation input.anim-slider")
        frames = int(slider.get_attribute("max") or 0) + 1
        assert frames > 2 and slider.input_value() == "0"
        first_src = page.locator("div.animation img").get_attribute("src")
        page.locator("div.animation button[title='Play']").click()
        page.wait_for_function("() => Number(document.querySelector('input.anim-slider').value) > 0")
        assert page.locator("div.animation img").get_attribute("src") != first_src
    except AssertionError:
        page.screenshot(path=str(tmp_path / "player.png"))
        raise
    finally:
        page.close()


def test_matplotlibs_own_player_has_blank_buttons_offline(browser, pages: str):
    """The checks above see the difference: matplotlib's icon font comes from a CDN, and offline it is blank."""
    page, blocked = _open_offline(browser, f"{pages}/raw.html")
    try:
        assert any("font-awesome" in url for url in blocked), blocked
        problems = _icon_problems(page)
        assert len(problems) == len(PLAYER_BUTTONS), problems
        assert all("no icon drawn" in p for p in problems), problems
    finally:
        page.close()
