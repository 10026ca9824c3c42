"""``ggl watch`` in a real browser: headless Chromium (Debian's ``/usr/bin/chromium``) via Playwright.

The page must show the new render after a save (pixels read back through a canvas equal a
direct ``Renderer().render()``), without a reload and without ever removing the shown image;
a broken scene shows an overlay with its line number over the old image; fixing it recovers.
Without Chromium (or Playwright) the tests skip, or fail under ``CI=true``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import watch_scene_text as scene_text

from ggl_cli.watch.session import WatchSession

pytestmark = pytest.mark.browser

BROKEN_YAML = scene_text().replace("  m: {diffuse", "  m: diffuse: {diffuse")   # line 7
BROKEN_LINE = 7

WAIT_MS = 20_000


@pytest.fixture
def session(tmp_path):
    made = []

    def make(target: Path) -> WatchSession:
        s = WatchSession(target, port=0).start()
        made.append(s)
        return s

    yield make
    for s in made:
        s.stop()


# watch the box of each card: after its first frame it must never be without an image
OBSERVE_JS = """
() => {
  window.__marker = 'no-reload';
  window.__gaps = 0;
  new MutationObserver(() => {
    document.querySelectorAll('section.card').forEach(c => {
      if (c.dataset.seen && !c.querySelector('img.frame')) window.__gaps += 1;
      if (c.querySelector('img.frame')) c.dataset.seen = '1';
    });
  }).observe(document.body, {subtree: true, childList: true});
}
"""

PIXELS_JS = """
(id) => {
  const img = document.querySelector(`section[data-scene="${id}"] img.frame`);
  const c = document.createElement('canvas');
  c.width = img.naturalWidth; c.height = img.naturalHeight;
  const g = c.getContext('2d');
  g.drawImage(img, 0, 0);
  const d = g.getImageData(0, 0, c.width, c.height).data;
  return {f: Number(img.dataset.frame), v: Number(img.dataset.version), w: c.width, h: c.height,
          data: Array.from(d)};
}
"""


def shown_pixels(page, scene_id: int = 0) -> tuple[int, np.ndarray]:
    r = page.evaluate(PIXELS_JS, scene_id)
    rgba = np.array(r["data"], dtype=np.uint8).reshape(r["h"], r["w"], 4)
    assert (rgba[..., 3] == 255).all()
    return r["v"], rgba[..., :3]


def wait_shown(page, version: int, scene_id: int = 0) -> None:
    page.wait_for_function(f"() => (window.__ggl.shown[{scene_id}] || 0) >= {version}", timeout=WAIT_MS)


def overlay(page, scene_id: int = 0):
    return page.locator(f'section[data-scene="{scene_id}"] .overlay')


def test_edit_error_overlay_and_recovery(page, session, tmp_path, renderer):
    scene = tmp_path / "scene.yaml"
    scene.write_text(scene_text(color=(0.8, 0.1, 0.1)), encoding="utf-8")
    s = session(scene)
    page.goto(s.url)
    page.evaluate(OBSERVE_JS)
    wait_shown(page, 1)
    v, px = shown_pixels(page)
    np.testing.assert_array_equal(px, renderer.render(scene).pixels)
    assert "96\u00d764" in page.locator('section[data-scene="0"] .meta').inner_text()

    # edit -> the new render, equal pixels
    scene.write_text(scene_text(color=(0.1, 0.3, 0.9)), encoding="utf-8")
    wait_shown(page, 2)
    v, good = shown_pixels(page)
    assert v == 2
    np.testing.assert_array_equal(good, renderer.render(scene).pixels)

    # broken -> overlay with the line number, old image stays
    scene.write_text(BROKEN_YAML, encoding="utf-8")
    ov = overlay(page)
    ov.wait_for(state="visible", timeout=WAIT_MS)
    text = ov.inner_text()
    assert f"scene.yaml:{BROKEN_LINE}:" in text and "YAML syntax error" in text, text
    v, still = shown_pixels(page)
    assert v == 2
    np.testing.assert_array_equal(still, good)

    # fixed -> overlay gone, new image
    scene.write_text(scene_text(color=(0.2, 0.8, 0.2)), encoding="utf-8")
    wait_shown(page, 3)
    ov.wait_for(state="hidden", timeout=WAIT_MS)
    v, px = shown_pixels(page)
    assert v == 3
    np.testing.assert_array_equal(px, renderer.render(scene).pixels)

    assert page.evaluate("window.__marker") == "no-reload"
    assert page.evaluate("window.__gaps") == 0
    assert page.console_errors == []


def test_gallery_updates_each_scene_on_its_own(page, session, tmp_path, renderer):
    (tmp_path / "a.yaml").write_text(scene_text(color=(1, 0, 0)), encoding="utf-8")
    (tmp_path / "b.yaml").write_text(scene_text(color=(0, 1, 0)), encoding="utf-8")
    s = session(tmp_path)
    page.goto(s.url)
    wait_shown(page, 1, 0)
    wait_shown(page, 1, 1)
    assert page.locator("section.card").count() == 2

    (tmp_path / "b.yaml").write_text(scene_text(color=(0, 0, 1)), encoding="utf-8")
    wait_shown(page, 2, 1)
    _v, px = shown_pixels(page, 1)
    np.testing.assert_array_equal(px, renderer.render(tmp_path / "b.yaml").pixels)
    assert page.evaluate("window.__ggl.shown[0]") == 1

    (tmp_path / "a.yaml").write_text(BROKEN_YAML, encoding="utf-8")
    overlay(page, 0).wait_for(state="visible", timeout=WAIT_MS)
    assert not overlay(page, 1).is_visible()
    assert f"a.yaml:{BROKEN_LINE}:" in overlay(page, 0).inner_text()
    assert page.console_errors == []
