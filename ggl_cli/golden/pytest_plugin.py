"""pytest plugin (entry point ``ggl``): golden-image options and fixtures.

Owns the command-line options (``--update-goldens`` for the project's own tests,
``--ggl-update-goldens`` for the fixtures) and three fixtures:

- ``ggl_golden(image, name, tolerance=None, meta=None)`` compares an image array with
  ``<test folder>/goldens/<name>.png``;
- ``ggl_scene_golden(scene, name=None, tolerance=None)`` renders a scene (a path to a
  YAML file, relative paths from the test's folder, or a dict) with a warm session
  renderer and compares the image the same way (golden name: the file's stem, or the
  test's name for a dict). The tolerance is the argument (a
  :class:`~ggl_cli.golden.compare.Tolerance`, compactness test included), else the
  scene's ``test:`` block, else the default rule;
- ``ggl_renderer``: the session's warm :class:`~ggl_cli.pipeline.Renderer` (one GL context).

Both fixtures check with :func:`ggl_cli.golden.check.check_golden`, the same check as
``ggl test``. On a mismatch the new image, the amplified difference and the failing-pixel
mask are saved as ``<test folder>/_failures/<name>.new.png``, ``.diff.png`` and
``.mask.png`` (plus ``.blob.png`` when the compactness test failed; the names every
golden user writes) and the test fails with the metrics.
With either update option, missing, unreadable or failing goldens are (re)written (with
renderer metadata for scenes); passing ones are left untouched. Loaded into every pytest
run, so nothing heavy is imported until a fixture is used.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest


def pytest_addoption(parser):
    group = parser.getgroup("ggl")
    group.addoption("--update-goldens", action="store_true", default=False,
                    help="rewrite golden images of the project's own tests")
    group.addoption("--ggl-update-goldens", action="store_true", default=False,
                    help="rewrite missing or failing goldens used by the ggl_golden and "
                         "ggl_scene_golden fixtures")


def _update_requested(config) -> bool:
    return bool(config.getoption("--ggl-update-goldens") or config.getoption("--update-goldens"))


class GoldenChecker:
    """Callable behind the ``ggl_golden`` fixture: ``ggl_golden(image, name, tolerance=...)``.

    The check itself is :func:`ggl_cli.golden.check.check_golden`; this turns its verdict
    into a passing return or ``pytest.fail``."""

    def __init__(self, goldens_dir: Path, failures_dir: Path, update: bool):
        self.goldens_dir = goldens_dir
        self.failures_dir = failures_dir
        self.update = update

    def path_for(self, name: str) -> Path:
        from ggl_cli.golden.check import golden_file
        return golden_file(self.goldens_dir, name)

    def __call__(self, image, name: str, tolerance=None, meta: dict[str, str] | None = None):
        """Assert ``image`` matches the golden ``name``; returns the CompareResult (or None
        when the golden was just written without a comparison)."""
        from ggl_cli.golden.check import check_golden

        golden = self.path_for(name)
        c = check_golden(image, golden, tolerance, meta, name=name,
                         failures_dir=self.failures_dir, update=self.update,
                         update_hint="run pytest with --ggl-update-goldens")
        if c.ok:
            return c.compare
        if c.status == "missing":
            pytest.fail(f"golden {golden} is missing; run pytest with --ggl-update-goldens "
                        f"to create it", pytrace=False)
        if c.status == "error":
            pytest.fail(c.message, pytrace=False)
        assert c.compare is not None           # what is left is "fail", which carries its comparison
        note = f"; warning: {c.renderer_warning}" if c.renderer_warning else ""
        pytest.fail(f"golden {golden} differs: {c.compare.reason} "
                    f"(new image, difference and mask in {self.failures_dir}){note}", pytrace=False)


def _safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("._") or "scene"


class SceneGoldenChecker:
    """Callable behind ``ggl_scene_golden``: ``ggl_scene_golden(scene, name=None, tolerance=None)``.

    Returns the render's :class:`~ggl_cli.pipeline.RenderResult` with ``.compare`` set to the
    CompareResult (None when the golden was just written)."""

    def __init__(self, checker: GoldenChecker, renderer_fn, test_dir: Path, test_name: str):
        self.checker = checker
        self._renderer_fn = renderer_fn
        self.test_dir = test_dir
        self.test_name = test_name

    def parse(self, scene: Any, name: str):
        from ggl_cli.errors import GglError
        from ggl_cli.pipeline import load_scene
        try:
            if isinstance(scene, dict):
                import yaml

                from ggl_cli.io.yamlmarks import load_yaml_text
                from ggl_cli.schema.validate import validate_scene
                text = yaml.safe_dump(scene, sort_keys=False)
                path = self.test_dir / f"{name}.yaml"   # relative assets resolve from the test folder
                data, marks = load_yaml_text(text, f"{path} (scene dict)")
                return validate_scene(data, marks, path, text)
            p = Path(scene)
            return load_scene(p if p.is_absolute() else self.test_dir / p)
        except GglError as exc:
            pytest.fail(f"scene {name}: {exc.format()}", pytrace=False)

    def __call__(self, scene: Any, name: str | None = None, tolerance=None):
        from ggl_cli.errors import GglError
        from ggl_cli.golden.runner import golden_metadata, tolerance_for
        if name is None:
            name = _safe_name(self.test_name if isinstance(scene, dict) else Path(scene).stem)
        parsed = self.parse(scene, name)
        if tolerance is None:
            tolerance = tolerance_for(parsed.scene.test)
        renderer = self._renderer_fn()
        try:
            result = renderer.render(parsed)
        except GglError as exc:
            pytest.fail(f"scene {name} did not render: {exc.format()}", pytrace=False)
        meta = golden_metadata(renderer, parsed.path)
        result.compare = self.checker(result.pixels, name, tolerance, meta)
        return result


@pytest.fixture(scope="session")
def ggl_renderer():
    """One warm ggl Renderer (one GL context) for the whole test session."""
    from ggl_cli.pipeline import Renderer
    r = Renderer()
    yield r
    r.release()


@pytest.fixture
def ggl_golden(request) -> GoldenChecker:
    """Compare an image with ``<test folder>/goldens/<name>.png`` (see :class:`GoldenChecker`)."""
    folder = Path(request.path).parent
    return GoldenChecker(folder / "goldens", folder / "_failures", _update_requested(request.config))


@pytest.fixture
def ggl_scene_golden(request, ggl_golden) -> SceneGoldenChecker:
    """Render a scene (path or dict) and compare it with ``<test folder>/goldens/<name>.png``."""
    return SceneGoldenChecker(ggl_golden, lambda: request.getfixturevalue("ggl_renderer"),
                              Path(request.path).parent, request.node.name)
