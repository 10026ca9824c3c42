"""pytest plugin (entry point ``ggl``): golden-image options and the ``ggl_golden`` fixture.

Owns the command-line options (``--update-goldens`` for the project's own tests,
``--ggl-update-goldens`` for the fixture) and the ``ggl_golden`` fixture, which compares
an image array with ``<test folder>/goldens/<name>.png``. On a mismatch it saves the new
image, the amplified difference and the failing-pixel mask under ``<test folder>/_failures/``
and fails the test with the metrics. With either update option, missing or failing goldens
are (re)written; passing ones are left untouched. Loaded into every pytest run, so nothing
heavy is imported until the fixture is used.
"""

from __future__ import annotations

from pathlib import Path

import pytest


def pytest_addoption(parser):
    group = parser.getgroup("ggl")
    group.addoption("--update-goldens", action="store_true", default=False,
                    help="rewrite golden images of the project's own tests")
    group.addoption("--ggl-update-goldens", action="store_true", default=False,
                    help="rewrite missing or failing goldens used by the ggl_golden fixture")


class GoldenChecker:
    """Callable behind the ``ggl_golden`` fixture: ``ggl_golden(image, name, tolerance=...)``."""

    def __init__(self, goldens_dir: Path, failures_dir: Path, update: bool):
        self.goldens_dir = goldens_dir
        self.failures_dir = failures_dir
        self.update = update

    def path_for(self, name: str) -> Path:
        return self.goldens_dir / f"{name}.png"

    def __call__(self, image, name: str, tolerance=None, meta: dict[str, str] | None = None):
        """Assert ``image`` matches the golden ``name``; returns the CompareResult (or None
        when the golden was just written)."""
        from ggl_cli.golden.compare import compare_images, load_png, png_bytes
        from ggl_cli.golden.metadata import atomic_write_bytes, write_png_with_metadata

        golden = self.path_for(name)
        if not golden.exists():
            if self.update:
                write_png_with_metadata(golden, image, meta or {})
                return None
            pytest.fail(f"golden {golden} is missing; run pytest with --ggl-update-goldens "
                        f"to create it", pytrace=False)
        result = compare_images(image, load_png(golden), tolerance)
        if result.passed:
            return result
        if self.update:
            write_png_with_metadata(golden, image, meta or {})
            return result
        stem = self.failures_dir / name
        atomic_write_bytes(stem.with_name(stem.name + ".new.png"), png_bytes(result.actual))
        atomic_write_bytes(stem.with_name(stem.name + ".diff.png"), png_bytes(result.diff_image()))
        atomic_write_bytes(stem.with_name(stem.name + ".mask.png"), png_bytes(result.mask_image()))
        pytest.fail(f"golden {golden} differs: {result.reason} "
                    f"(new image, difference and mask in {self.failures_dir})", pytrace=False)


@pytest.fixture
def ggl_golden(request) -> GoldenChecker:
    """Compare an image with ``<test folder>/goldens/<name>.png`` (see :class:`GoldenChecker`)."""
    folder = Path(request.path).parent
    cfg = request.config
    update = bool(cfg.getoption("--ggl-update-goldens") or cfg.getoption("--update-goldens"))
    return GoldenChecker(folder / "goldens", folder / "_failures", update)
