"""Golden comparison rules, diff/mask images, FLIP, PNG loading and golden metadata."""

from __future__ import annotations

import os
import sys
import zlib

import numpy as np
import pytest
from PIL import Image

from ggl_cli.errors import AssetError, OptionError
from ggl_cli.golden import compare as compare_mod
from ggl_cli.golden.compare import (
    MASK_COLOR,
    MASK_DIM,
    Tolerance,
    compare_images,
    flip_available,
    flip_mean,
    load_png,
    png_bytes,
)
from ggl_cli.golden.metadata import (
    GOLDEN_KEYS,
    atomic_write_bytes,
    encode_png_with_metadata,
    read_png_metadata,
    renderer_mismatch,
    write_png_with_metadata,
)
from ggl_cli.golden.pytest_plugin import GoldenChecker


def base_image(h: int = 20, w: int = 30, channels: int = 3, seed: int = 1) -> np.ndarray:
    """Random pixels in 20..235 so +-6 never clips."""
    rng = np.random.default_rng(seed)
    return rng.integers(20, 236, size=(h, w, channels), dtype=np.uint8)


def shifted(img: np.ndarray, delta: int, channel: int) -> np.ndarray:
    out = img.astype(np.int16)
    out[:, :, channel] += delta
    return out.astype(np.uint8)


# -- per-pixel threshold ------------------------------------------------------------------

@pytest.mark.parametrize("channel", [0, 1, 2])
@pytest.mark.parametrize("sign", [1, -1])
def test_diff_of_exactly_threshold_passes_everywhere(channel, sign):
    exp = base_image()
    act = shifted(exp, sign * 5, channel)
    r = compare_images(act, exp, Tolerance(pixel_threshold=5, max_failed_fraction=0.0))
    assert r.passed
    assert not r.identical
    assert r.failed_pixels == 0
    assert r.max_channel_diff == 5
    assert r.mean_abs_diff == pytest.approx(5 / 3)
    assert r.rmse == pytest.approx(np.sqrt(25 / 3))
    assert r.psnr == pytest.approx(20 * np.log10(255 / np.sqrt(25 / 3)))


@pytest.mark.parametrize("channel", [0, 1, 2])
@pytest.mark.parametrize("sign", [1, -1])
def test_diff_of_threshold_plus_one_fails_every_pixel(channel, sign):
    exp = base_image()
    act = shifted(exp, sign * 6, channel)
    r = compare_images(act, exp, Tolerance(pixel_threshold=5, max_failed_fraction=0.5))
    assert not r.passed
    assert r.failed_pixels == r.total_pixels == 20 * 30
    assert r.failed_fraction == 1.0
    assert r.max_channel_diff == 6
    assert "600 of 600 pixels" in r.reason


def test_single_pixel_over_threshold_is_counted_once():
    exp = base_image()
    act = exp.copy()
    act[3, 4] = exp[3, 4] + np.array([6, 6, 6], np.uint8)   # all channels: still one pixel
    act[5, 6, 1] = exp[5, 6, 1] - 5                          # at threshold: passes
    r = compare_images(act, exp, Tolerance(5, 0.0))
    assert r.failed_pixels == 1
    assert not r.passed
    assert np.argwhere(r.fail_mask()).tolist() == [[3, 4]]


def test_default_tolerance_values():
    t = Tolerance()
    assert (t.pixel_threshold, t.max_failed_fraction) == (5, 0.001)
    exp = base_image()
    assert compare_images(shifted(exp, 5, 0), exp).passed
    assert not compare_images(shifted(exp, 6, 0), exp).passed


# -- failed fraction ----------------------------------------------------------------------

def with_failing_pixels(exp: np.ndarray, n: int) -> np.ndarray:
    act = exp.copy()
    flat = act.reshape(-1, exp.shape[2])
    flat[:n, 0] = np.where(flat[:n, 0] > 127, flat[:n, 0] - 100, flat[:n, 0] + 100)
    return act


@pytest.mark.parametrize("h,w,fraction,allowed", [
    (100, 100, 0.001, 10),       # exactly 0.1 %
    (1000, 1000, 0.001, 1000),   # exactly 0.1 % of a megapixel
    (10, 10, 0.07, 7),           # 0.07 * 100 is 7.000000000000001 in floats
    (10, 10, 0.0, 0),
])
def test_failed_fraction_boundary(h, w, fraction, allowed):
    exp = base_image(h, w)
    tol = Tolerance(5, fraction)
    at = compare_images(with_failing_pixels(exp, allowed), exp, tol)
    assert at.failed_pixels == allowed
    assert at.passed, at.reason
    over = compare_images(with_failing_pixels(exp, allowed + 1), exp, tol)
    assert over.failed_pixels == allowed + 1
    assert not over.passed
    assert over.failed_fraction == pytest.approx((allowed + 1) / (h * w))


def test_tolerance_validation():
    for bad in (dict(pixel_threshold=-1), dict(pixel_threshold=256),
                dict(pixel_threshold=2.5), dict(max_failed_fraction=1.5),
                dict(max_failed_fraction=-0.1)):
        with pytest.raises(OptionError):
            Tolerance(**bad)
    Tolerance(0, 0.0)
    Tolerance(255, 1.0)


# -- identical shortcut -------------------------------------------------------------------

def test_identical_bytes_pass_without_computing_diffs(monkeypatch):
    def boom(*a, **k):
        raise AssertionError("diff computed for identical images")

    monkeypatch.setattr(compare_mod, "_channel_absdiff", boom)
    exp = base_image(channels=4)
    r = compare_images(exp.copy(), exp, Tolerance(0, 0.0))
    assert r.identical and r.passed
    assert (r.failed_pixels, r.max_channel_diff, r.rmse) == (0, 0, 0.0)
    assert r.psnr == float("inf")
    # the same patch is hit as soon as the bytes differ: the shortcut is what avoided it
    act = exp.copy()
    act[0, 0, 0] ^= 1
    with pytest.raises(AssertionError, match="diff computed"):
        compare_images(act, exp)


def test_one_bit_difference_is_not_identical():
    exp = base_image()
    act = exp.copy()
    act[7, 7, 2] += 1
    r = compare_images(act, exp, Tolerance(0, 0.0))
    assert not r.identical
    assert not r.passed
    assert r.failed_pixels == 1 and r.max_channel_diff == 1


# -- channels -----------------------------------------------------------------------------

def test_alpha_compared_when_both_have_it():
    exp = base_image(channels=4)
    r = compare_images(shifted(exp, 6, 3), exp, Tolerance(5, 0.0))
    assert r.channels == 4
    assert not r.passed and r.failed_pixels == r.total_pixels


def test_only_common_channels_compared():
    rgb = base_image(channels=3)
    rgba = np.concatenate([rgb, np.full(rgb.shape[:2] + (1,), 7, np.uint8)], axis=2)
    r = compare_images(rgba, rgb, Tolerance(0, 0.0))
    assert r.channels == 3
    assert r.passed and not r.identical
    assert r.max_channel_diff == 0


def test_grayscale_input_is_expanded():
    g = base_image(channels=3)[:, :, 0]
    r = compare_images(g, np.repeat(g[:, :, None], 3, axis=2))
    assert r.passed


def test_wrong_dtype_rejected():
    with pytest.raises(ValueError, match="uint8"):
        compare_images(base_image().astype(np.float32), base_image())


# -- size mismatch ------------------------------------------------------------------------

def test_size_mismatch_is_a_failure_with_reason():
    exp = base_image(6, 8)
    act = base_image(8, 6)
    r = compare_images(act, exp, Tolerance(255, 1.0))   # even the loosest tolerance
    assert r.size_mismatch and not r.passed and not r.identical
    assert "size mismatch" in r.reason and "6x8" in r.reason and "8x6" in r.reason
    assert r.failed_fraction == 1.0
    assert r.mean_abs_diff is None and r.psnr is None
    mask = r.mask_image()
    assert mask.shape == (8, 8, 3)
    red = np.all(mask == MASK_COLOR, axis=2)
    # outside the 6x6 overlap every pixel is marked failing
    assert red[6:, :].all() and red[:, 6:].all()
    assert r.diff_image().shape == (8, 8, 3)


def test_same_pixels_but_different_size_does_not_compare_equal():
    exp = base_image(6, 8)
    act = exp[:, :6].copy()
    r = compare_images(act, exp)
    assert r.size_mismatch and not r.passed
    red = np.all(r.mask_image() == MASK_COLOR, axis=2)
    assert not red[:, :6].any()      # the overlap matches exactly
    assert red[:, 6:].all()


# -- diff and mask images -----------------------------------------------------------------

def test_diff_image_is_amplified_abs_difference():
    exp = np.full((4, 5, 3), 100, np.uint8)
    act = exp.copy()
    act[1, 2] = (103, 80, 160)      # diffs 3, 20, 60
    act[3, 0] = (99, 100, 100)      # diff 1
    r = compare_images(act, exp)
    d = r.diff_image()
    assert d.dtype == np.uint8 and d.shape == (4, 5, 3)
    want = np.zeros((4, 5, 3), np.uint8)
    want[1, 2] = (30, 200, 255)     # x10, clipped
    want[3, 0] = (10, 0, 0)
    np.testing.assert_array_equal(d, want)
    assert r.diff_image() is d      # cached


def test_diff_image_shows_alpha_difference_as_gray():
    exp = np.full((2, 2, 4), 200, np.uint8)
    act = exp.copy()
    act[0, 1, 3] = 190
    d = compare_images(act, exp).diff_image()
    np.testing.assert_array_equal(d[0, 1], [100, 100, 100])
    assert not d[1].any() and not d[0, 0].any()


def test_mask_image_marks_failing_pixels_red_over_dimmed_gray():
    exp = np.zeros((3, 4, 3), np.uint8)
    exp[:, :] = (200, 100, 50)
    act = exp.copy()
    act[2, 3] = (0, 100, 50)         # fails
    act[0, 0] = (205, 100, 50)       # at threshold: not marked
    r = compare_images(act, exp)
    m = r.mask_image()
    gray = int(np.rint((0.299 * 200 + 0.587 * 100 + 0.114 * 50) * MASK_DIM))
    want = np.full((3, 4, 3), gray, np.uint8)
    want[2, 3] = MASK_COLOR
    np.testing.assert_array_equal(m, want)


def test_identical_images_have_black_diff_and_unmarked_mask():
    exp = base_image()
    r = compare_images(exp.copy(), exp)
    assert not r.diff_image().any()
    assert not np.all(r.mask_image() == MASK_COLOR, axis=2).any()


def test_metrics_are_json_ready():
    import json

    exp = base_image()
    r = compare_images(exp.copy(), exp)
    m = r.metrics()
    json.dumps(m, allow_nan=False)
    assert m["psnr"] is None and m["identical"] is True
    assert m["tolerance"] == {"pixel_threshold": 5, "max_failed_fraction": 0.001,
                              "blob_threshold": 32, "blob_erode": 3}
    assert (m["fraction_passed"], m["blob_passed"], m["strong_pixels"], m["blob_pixels"],
            m["blob_boxes"]) == (True, True, 0, 0, [])


# -- FLIP ---------------------------------------------------------------------------------

@pytest.mark.skipif(not flip_available(), reason="flip-evaluator not installed")
def test_flip_mean_zero_for_identical_and_positive_for_different():
    exp = base_image(32, 32)
    same = flip_mean(exp.copy(), exp)
    assert same is not None
    assert same[0] == pytest.approx(0.0, abs=1e-6)
    act = exp.copy()
    act[8:16, 8:16] = 0
    mean, emap = flip_mean(act, exp)
    assert mean > same[0] + 0.01
    assert emap.dtype == np.uint8 and emap.shape == (32, 32, 3)
    # the error map is brighter where the images differ
    inside = emap[9:15, 9:15].astype(float).mean()
    outside = emap[24:, 24:].astype(float).mean()
    assert inside > outside + 20


def test_flip_degrades_to_none_without_package(monkeypatch):
    monkeypatch.setitem(sys.modules, "flip_evaluator", None)   # import raises ImportError
    assert not flip_available()
    assert flip_mean(base_image(), base_image(seed=2)) is None


def test_flip_none_on_size_mismatch():
    assert flip_mean(base_image(4, 4), base_image(4, 5)) is None


# -- PNG loading --------------------------------------------------------------------------

@pytest.mark.parametrize("channels,mode", [(3, "RGB"), (4, "RGBA")])
def test_load_png_round_trip(tmp_path, channels, mode):
    img = base_image(channels=channels)
    p = tmp_path / "x.png"
    Image.fromarray(img, mode).save(p)
    got = load_png(p)
    assert got.dtype == np.uint8
    np.testing.assert_array_equal(got, img)


def test_load_png_grayscale_and_palette(tmp_path):
    g = base_image()[:, :, 0]
    Image.fromarray(g, "L").save(tmp_path / "g.png")
    np.testing.assert_array_equal(load_png(tmp_path / "g.png"), np.repeat(g[:, :, None], 3, 2))
    rgb = np.zeros((4, 4, 3), np.uint8)
    rgb[1, 1] = (255, 0, 0)
    Image.fromarray(rgb).convert("P").save(tmp_path / "p.png")
    np.testing.assert_array_equal(load_png(tmp_path / "p.png"), rgb)


def test_load_png_errors_are_asset_errors(tmp_path):
    with pytest.raises(AssetError, match="not found"):
        load_png(tmp_path / "nope.png")
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"\x89PNG\r\n\x1a\n garbage")
    with pytest.raises(AssetError) as ei:
        load_png(bad)
    assert ei.value.diagnostics[0].file == str(bad)


def test_png_bytes_decode_to_same_pixels():
    import io

    img = base_image(channels=4)
    data = png_bytes(img)
    assert data == png_bytes(img.copy())
    np.testing.assert_array_equal(np.array(Image.open(io.BytesIO(data))), img)


# -- metadata -----------------------------------------------------------------------------

META = {"renderer": "llvmpipe (LLVM 15.0.6, 256 bits)", "gl_version": "4.5 (Core Profile) Mesa 22.3.6",
        "ggl_version": "0.1.0", "scene": "scenes/cornell.yaml"}


def png_chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, out = 8, []
    while pos < len(data):
        n = int.from_bytes(data[pos:pos + 4], "big")
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + n]
        crc = int.from_bytes(data[pos + 8 + n:pos + 12 + n], "big")
        assert zlib.crc32(kind + body) == crc
        out.append((kind, body))
        pos += 12 + n
    return out


def test_metadata_round_trip(tmp_path):
    img = base_image(channels=4)
    p = write_png_with_metadata(tmp_path / "g" / "scene.png", img, META)
    assert p == tmp_path / "g" / "scene.png"
    assert read_png_metadata(p) == META
    np.testing.assert_array_equal(load_png(p), img)


def test_metadata_bytes_deterministic_and_ordered(tmp_path):
    img = base_image()
    reordered = dict(reversed(list(META.items())))
    a = write_png_with_metadata(tmp_path / "a.png", img, META).read_bytes()
    b = write_png_with_metadata(tmp_path / "b.png", img.copy(), reordered).read_bytes()
    assert a == b
    assert a == encode_png_with_metadata(img, META)
    chunks = png_chunks(a)
    kinds = [k for k, _ in chunks]
    assert b"tIME" not in kinds
    texts = [body.split(b"\0", 1)[0].decode() for k, body in chunks if k == b"tEXt"]
    assert texts == list(GOLDEN_KEYS)
    # different pixels or metadata do change the bytes
    assert encode_png_with_metadata(img, {**META, "scene": "other.yaml"}) != a
    assert encode_png_with_metadata(shifted(img, 1, 0), META) != a


def test_metadata_extra_keys_and_unicode(tmp_path):
    meta = {**META, "scene": "scènes/démo — ☀.yaml", "zeta": "1", "alpha": "2", "none": None}
    p = write_png_with_metadata(tmp_path / "u.png", base_image(), meta)
    got = read_png_metadata(p)
    assert got["scene"] == "scènes/démo — ☀.yaml"
    assert got["zeta"] == "1" and got["alpha"] == "2" and "none" not in got


def test_read_metadata_of_plain_png_is_empty(tmp_path):
    Image.fromarray(base_image()).save(tmp_path / "plain.png")
    assert read_png_metadata(tmp_path / "plain.png") == {}
    with pytest.raises(AssetError):
        read_png_metadata(tmp_path / "missing.png")


def test_atomic_write_keeps_old_file_and_leaves_no_temp(tmp_path, monkeypatch):
    target = tmp_path / "golden.png"
    write_png_with_metadata(target, base_image(), META)
    before = target.read_bytes()

    def failing_replace(src, dst):
        raise OSError("disk full")

    import ggl_cli.writers.atomic as atomic_mod
    monkeypatch.setattr(atomic_mod.os, "replace", failing_replace)
    with pytest.raises(OSError, match="disk full"):
        write_png_with_metadata(target, base_image(seed=9), META)
    monkeypatch.undo()
    assert target.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["golden.png"]


def test_atomic_write_permissions_are_not_private(tmp_path):
    p = atomic_write_bytes(tmp_path / "f.bin", b"abc")
    assert p.read_bytes() == b"abc"
    umask = os.umask(0)
    os.umask(umask)
    assert p.stat().st_mode & 0o777 == 0o666 & ~umask


def test_renderer_mismatch_warning():
    assert renderer_mismatch(META, dict(META)) is None
    assert renderer_mismatch(META, {}) is None
    w = renderer_mismatch(META, {**META, "renderer": "NVIDIA H100/PCIe/SSE2"})
    assert w is not None and "llvmpipe" in w and "NVIDIA" in w


# -- pytest fixture helper ----------------------------------------------------------------

def test_golden_checker_missing_update_pass_and_fail(tmp_path):
    img = base_image()
    check = GoldenChecker(tmp_path / "goldens", tmp_path / "_failures", update=False)
    with pytest.raises(pytest.fail.Exception, match="missing"):
        check(img, "thing")
    updating = GoldenChecker(tmp_path / "goldens", tmp_path / "_failures", update=True)
    assert updating(img, "thing", meta={"scene": "t.yaml"}) is None
    assert read_png_metadata(tmp_path / "goldens" / "thing.png") == {"scene": "t.yaml"}
    assert check(img, "thing").identical
    bad = img.copy()
    bad[:5, :5] = 0
    with pytest.raises(pytest.fail.Exception, match="differs"):
        check(bad, "thing")
    new = load_png(tmp_path / "_failures" / "thing.new.png")
    np.testing.assert_array_equal(new, bad)
    mask = load_png(tmp_path / "_failures" / "thing.mask.png")
    assert np.all(mask[:5, :5] == MASK_COLOR)
    # updating rewrites a failing golden
    updating(bad, "thing")
    assert check(bad, "thing").identical
