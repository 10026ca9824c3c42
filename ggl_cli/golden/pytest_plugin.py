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

An animated scene (one with ``animation:``) is compared at the frames of its ``test:
{frames: [...]}`` (or the fixture's ``frames=`` argument; default ``[0]``), each against its
own golden ``<name>.frame_0012.png``, the same names as ``ggl test``; every chosen frame is
checked before the test fails, and the failure lists each frame that did not match. The
fixture then returns a list of results, one per frame (each with ``.frame`` and ``.compare``).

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

    def check(self, image, name: str, tolerance=None, meta: dict[str, str] | None = None):
        """The :class:`~ggl_cli.golden.check.GoldenCheck` of ``image`` against the golden
        ``name`` (updating it when asked), without failing the test."""
        from ggl_cli.golden.check import check_golden
        return check_golden(image, self.path_for(name), tolerance, meta, name=name,
                            failures_dir=self.failures_dir, update=self.update,
                            update_hint="run pytest with --ggl-update-goldens")

    def problem(self, c) -> str | None:
        """Why the check ``c`` fails the test (None when it passed or was updated)."""
        if c.ok:
            return None
        golden = c.golden_path
        if c.status == "missing":
            return f"golden {golden} is missing; run pytest with --ggl-update-goldens to create it"
        if c.status == "error":
            return c.message
        assert c.compare is not None           # what is left is "fail", which carries its comparison
        note = f"; warning: {c.renderer_warning}" if c.renderer_warning else ""
        return (f"golden {golden} differs: {c.compare.reason} "
                f"(new image, difference and mask in {self.failures_dir}){note}")

    def __call__(self, image, name: str, tolerance=None, meta: dict[str, str] | None = None):
        """Assert ``image`` matches the golden ``name``; returns the CompareResult (or None
        when the golden was just written without a comparison)."""
        c = self.check(image, name, tolerance, meta)
        why = self.problem(c)
        if why is not None:
            pytest.fail(why, pytrace=False)
        return c.compare


def _safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("._") or "scene"


class SceneGoldenChecker:
    """Callable behind ``ggl_scene_golden``: ``ggl_scene_golden(scene, name=None, tolerance=None,
    frames=None)``.

    Returns the render's :class:`~ggl_cli.pipeline.RenderResult` with ``.compare`` set to the
    CompareResult (None when the golden was just written); for an animated scene a list of
    them, one per chosen frame (``frames``, else the scene's ``test: {frames: [...]}``, else
    ``[0]``), each with ``.frame``, compared with ``<name>.frame_0012.png``."""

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

    def __call__(self, scene: Any, name: str | None = None, tolerance=None, frames=None):
        from ggl_cli.errors import GglError
        from ggl_cli.golden.check import sequence_frame_name
        from ggl_cli.golden.runner import golden_frames, golden_metadata, tolerance_for
        if name is None:
            name = _safe_name(self.test_name if isinstance(scene, dict) else Path(scene).stem)
        parsed = self.parse(scene, name)
        if tolerance is None:
            tolerance = tolerance_for(parsed.scene.test)
        try:
            chosen = golden_frames(parsed, frames)
        except GglError as exc:
            pytest.fail(f"scene {name}: {exc.format()}", pytrace=False)
        renderer = self._renderer_fn()
        meta = golden_metadata(renderer, parsed.path)
        if chosen is None:
            try:
                result = renderer.render(parsed)
            except GglError as exc:
                pytest.fail(f"scene {name} did not render: {exc.format()}", pytrace=False)
            result.compare = self.checker(result.pixels, name, tolerance, meta)
            return result
        results, problems = [], []
        for k in chosen:                        # every frame is checked before the test fails
            try:
                result = renderer.render(parsed, frame=k)
            except GglError as exc:
                problems.append(f"scene {name} frame {k} did not render: {exc.format()}")
                continue
            c = self.checker.check(result.pixels, sequence_frame_name(name, k), tolerance, meta)
            result.compare, result.frame = c.compare, k
            why = self.checker.problem(c)
            if why is not None:
                problems.append(f"frame {k}: {why}")
            results.append(result)
        if problems:
            pytest.fail(f"scene {name}: {len(problems)} of {len(chosen)} frame(s) failed:\n"
                        + "\n".join("  " + p for p in problems), pytrace=False)
        return results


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
