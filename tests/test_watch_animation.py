"""``ggl watch`` on an animated scene: frames on request, playback in the page, saves that keep
the position.

Server level (plain HTTP): ``/frame/<id>.png?f=K`` answers the same bytes as a direct
``Renderer().render(path, frame=K)`` encoded as PNG, 404 outside the clip; a save re-renders
the frame on screen (clamped when the clip got shorter); frame requests never queue: a newer
request for the same scene replaces the one waiting (503 for its asker). Browser level
(headless Chromium via Playwright, like tests/test_watch_browser.py): the controls appear for
an animated scene and not for a still, play advances the frame number at no more than ``fps``,
the scrubber shows the chosen frame (pixels equal a direct render), a save keeps the position.
"""

from __future__ import annotations

import itertools
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import watch_scene_text as still_text
from test_watch_browser import PIXELS_JS
from test_watch_server import SSE, get, png_pixels, scene, version_at_least, write

from ggl_cli.watch.session import WatchSession
from ggl_cli.writers.image import encode_png

WAIT_MS = 20_000


def anim_text(seed: int = 1, frames: int = 24, fps: int = 24, width: int = 64, height: int = 48) -> str:
    """A small animated scene: a particle vortex, which moves with time."""
    return (
        "ggl: 1\n"
        f"output: {{width: {width}, height: {height}, samples: 1}}\n"
        "camera: {position: [0, 2, 6], target: [0, 1.5, 0]}\n"
        f"particles: [{{preset: vortex, count: 500, seed: {seed}}}]\n"
        f"animation: {{fps: {fps}, frames: {frames}}}\n"
    )


def http_error(base: str, path: str) -> tuple[int, str]:
    import urllib.error
    try:
        get(base, path)
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read().decode()
    raise AssertionError(f"{path}: expected an HTTP error")


@pytest.fixture
def anim_file(tmp_path: Path) -> Path:
    p = tmp_path / "spin.yaml"
    p.write_text(anim_text(), encoding="utf-8")
    return p


@pytest.fixture
def watch():
    made: list[tuple[WatchSession, SSE]] = []

    def make(target: Path, **kw) -> tuple[WatchSession, SSE]:
        kw.setdefault("port", 0)
        s = WatchSession(target, **kw).start()
        sse = SSE(s.url)
        made.append((s, sse))
        return s, sse

    yield make
    for s, sse in made:
        s.stop()
        sse.close()


# -- server ----------------------------------------------------------------------------------

def test_frames_on_request_equal_direct_renders(watch, anim_file, renderer):
    s, sse = watch(anim_file)
    st = sse.wait(version_at_least(1), what="first frame")
    assert scene(st)["frames"] == 24 and scene(st)["fps"] == 24 and scene(st)["frame"] == 0

    shown = {}
    for k in (0, 5, 23, 5):
        code, headers, body = get(s.url, f"/frame/0.png?v=1&f={k}")
        assert code == 200 and headers["Content-Type"] == "image/png"
        assert headers["X-Frame-Index"] == str(k) and headers["X-Frame-Version"] == "1"
        direct = renderer.render(anim_file, frame=k).pixels
        assert body == encode_png(direct), k               # the same bytes as a direct render
        shown[k] = body
    assert shown[0] != shown[5] != shown[23]
    assert s.state.cached_frames(0) == [0, 5, 23]          # the second ask of 5 came from memory
    # the plain route serves the newest image rendered, and says which frame it is
    code, headers, body = get(s.url, "/frame/0.png")
    assert headers["X-Frame-Index"] == "23" and body == shown[23]
    assert s.state.slot(0).position == 5                   # the frame last answered: a save renders it

    for k in (24, 1000):
        code, text = http_error(s.url, f"/frame/0.png?f={k}")
        assert code == 404 and "outside the clip (0..23)" in text, (k, text)
    for bad in ("/frame/0.png?f=01", "/frame/0.png?f=", "/frame/0.png?f=1&v=2", "/frame/0.png?f=-1",
                "/frame/1.png?f=0"):
        assert http_error(s.url, bad)[0] == 404, bad


def test_still_scene_has_no_clip(watch, tmp_path, renderer):
    p = tmp_path / "still.yaml"
    p.write_text(still_text(), encoding="utf-8")
    s, sse = watch(p)
    st = sse.wait(version_at_least(1))
    assert scene(st)["frames"] is None and scene(st)["fps"] is None and scene(st)["frame"] == 0
    _, _, plain = get(s.url, "/frame/0.png")
    _, _, f0 = get(s.url, "/frame/0.png?f=0")
    assert plain == f0 == encode_png(renderer.render(p).pixels)
    assert http_error(s.url, "/frame/0.png?f=1")[0] == 404


def test_save_keeps_the_position_and_clamps_it(watch, anim_file, renderer):
    s, sse = watch(anim_file)
    sse.wait(version_at_least(1))
    get(s.url, "/frame/0.png?f=10")                        # the page moved to frame 10

    write(anim_file, anim_text(seed=2))
    st = sse.wait(version_at_least(2), what="re-render after save")
    assert scene(st)["frame"] == 10
    _, headers, body = get(s.url, "/frame/0.png")
    assert headers["X-Frame-Index"] == "10" and headers["X-Frame-Version"] == "2"
    assert body == encode_png(renderer.render(anim_file, frame=10).pixels)
    _, _, again = get(s.url, "/frame/0.png?f=10")          # from memory, the same image
    assert again == body
    assert s.state.cached_frames(0) == [10]                # the old version's frames are gone

    write(anim_file, anim_text(seed=2, frames=6))          # the clip got shorter
    st = sse.wait(version_at_least(3), what="re-render of a shorter clip")
    assert scene(st)["frames"] == 6 and scene(st)["frame"] == 5
    _, headers, body = get(s.url, "/frame/0.png")
    assert headers["X-Frame-Index"] == "5"
    assert body == encode_png(renderer.render(anim_file, frame=5).pixels)
    assert http_error(s.url, "/frame/0.png?f=6")[0] == 404

    write(anim_file, still_text())                         # not animated any more
    st = sse.wait(version_at_least(4), what="re-render as a still")
    assert scene(st)["frames"] is None and scene(st)["frame"] == 0
    np.testing.assert_array_equal(png_pixels(get(s.url, "/frame/0.png")[2]), renderer.render(anim_file).pixels)


class GatedRenderer:
    """A real Renderer whose frame renders (frame > 0) wait for ``gate``: to hold the render
    thread busy while requests pile up."""

    def __init__(self):
        from ggl_cli.pipeline import Renderer
        self.inner = Renderer()
        self.gate = threading.Event()
        self.started = threading.Event()
        self.frames: list[int] = []

    def render(self, scene, frame: int = 0):
        if frame > 0:
            self.frames.append(frame)
            self.started.set()
            assert self.gate.wait(30)
        return self.inner.render(scene, frame=frame)

    def release(self):
        self.inner.release()


def test_frame_requests_do_not_queue(watch, anim_file, renderer):
    gated: list[GatedRenderer] = []

    def factory():
        gated.append(GatedRenderer())
        return gated[0]

    s, sse = watch(anim_file, renderer_factory=factory)
    sse.wait(version_at_least(1))
    g = gated[0]
    replies: dict[int, tuple[int, bytes]] = {}

    def ask(k: int) -> None:
        import urllib.error
        try:
            code, _h, body = get(s.url, f"/frame/0.png?f={k}")
        except urllib.error.HTTPError as exc:
            code, body = exc.code, exc.read()
        replies[k] = (code, body)

    threads = [threading.Thread(target=ask, args=(1,))]
    threads[0].start()
    assert g.started.wait(20)                              # frame 1 is rendering
    for k in (2, 3, 4, 5):                                 # each replaces the one waiting
        t = threading.Thread(target=ask, args=(k,))
        t.start()
        threads.append(t)
        deadline = time.monotonic() + 10
        while (s.worker._frame_jobs.get(0) is None or s.worker._frame_jobs[0].frame != k) \
                and time.monotonic() < deadline:
            time.sleep(0.005)
        assert s.worker._frame_jobs[0].frame == k
        assert len(s.worker._frame_jobs) == 1
    g.gate.set()
    for t in threads:
        t.join(30)
    assert g.frames == [1, 5]                              # 2, 3 and 4 were never rendered
    assert {k: code for k, (code, _b) in replies.items()} == {1: 200, 2: 503, 3: 503, 4: 503, 5: 200}
    assert b"replaced" in replies[2][1]
    assert replies[5][1] == encode_png(renderer.render(anim_file, frame=5).pixels)


# -- browser ---------------------------------------------------------------------------------


SCRUB_JS = """
(k) => {
  const s = document.querySelector('section[data-scene="0"] .scrub');
  s.value = String(k);
  s.dispatchEvent(new Event('input', {bubbles: true}));
}
"""


def shown(page, scene_id: int = 0) -> tuple[int, int, np.ndarray]:
    r = page.evaluate(PIXELS_JS, scene_id)
    rgba = np.array(r["data"], dtype=np.uint8).reshape(r["h"], r["w"], 4)
    return r["f"], r["v"], rgba[..., :3]


def wait_cur(page, frame: int, version: int = 1) -> None:
    page.wait_for_function(f"() => window.__ggl.cur[0] === {frame} && (window.__ggl.shown[0] || 0) >= {version}",
                           timeout=WAIT_MS)


@pytest.mark.browser
def test_page_plays_scrubs_and_keeps_the_position(page, anim_file, renderer):
    s = WatchSession(anim_file, port=0).start()
    try:
        page.goto(s.url)
        wait_cur(page, 0)
        card = page.locator('section[data-scene="0"]')
        scrub = card.locator("input.scrub")
        assert card.locator(".anim button.play").is_visible() and scrub.is_visible()
        assert scrub.get_attribute("type") == "range"
        assert scrub.get_attribute("min") == "0" and scrub.get_attribute("max") == "23"
        assert "frame 0 / 23" in card.locator(".pos").inner_text()
        f, _v, px = shown(page)
        assert f == 0
        np.testing.assert_array_equal(px, renderer.render(anim_file, frame=0).pixels)

        # play: the frame number advances, at no more than fps
        t0 = time.monotonic()
        card.locator("button.play").click()
        page.wait_for_function("() => new Set(window.__ggl.frames.map(x => x.f)).size >= 6", timeout=WAIT_MS)
        card.locator("button.play").click()                         # pause
        elapsed = time.monotonic() - t0
        played = page.evaluate("window.__ggl.frames.map(x => x.f)")
        assert len(played) <= 24 * elapsed + 3, (played, elapsed)
        assert page.locator('section[data-scene="0"] button.play').get_attribute("title") == "play"
        page.wait_for_timeout(200)
        n = len(page.evaluate("window.__ggl.frames"))
        page.wait_for_timeout(300)
        assert len(page.evaluate("window.__ggl.frames")) == n        # paused: nothing more
        cur = page.evaluate("window.__ggl.cur[0]")
        assert cur > 0 and f"frame {cur} / 23" in card.locator(".pos").inner_text()

        # scrub: the chosen frame, equal to a direct render
        page.evaluate(SCRUB_JS, 7)
        wait_cur(page, 7)
        f, _v, px = shown(page)
        assert f == 7
        np.testing.assert_array_equal(px, renderer.render(anim_file, frame=7).pixels)
        assert "frame 7 / 23 \u00b7 0.292 s" in card.locator(".pos").inner_text()

        # a save re-renders frame 7 and stays there
        write(anim_file, anim_text(seed=3))
        wait_cur(page, 7, version=2)
        f, v, px = shown(page)
        assert (f, v) == (7, 2)
        np.testing.assert_array_equal(px, renderer.render(anim_file, frame=7).pixels)

        # a shorter clip clamps the position
        write(anim_file, anim_text(seed=3, frames=4))
        wait_cur(page, 3, version=3)
        assert scrub.get_attribute("max") == "3"
        assert page.console_errors == []
    finally:
        s.stop()


@pytest.mark.browser
def test_page_still_scene_has_no_controls(page, tmp_path):
    p = tmp_path / "still.yaml"
    p.write_text(still_text(), encoding="utf-8")
    s = WatchSession(p, port=0).start()
    try:
        page.goto(s.url)
        page.wait_for_function("() => (window.__ggl.shown[0] || 0) >= 1", timeout=WAIT_MS)
        assert page.locator("section.card .anim").count() == 0
        assert page.locator("input[type=range]").count() == 0
        assert page.locator("section.card img.frame").get_attribute("src").startswith("/frame/0.png?v=1")
        assert page.console_errors == []
    finally:
        s.stop()


class SlowRenderer:
    """A real Renderer that takes at least ``seconds`` per frame render (frame > 0)."""

    def __init__(self, seconds: float):
        from ggl_cli.pipeline import Renderer
        self.inner = Renderer()
        self.seconds = seconds
        self.frames: list[int] = []

    def render(self, scene, frame: int = 0):
        if frame > 0:
            self.frames.append(frame)
            time.sleep(self.seconds)
        return self.inner.render(scene, frame=frame)

    def release(self):
        self.inner.release()


@pytest.mark.browser
def test_page_drops_frames_when_rendering_is_slower_than_fps(page, anim_file):
    slow = SlowRenderer(0.125)                               # 8 frames a second for a 24 fps clip
    s = WatchSession(anim_file, port=0, renderer_factory=lambda: slow).start()
    try:
        page.goto(s.url)
        wait_cur(page, 0)
        page.locator("button.play").click()
        waiting = []
        t0 = time.monotonic()
        while time.monotonic() - t0 < 1.5:
            waiting.append(len(s.worker._frame_jobs))
            time.sleep(0.01)
        page.locator("button.play").click()
        played = [x["f"] for x in page.evaluate("window.__ggl.frames")][1:]
        assert 3 <= len(played) <= 14, played
        steps = [(b - a) % 24 for a, b in itertools.pairwise(played)]
        assert sum(steps) / len(steps) >= 2, played          # about every third frame: the rest dropped
        assert max(waiting) <= 1                             # never more than one frame job waiting
        assert page.console_errors == []
    finally:
        s.stop()
