"""The one golden check (ggl_cli.golden.check): verdicts, update modes, failure-file names,
and that its three users — ``ggl test`` (runner + report), the pytest fixtures, and the
project's own golden tests — leave the same failure files for the same failing image."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import assert_matches_golden

from ggl_cli.golden.check import (
    FAILURE_KINDS,
    UPDATE_ALWAYS,
    check_golden,
    failure_paths,
    golden_file,
    safe_name,
    sequence_frame_name,
    write_failure_files,
)
from ggl_cli.golden.compare import BLOB_CORE_COLOR, MASK_COLOR, Tolerance, compare_images, load_png
from ggl_cli.golden.metadata import read_png_metadata, write_png_with_metadata

META = {"renderer": "llvmpipe (LLVM 15.0.6, 256 bits)", "gl_version": "4.5", "scene": "s.yaml"}


def image(seed: int = 1, h: int = 24, w: int = 32) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.integers(0, 256, (h, w, 3), dtype=np.uint8)


def broken(img: np.ndarray) -> np.ndarray:
    out = img.copy()
    out[:6, :8] = 255 - out[:6, :8]
    return out


# -- names --------------------------------------------------------------------------------

def test_names_goldens_and_failure_files(tmp_path):
    assert golden_file(tmp_path, "ball") == tmp_path / "ball.png"
    assert golden_file(tmp_path, sequence_frame_name("orbit", 3)) == tmp_path / "orbit.frame_0003.png"
    assert golden_file(tmp_path, "orbit/frame_0003") == tmp_path / "orbit" / "frame_0003.png"
    assert failure_paths(tmp_path, "orbit/frame_0003") == {
        k: tmp_path / "orbit" / f"frame_0003.{k}.png" for k in ("new", "diff", "mask")}
    assert FAILURE_KINDS == ("new", "diff", "mask")
    for bad in ("", "/abs", "a//b", "../up", "a/./b", "a/"):
        with pytest.raises(ValueError):
            failure_paths(tmp_path, bad)
    assert safe_name("my scene!/frame 1") == "my_scene/frame_1"
    assert safe_name("..") == "scene"


def test_write_failure_files_writes_what_explains_the_verdict(tmp_path):
    a, b = image(), broken(image())
    paths = write_failure_files(tmp_path, "x", b, compare_images(b, a))
    assert list(paths) == ["new", "diff", "mask", "blob"]     # the 6x8 block is a blob
    np.testing.assert_array_equal(load_png(paths["new"]), b)
    assert np.all(load_png(paths["mask"])[:6, :8] == MASK_COLOR)
    assert np.all(load_png(paths["blob"])[2:4, 2:6] == BLOB_CORE_COLOR)
    # the same failure without the compactness test: no blob picture
    no_blob = Tolerance(blob_erode=0)
    paths = write_failure_files(tmp_path, "z", b, compare_images(b, a, no_blob))
    assert list(paths) == ["new", "diff", "mask"]
    only_new = write_failure_files(tmp_path, "y", a, compare_images(a, a))   # identical
    assert list(only_new) == ["new"]


# -- verdicts and update modes -------------------------------------------------------------

def test_missing_pass_fail_and_error(tmp_path):
    img = image()
    golden = tmp_path / "goldens" / "g.png"
    c = check_golden(img, golden, None, META, failures_dir=tmp_path / "f")
    assert (c.status, c.exit_code, c.compare, c.golden_path) == ("missing", 1, None, golden)
    assert "run with --update to create it" in c.message and not golden.exists()

    write_png_with_metadata(golden, img, META)
    c = check_golden(img, golden, None, META)
    assert c.status == "pass" and c.same_bytes and c.compare.identical and c.exit_code == 0

    # other metadata, same pixels: decoded and compared, still a pass (with the warning)
    c = check_golden(img, golden, None, {**META, "renderer": "NVIDIA"})
    assert c.status == "pass" and not c.same_bytes and c.compare.identical
    assert "NVIDIA" in c.renderer_warning

    c = check_golden(broken(img), golden, Tolerance(), META, failures_dir=tmp_path / "f")
    assert c.status == "fail" and c.exit_code == 1 and not c.compare.passed
    assert c.failure_files == failure_paths(tmp_path / "f", "g", FAILURE_KINDS + ("blob",))
    assert all(p.is_file() for p in c.failure_files.values())
    # without a failures folder nothing is written
    c2 = check_golden(broken(img), golden, Tolerance(), META, name="other",
                      failures_dir=None)
    assert c2.status == "fail" and c2.failure_files == {}
    assert not (tmp_path / "other.new.png").exists()

    golden.write_bytes(b"not a png")
    c = check_golden(img, golden, None, META, update_hint="run pytest --update-goldens")
    assert c.status == "error" and c.exit_code == 2 and c.error is not None
    assert "run pytest --update-goldens to rewrite it" in c.message


def test_update_failing_writes_only_missing_unreadable_and_failing(tmp_path):
    img = image()
    golden = tmp_path / "g.png"
    c = check_golden(img, golden, None, META, update=True)
    assert c.status == "updated" and c.compare is None and read_png_metadata(golden) == META
    near = img.copy()
    near[0, 0] = np.clip(near[0, 0].astype(int) + 3, 0, 255)      # within tolerance
    before = golden.read_bytes()
    c = check_golden(near, golden, None, META, update=True)
    assert c.status == "pass" and golden.read_bytes() == before      # passing: untouched
    c = check_golden(broken(img), golden, None, META, update=True, failures_dir=tmp_path / "f")
    assert c.status == "updated" and c.compare is not None and not c.compare.passed
    assert c.failure_files == {} and not (tmp_path / "f").exists()  # updated: no failure files
    assert check_golden(broken(img), golden, None, META).same_bytes
    golden.write_bytes(b"junk")
    assert check_golden(img, golden, None, META, update="failing").status == "updated"


def test_update_always_and_candidates(tmp_path):
    img = image()
    shared = tmp_path / "g.png"
    per_renderer = tmp_path / "llvmpipe" / "g.png"
    write_png_with_metadata(shared, img, META)
    # the first existing candidate is compared; updates go to the target
    c = check_golden(img, [per_renderer, shared], None, META)
    assert c.status == "pass" and c.golden_path == shared and c.name == "g"
    c = check_golden(broken(img), [per_renderer, shared], None, META, update=True)
    assert c.status == "updated" and c.golden_path == per_renderer and per_renderer.is_file()
    # "always": rewritten without comparing, even when it passes
    stamp = {**META, "ggl_version": "9"}
    c = check_golden(img, shared, None, stamp, update=UPDATE_ALWAYS)
    assert c.status == "updated" and read_png_metadata(shared)["ggl_version"] == "9"
    with pytest.raises(ValueError):
        check_golden(img, shared, None, META, update="sometimes")


# -- the three users agree ------------------------------------------------------------------

class _Config:
    """A pytest config without --update-goldens (the real one may carry it)."""

    def getoption(self, name):
        return False


def _files(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*.png")}


@pytest.mark.parametrize("name", ["ball", "suite/orbit.frame_0003"])
def test_the_three_users_write_the_same_failure_files(tmp_path, renderer, name):
    """One failing image, checked by ``ggl test``'s path (judge_image, then the report it
    writes), by the ``ggl_golden`` fixture and by the project's own golden tests: the same
    failure files, ``<name>.new.png``, ``.diff.png``, ``.mask.png`` and (the broken block
    being a compact blob) ``.blob.png``, with the same bytes."""
    from ggl_cli.golden.pytest_plugin import GoldenChecker
    from ggl_cli.golden.report import write_report
    from ggl_cli.golden.runner import judge_image
    from ggl_cli.pipeline import output_metadata

    scene = tmp_path / "ball.yaml"
    meta = output_metadata(renderer, scene)
    good = image()
    bad = broken(good)
    goldens = tmp_path / "goldens"
    write_png_with_metadata(golden_file(goldens, name), good, meta)
    before = golden_file(goldens, name).read_bytes()
    expected = {f"{name}.{kind}.png" for kind in FAILURE_KINDS + ("blob",)}

    # 1. ggl test: the verdict, then the report's images folder
    result, code = judge_image(name, bad, meta, Tolerance(), [golden_file(goldens, name)],
                               golden_file(goldens, name), update=False, scene=scene)
    assert (result.status, code) == ("fail", 1)
    write_report([result], tmp_path / "report", compute_flip=False)
    runner_dir = tmp_path / "report" / "images"

    # 2. the pytest fixture
    plugin_dir = tmp_path / "plugin_failures"
    with pytest.raises(pytest.fail.Exception, match="differs"):
        GoldenChecker(goldens, plugin_dir, update=False)(bad, name, meta=meta)

    # 3. the project's own golden tests
    own_dir = tmp_path / "own_failures"
    with pytest.raises(AssertionError, match="see "):
        assert_matches_golden(_Config(), renderer, scene, bad, name, goldens=goldens,
                              failures=own_dir)

    assert _files(runner_dir) == _files(plugin_dir) == _files(own_dir) == expected
    for f in expected:
        assert (runner_dir / f).read_bytes() == (plugin_dir / f).read_bytes() \
            == (own_dir / f).read_bytes()
    assert golden_file(goldens, name).read_bytes() == before       # nobody touched the golden
