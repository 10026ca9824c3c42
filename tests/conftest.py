"""Shared fixtures: one warm Renderer per test session, scene-dict rendering, asset paths,
the project's own golden check (:func:`assert_matches_golden`), and the outside tools some
tests need (Chromium, Xvfb): missing ones fail under CI=true and skip elsewhere."""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SHARED_ASSETS = ROOT.parent / "shared" / "assets"
# strict GPU checks in every render of the suite (and the ggl processes it starts): a uniform,
# texture slot or vertex attribute that a program does not declare is an error
os.environ.setdefault("GGL_STRICT_GPU", "1")
#: The project's goldens (tests/goldens/<name>.png) and where failing checks leave their
#: images (tests/_failures/<name>.new.png, .diff.png, .mask.png; git-ignored).
GOLDENS = Path(__file__).resolve().parent / "goldens"
FAILURES = Path(__file__).resolve().parent / "_failures"


CHROMIUM = os.environ.get("GGL_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
                 "--force-color-profile=srgb"]


def require(available: bool, what: str) -> None:
    """A test needs something outside the project: fail when it is missing under CI=true
    (``./install.sh --test`` installs it), skip elsewhere."""
    if available:
        return
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"{what} (CI=true)")
    pytest.skip(what)


def shared_assets() -> Path:
    """The real-world assets beside the checkout."""
    require(SHARED_ASSETS.is_dir(), f"shared assets folder missing: {SHARED_ASSETS}")
    return SHARED_ASSETS


def chromium() -> str:
    """Debian's Chromium and Playwright, for browser tests; the executable's path."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        require(False, "playwright is not installed")
    require(Path(CHROMIUM).exists() or shutil.which(CHROMIUM) is not None,
            f"{CHROMIUM} not found: apt-get install -y chromium")
    return CHROMIUM


def assert_matches_golden(config, renderer, scene: Path, pixels: np.ndarray, name: str,
                          goldens: Path = GOLDENS, failures: Path = FAILURES):
    """The project's golden rule for one render of ``scene``: the shared check
    (:func:`ggl_cli.golden.check.check_golden`) of ``pixels`` against
    ``<goldens>/<name>.png`` under the default :class:`~ggl_cli.golden.compare.Tolerance`
    (5/255, 0.1 %), whatever the scene's ``test:`` block says. Equal bytes pass at once; a
    failure leaves ``<failures>/<name>.new.png``, ``.diff.png`` and ``.mask.png``.
    ``pytest --update-goldens`` rewrites the golden (every one, passing or not) and skips.
    Returns the :class:`~ggl_cli.golden.check.GoldenCheck`."""
    from ggl_cli.golden.check import UPDATE_ALWAYS, check_golden, golden_file
    from ggl_cli.golden.compare import Tolerance
    from ggl_cli.pipeline import output_metadata
    update = UPDATE_ALWAYS if config.getoption("--update-goldens") else False
    c = check_golden(pixels, golden_file(goldens, name), Tolerance(),
                     output_metadata(renderer, scene), name=name, failures_dir=failures,
                     update=update, update_hint="run pytest --update-goldens")
    if c.status == "updated":
        pytest.skip(f"golden written: {c.golden_path}")
    files = ", ".join(str(p) for p in c.failure_files.values())
    assert c.ok, f"{scene.name}: {c.message}" + (f"; see {files}" if files else "")
    return c


@pytest.fixture(scope="module")
def browser():
    """Headless Chromium (Debian's, through Playwright) for a test module."""
    executable = chromium()
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=executable, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser):
    """A 900x700 page that collects console errors and page errors in ``page.console_errors``."""
    ctx = browser.new_context(viewport={"width": 900, "height": 700})
    pg = ctx.new_page()
    pg.console_errors = []
    pg.on("console", lambda m: pg.console_errors.append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: pg.console_errors.append(str(e)))
    yield pg
    ctx.close()


@pytest.fixture
def xvfb_display():
    """A virtual X display (Xvfb) for the test: its name, e.g. ``:91``."""
    require(shutil.which("Xvfb") is not None, "Xvfb is missing: apt-get install -y xvfb")
    n = next(i for i in range(90, 160)
             if not Path(f"/tmp/.X11-unix/X{i}").exists() and not Path(f"/tmp/.X{i}-lock").exists())
    proc = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 10
        while not Path(f"/tmp/.X11-unix/X{n}").exists():
            assert proc.poll() is None and time.monotonic() < deadline, "Xvfb did not start"
            time.sleep(0.05)
        yield f":{n}"
    finally:
        proc.terminate()
        proc.wait(10)


@pytest.fixture(scope="session")
def renderer(ggl_renderer):
    """The session's warm Renderer: the one the ggl pytest plugin offers users (ggl_renderer)."""
    return ggl_renderer


@pytest.fixture
def render_dict(renderer, tmp_path):
    """Render a scene given as a dict (written to tmp_path/scene.yaml); returns float RGB in 0..255."""
    def run(scene: dict, name: str = "scene.yaml") -> np.ndarray:
        path = tmp_path / name
        path.write_text(yaml.safe_dump(scene, sort_keys=False), encoding="utf-8")
        return renderer.render(path).pixels
    return run


def watch_scene_text(color=(0.8, 0.1, 0.1), mesh: str = "cube", width: int = 96, height: int = 64) -> str:
    """A small, fast scene for the ggl watch tests: one cube of the given colour."""
    r, g, b = color
    return (
        "ggl: 1\n"
        f"output: {{width: {width}, height: {height}, samples: 1}}\n"
        "camera: {position: [0, 2, 5]}\n"
        "lights:\n"
        "  - {type: directional, direction: [-1, -1, -1]}\n"
        "materials:\n"
        f"  m: {{diffuse: [{r}, {g}, {b}]}}\n"
        "objects:\n"
        f"  - {{mesh: {mesh}, material: m, position: [0, 0.5, 0]}}\n"
    )


_GPU_FIXTURES = {"renderer", "ggl_renderer", "render_dict", "ggl_scene_golden"}


def pytest_collection_modifyitems(items):
    """Mark every test that renders through a renderer fixture ``gpu`` (``-m 'not gpu'``
    runs what needs no OpenGL)."""
    for item in items:
        if _GPU_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.gpu)
