"""HDR images (``ggl_cli.assets.hdr``): Radiance RGBE and OpenEXR -> float32 linear RGB.

Radiance files are written here by :func:`write_hdr` or built byte by byte (flat, new-style
and old-style RLE, a mix, ``+Y`` / ``-X`` orientations, XYZE), and the decoded pixels are
compared with values computed here from stb_image's formula ``c * 2**(e - 136)``. EXR files
are written with the OpenEXR package. Every bad file is an AssetError naming it; a header
claiming a huge image fails before anything is allocated. No GPU is needed.
"""

from __future__ import annotations

import os
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from conftest import shared_assets

from ggl_cli.assets.hdr import (
    HDR_EXTENSIONS,
    XYZ_TO_REC709,
    HdrImage,
    is_hdr_path,
    load_hdr,
    read_hdr_header,
    write_hdr,
)
from ggl_cli.errors import AssetError

HEADER = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n"


def rgbe_value(r: int, g: int, b: int, e: int) -> np.ndarray:
    """stb_image's decode of one RGBE pixel, computed independently of the module."""
    if e == 0:
        return np.zeros(3, np.float32)
    return np.array([c * 2.0 ** (e - 136) for c in (r, g, b)], np.float32)


def expected(rgbe: np.ndarray) -> np.ndarray:
    """(H, W, 4) RGBE bytes -> (H, W, 3) float32, pixel by pixel."""
    h, w = rgbe.shape[:2]
    out = np.empty((h, w, 3), np.float32)
    for y in range(h):
        for x in range(w):
            out[y, x] = rgbe_value(*(int(v) for v in rgbe[y, x]))
    return out


def radiance(tmp_path: Path, body: bytes, w: int, h: int, name: str = "t.hdr", res: str | None = None,
             header: bytes = HEADER) -> Path:
    p = tmp_path / name
    p.write_bytes(header + (res or f"-Y {h} +X {w}").encode() + b"\n" + body)
    return p


def smooth(h: int, w: int) -> np.ndarray:
    """A smooth procedural image over many exponents, with flat patches, black and tiny values."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    img = np.stack([np.sin(x / 37) ** 2 * 4 + 0.01, np.cos(y / 23) ** 2 * 2 + 1e-3,
                    np.exp((x + y) / (w + h) * 12) / 100], axis=-1).astype(np.float32)
    img[h // 4: h // 2, w // 8: w // 3] = (1.5, 0.25, 3.0)
    img[h // 2: h // 2 + 3] = 0.0
    img[-2:, :5] = (1e-20, 2e-20, 0.0)
    img[-1, -1] = (6e4, 1e5, 2.5e3)
    return img


def assert_rgbe_close(got: np.ndarray, want: np.ndarray) -> None:
    """Equal within RGBE precision: each component within 1/128 of the pixel's largest one."""
    tol = want.max(axis=2, keepdims=True) / 128
    assert np.all(np.abs(got - want) <= tol)


def asset_error(p: Path, *words: str, loader=load_hdr) -> str:
    with pytest.raises(AssetError) as ei:
        loader(p)
    msg = str(ei.value)
    assert p.name in msg and "\n" not in msg, msg
    for word in words:
        assert word in msg, msg
    return msg


# -- writing and reading back ----------------------------------------------------------------
def test_round_trip_rle_and_flat(tmp_path):
    img = smooth(37, 90)
    write_hdr(tmp_path / "rle.hdr", img)
    write_hdr(tmp_path / "flat.hdr", img, rle=False)
    a, b = load_hdr(tmp_path / "rle.hdr"), load_hdr(tmp_path / "flat.hdr")
    assert isinstance(a, HdrImage)
    assert (a.width, a.height, a.source) == (90, 37, str(tmp_path / "rle.hdr"))
    assert a.pixels.dtype == np.float32 and a.pixels.shape == (37, 90, 3)
    assert a.pixels.flags["C_CONTIGUOUS"]
    assert_rgbe_close(a.pixels, img)
    assert np.array_equal(a.pixels, b.pixels)
    assert np.all(a.pixels[37 // 2] == 0)
    flat = (tmp_path / "flat.hdr").read_bytes()
    rle = (tmp_path / "rle.hdr").read_bytes()
    assert flat.startswith(b"#?RADIANCE\n") and b"\nFORMAT=32-bit_rle_rgbe\n\n-Y 37 +X 90\n" in flat
    body = flat.split(b"-Y 37 +X 90\n", 1)[1]
    assert len(body) == 37 * 90 * 4
    assert rle.split(b"-Y 37 +X 90\n", 1)[1][:4] == bytes([2, 2, 0, 90])
    assert len(rle) < len(flat)
    assert read_hdr_header(tmp_path / "rle.hdr") == (90, 37)


def test_rgbe_bytes_are_radiance_truncation(tmp_path):
    """The writer's bytes: frexp of the largest component, mantissas truncated (setcolr)."""
    img = np.array([[[1.0, 0.5, 0.25], [0.0, 0.0, 0.0], [3.0, 0.0, 1e-3], [-1.0, 2.0, 0.0]]], np.float32)
    write_hdr(tmp_path / "t.hdr", img, rle=False)
    body = (tmp_path / "t.hdr").read_bytes().split(b"+X 4\n", 1)[1]
    assert list(body) == [128, 64, 32, 129, 0, 0, 0, 0, 192, 0, 0, 130, 0, 128, 0, 130]


@pytest.mark.parametrize("w", [1, 7, 8, 9, 127, 128, 129, 300])
def test_widths_around_the_rle_limits(tmp_path, w):
    img = smooth(5, w)
    img[:, : w // 2] = 0.75          # long runs in every channel, split at 127
    write_hdr(tmp_path / "w.hdr", img)
    write_hdr(tmp_path / "f.hdr", img, rle=False)
    a, b = load_hdr(tmp_path / "w.hdr").pixels, load_hdr(tmp_path / "f.hdr").pixels
    assert_rgbe_close(a, img)
    assert np.array_equal(a, b)
    if w < 8:                                        # too narrow for RLE: written flat
        assert (tmp_path / "w.hdr").read_bytes() == (tmp_path / "f.hdr").read_bytes()


def test_writer_rejects_bad_input_and_clips_negatives(tmp_path):
    with pytest.raises(ValueError):
        write_hdr(tmp_path / "x.hdr", np.zeros((4, 4)))
    with pytest.raises(ValueError):
        write_hdr(tmp_path / "x.hdr", np.zeros((0, 4, 3)))
    with pytest.raises(ValueError):
        write_hdr(tmp_path / "x.hdr", np.full((2, 2, 3), np.nan))
    assert not (tmp_path / "x.hdr").exists()
    assert not list(tmp_path.iterdir())             # no temp files left either
    write_hdr(tmp_path / "n.hdr", np.full((2, 9, 3), -1.0))
    assert np.all(load_hdr(tmp_path / "n.hdr").pixels == 0)


# -- hand-built files ------------------------------------------------------------------------
def test_flat_bytes_decode_exactly(tmp_path):
    rgbe = np.array([[[128, 64, 0, 128], [255, 255, 255, 255], [200, 10, 3, 1]],
                     [[0, 0, 0, 0], [17, 200, 5, 136], [128, 0, 255, 100]]], np.uint8)
    p = radiance(tmp_path, rgbe.tobytes(), 3, 2)
    img = load_hdr(p)
    assert (img.width, img.height) == (3, 2)
    assert np.array_equal(img.pixels, expected(rgbe))
    assert img.pixels[0, 0].tolist() == [0.5, 0.25, 0.0]
    assert img.pixels[1, 1].tolist() == [17.0, 200.0, 5.0]


def test_new_rle_bytes_decode_exactly(tmp_path):
    line = bytes([2, 2, 0, 8,
                  128 + 8, 200,                              # R: one run
                  8, 10, 20, 30, 40, 50, 60, 70, 80,         # G: one literal
                  128 + 4, 5, 4, 1, 2, 3, 4,                 # B: run then literal
                  128 + 8, 130])                             # E: one run
    p = radiance(tmp_path, line + line, 8, 2)
    rgbe = np.zeros((2, 8, 4), np.uint8)
    rgbe[..., 0] = 200
    rgbe[..., 1] = [10, 20, 30, 40, 50, 60, 70, 80]
    rgbe[..., 2] = [5, 5, 5, 5, 1, 2, 3, 4]
    rgbe[..., 3] = 130
    assert np.array_equal(load_hdr(p).pixels, expected(rgbe))


def test_old_style_rle(tmp_path):
    w = 300
    p0, p1 = (200, 100, 50, 129), (128, 128, 128, 140)
    # line 0: p0, 43 repeats, then 1 << 8 more (consecutive markers shift by 8): 300 pixels
    # line 1: p1 and p0 alternating with a short repeat, then flat to the end
    line0 = bytes(p0) + bytes([1, 1, 1, 43]) + bytes([1, 1, 1, 1])
    line1 = bytes(p1) + bytes([1, 1, 1, 2]) + bytes(p0) * (w - 3)
    p = radiance(tmp_path, line0 + line1, w, 2)
    want = np.zeros((2, w, 4), np.uint8)
    want[0] = p0
    want[1, :3] = p1
    want[1, 3:] = p0
    assert np.array_equal(load_hdr(p).pixels, expected(want))


def test_mixed_new_and_flat_scanlines(tmp_path):
    rle = bytes([2, 2, 0, 8, 136, 200, 136, 100, 136, 50, 136, 129])
    flat = bytes([250, 1, 2, 130]) * 8
    p = radiance(tmp_path, rle + flat + rle, 8, 3)
    want = np.zeros((3, 8, 4), np.uint8)
    want[[0, 2]] = (200, 100, 50, 129)
    want[1] = (250, 1, 2, 130)
    assert np.array_equal(load_hdr(p).pixels, expected(want))


def test_orientations(tmp_path):
    rgbe = np.arange(2 * 3 * 4, dtype=np.uint8).reshape(2, 3, 4) + 128
    want = expected(rgbe)
    body = rgbe.tobytes()
    assert np.array_equal(load_hdr(radiance(tmp_path, body, 3, 2, "a.hdr")).pixels, want)
    up = load_hdr(radiance(tmp_path, body, 3, 2, "b.hdr", res="+Y 2 +X 3")).pixels
    assert np.array_equal(up, want[::-1])
    mirrored = load_hdr(radiance(tmp_path, body, 3, 2, "c.hdr", res="-Y 2 -X 3")).pixels
    assert np.array_equal(mirrored, want[:, ::-1])
    asset_error(radiance(tmp_path, body, 3, 2, "d.hdr", res="+X 3 -Y 2"), "unsupported orientation")


def test_rle_file_bottom_up(tmp_path):
    img = smooth(6, 20)
    write_hdr(tmp_path / "a.hdr", img)
    data = (tmp_path / "a.hdr").read_bytes().replace(b"-Y 6 +X 20", b"+Y 6 +X 20")
    (tmp_path / "b.hdr").write_bytes(data)
    assert np.array_equal(load_hdr(tmp_path / "b.hdr").pixels, load_hdr(tmp_path / "a.hdr").pixels[::-1])


def test_xyze(tmp_path):
    rgbe = np.array([[[200, 210, 180, 128], [100, 40, 10, 130], [10, 100, 250, 127]]], np.uint8)
    header = b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\nEXPOSURE=2.0\n\n"
    p = radiance(tmp_path, rgbe.tobytes(), 3, 1, header=header)
    xyz = expected(rgbe).astype(np.float64)
    want = np.maximum(xyz @ XYZ_TO_REC709.T.astype(np.float64), 0)
    got = load_hdr(p).pixels
    assert got.dtype == np.float32 and got.min() >= 0
    assert np.allclose(got, want, rtol=1e-5, atol=1e-7)
    d65_white = np.array([0.95047, 1.0, 1.08883])
    assert np.allclose(XYZ_TO_REC709 @ d65_white, 1.0, atol=1e-4)


def test_header_variants(tmp_path):
    """``#?RGBE``, other ``#?`` lines, no FORMAT line, comments, EXPOSURE and CRLF are all read."""
    rgbe = np.array([[[128, 64, 32, 129]]], np.uint8)
    want = expected(rgbe)
    for i, header in enumerate([b"#?RGBE\n\n", b"#?RADIANCE\n# comment\nEXPOSURE=0.5\nGAMMA=1\n\n",
                                b"#?anything\r\nFORMAT=32-bit_rle_rgbe\r\n\r\n"]):
        p = radiance(tmp_path, rgbe.tobytes(), 1, 1, f"h{i}.hdr", header=header)
        assert np.array_equal(load_hdr(p).pixels, want), header
        assert read_hdr_header(p) == (1, 1)


def test_decode_speed_2048x1024(tmp_path):
    img = smooth(1024, 2048)
    write_hdr(tmp_path / "big.hdr", img)
    best = 1e9
    for _ in range(2):
        t = time.perf_counter()
        out = load_hdr(tmp_path / "big.hdr")
        best = min(best, time.perf_counter() - t)
    assert_rgbe_close(out.pixels, img)
    assert best < 0.5, f"2048x1024 RLE decode took {best:.3f} s"


# -- OpenEXR ---------------------------------------------------------------------------------
def write_exr(path: Path, channels: dict[str, np.ndarray]) -> Path:
    import OpenEXR

    # OpenEXR writes a strided plane's buffer as if it were contiguous: copy first
    planes = {name: np.ascontiguousarray(a) for name, a in channels.items()}
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 planes).write(str(path))
    return path


@pytest.mark.parametrize("dtype", [np.float32, np.float16])
def test_exr_round_trip(tmp_path, dtype):
    img = np.minimum(smooth(12, 17), 6e4).astype(dtype)          # half's largest is 65504
    p = write_exr(tmp_path / "a.exr", {"R": img[..., 0], "G": img[..., 1], "B": img[..., 2],
                                       "A": np.ones((12, 17), dtype)})
    got = load_hdr(p)
    assert (got.width, got.height, got.source) == (17, 12, str(p))
    assert got.pixels.dtype == np.float32 and got.pixels.shape == (12, 17, 3)
    assert np.array_equal(got.pixels, img.astype(np.float32))
    assert read_hdr_header(p) == (17, 12)


def test_exr_grey_and_uint(tmp_path):
    y = smooth(4, 5)[..., 0]
    got = load_hdr(write_exr(tmp_path / "y.exr", {"Y": y})).pixels
    assert np.array_equal(got, np.repeat(y[..., None], 3, axis=2))
    u = np.arange(20, dtype=np.uint32).reshape(4, 5)
    got = load_hdr(write_exr(tmp_path / "u.exr", {"R": u, "G": u, "B": u})).pixels
    assert np.array_equal(got[..., 1], u.astype(np.float32))


def test_exr_missing_channels(tmp_path):
    p = write_exr(tmp_path / "z.exr", {"Z": np.ones((3, 3), np.float32), "A": np.ones((3, 3), np.float32)})
    asset_error(p, "no R, G, B", "A, Z")


@pytest.mark.parametrize("value,word", [(np.nan, "NaN"), (-0.5, "negative"), (np.inf, "infinite")])
def test_exr_bad_values(tmp_path, value, word):
    r = np.ones((4, 6), np.float32)
    r[1, 2] = value
    r[3, 0] = value
    p = write_exr(tmp_path / "bad.exr", {"R": np.ones((4, 6), np.float32), "G": r, "B": np.ones((4, 6), np.float32)})
    asset_error(p, word, "2 pixels", "x=2, y=1")


def test_exr_unreadable(tmp_path):
    good = write_exr(tmp_path / "good.exr", {c: np.ones((40, 30), np.float32) for c in "RGB"}).read_bytes()
    (tmp_path / "trunc.exr").write_bytes(good[: len(good) - 40])
    asset_error(tmp_path / "trunc.exr", "EXR")
    (tmp_path / "junk.exr").write_bytes(good[:4] + b"\x00" * 64)
    asset_error(tmp_path / "junk.exr", "EXR")
    asset_error(tmp_path / "junk.exr", "EXR", loader=read_hdr_header)


# -- real files ------------------------------------------------------------------------------
def test_polyhaven_files():
    files = sorted((shared_assets() / "hdr-polyhaven").glob("*.hdr"))
    assert files
    for f in files:
        img = load_hdr(f)
        px = img.pixels
        assert (img.width, img.height) == (1024, 512) == read_hdr_header(f)
        assert px.shape == (512, 1024, 3) and px.dtype == np.float32
        assert np.isfinite(px).all() and px.min() >= 0
        assert 1.0 < px.max() < 1e5                       # HDR: brighter than white somewhere
        assert 0.01 < float(px.mean()) < 100
        assert np.count_nonzero(px.max(axis=2) > 0) > 0.99 * 512 * 1024


# -- bad files -------------------------------------------------------------------------------
def test_missing_directory_fifo_empty(tmp_path):
    for loader in (load_hdr, read_hdr_header):
        asset_error(tmp_path / "nope.hdr", "not found", loader=loader)
        (tmp_path / "dir.hdr").mkdir(exist_ok=True)
        asset_error(tmp_path / "dir.hdr", "directory", loader=loader)
        (tmp_path / "empty.hdr").write_bytes(b"")
        asset_error(tmp_path / "empty.hdr", "empty", loader=loader)
        (tmp_path / "png.hdr").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 40)
        asset_error(tmp_path / "png.hdr", "not an HDR image", loader=loader)
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "pipe.hdr")
        asset_error(tmp_path / "pipe.hdr", "FIFO")


@pytest.mark.parametrize("data,words", [
    (b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n", ("truncated", "header")),
    (b"#?RADIANCE\n\n-Y 4 +X", ("truncated", "resolution")),
    (b"#?RADIANCE\n\n-Y four +X 4\n", ("resolution line",)),
    (b"#?RADIANCE\n\n-Y 4\n", ("resolution line",)),
    (b"#?RADIANCE\nFORMAT=24-bit_rgb\n\n-Y 1 +X 1\n\x80\x80\x80\x80", ("unsupported", "24-bit_rgb")),
    (b"#?RADIANCE\n\n-Z 1 +X 1\n\x80\x80\x80\x80", ("unsupported orientation",)),
    (b"#?RADIANCE\n\n-Y 0 +X 4\n", ("no pixels", "4x0")),
    (b"#?RADIANCE\n\n-Y 4 +X -3\n", ("no pixels",)),
    (b"#?RADIANCE\n\n-Y 50000 +X 100000\n" + b"\x02\x02\x01\x00" * 4, ("too large", "100000x50000")),
])
def test_bad_headers(tmp_path, data, words):
    p = tmp_path / "bad.hdr"
    p.write_bytes(data)
    asset_error(p, *words)
    if "too large" not in words:
        asset_error(p, *words, loader=read_hdr_header)


def test_huge_header_fails_fast_without_allocating(tmp_path):
    p = tmp_path / "huge.hdr"
    p.write_bytes(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 50000 +X 100000\n" + b"\x02\x02\x86\xa0" * 100)
    assert read_hdr_header(p) == (100000, 50000)
    tracemalloc.start()
    t = time.perf_counter()
    try:
        msg = asset_error(p, "too large", "100000x50000", "16384")
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert time.perf_counter() - t < 0.5
    assert peak < 1 << 20, f"{peak} bytes allocated for {msg}"
    asset_error(p, "too large", "limit is 100", loader=lambda q: load_hdr(q, max_size=100))


def test_big_header_under_limit_truncated_fails_fast(tmp_path):
    """A 16384x16384 header (within the limit) over a few bytes: truncated, nothing allocated."""
    p = radiance(tmp_path, bytes([2, 2, 0x40, 0]) + bytes([200, 7]), 16384, 16384)
    tracemalloc.start()
    try:
        asset_error(p, "truncated pixel data", "scanline 0 of 16384")
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert peak < 1 << 20


def test_truncated_pixel_data_names_the_scanline(tmp_path):
    img = smooth(10, 40)
    write_hdr(tmp_path / "a.hdr", img)
    write_hdr(tmp_path / "b.hdr", img, rle=False)
    rle, flat = (tmp_path / "a.hdr").read_bytes(), (tmp_path / "b.hdr").read_bytes()
    (tmp_path / "rle.hdr").write_bytes(rle[: len(rle) - 30])
    asset_error(tmp_path / "rle.hdr", "truncated pixel data", "scanline 9 of 10")
    head = len(flat) - 10 * 40 * 4
    (tmp_path / "flat.hdr").write_bytes(flat[: head + 4 * 40 * 6 + 8])
    asset_error(tmp_path / "flat.hdr", "truncated pixel data", "scanline 6 of 10")
    (tmp_path / "none.hdr").write_bytes(flat[:head])
    asset_error(tmp_path / "none.hdr", "truncated pixel data", "scanline 0 of 10")


@pytest.mark.parametrize("body,words", [
    (bytes([2, 2, 0, 8, 128 + 9, 1]), ("corrupt RLE", "scanline 0", "past the end")),
    (bytes([2, 2, 0, 8, 136, 1, 136, 1, 6, 1, 2, 3, 4, 5, 6, 128 + 3, 9]), ("corrupt RLE", "past the end")),
    (bytes([2, 2, 0, 8, 0, 1]), ("corrupt RLE", "length 0")),
    (bytes([2, 2, 0, 9, 136, 1]), ("corrupt RLE", "width 9")),
    (bytes([1, 1, 1, 5]) + bytes([200, 0, 0, 128]) * 8, ("corrupt RLE", "nothing to repeat")),
    (bytes([200, 0, 0, 128, 1, 1, 1, 9]), ("corrupt RLE", "past the end")),
])
def test_corrupt_rle(tmp_path, body, words):
    asset_error(radiance(tmp_path, body + bytes(64), 8, 1), *words)


def test_second_scanline_corrupt(tmp_path):
    line = bytes([2, 2, 0, 8, 136, 200, 136, 100, 136, 50, 136, 129])
    bad = bytes([2, 2, 0, 8, 136, 200, 136, 100, 140, 50, 136, 129])
    asset_error(radiance(tmp_path, line + bad + line, 8, 3), "scanline 1", "past the end")


def test_random_damage_is_always_an_asset_error(tmp_path):
    img = smooth(6, 24)
    write_hdr(tmp_path / "a.hdr", img)
    good = (tmp_path / "a.hdr").read_bytes()
    rng = np.random.default_rng(7)
    p = tmp_path / "fuzz.hdr"
    for _ in range(150):
        data = bytearray(good)
        for i in rng.integers(0, len(data), size=int(rng.integers(1, 6))):
            data[i] = int(rng.integers(0, 256))
        p.write_bytes(bytes(data[: int(rng.integers(len(data) // 2, len(data) + 1))]))
        try:
            out = load_hdr(p)
        except AssetError as e:
            assert p.name in str(e)
        else:
            assert np.isfinite(out.pixels).all() and out.pixels.min() >= 0


def test_is_hdr_path():
    assert HDR_EXTENSIONS == (".hdr", ".exr")
    assert is_hdr_path("a.hdr") and is_hdr_path(Path("x/B.EXR")) and is_hdr_path("c.Pic")
    assert not is_hdr_path("a.png") and not is_hdr_path("hdr") and not is_hdr_path("a.hdr.png")
