"""Texture decoding: every Pillow mode ends up as RGBA uint8 with row 0 at the top.

Images are generated here with Pillow from known pixel arrays; the decoded pixels are compared
with those arrays (exactly for lossless formats, within a tolerance for JPEG).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import require
from PIL import Image

from ggl_cli.assets.images import SUPPORTED_IMAGE_EXTENSIONS, ImageData, load_image
from ggl_cli.assets.registry import load_image_file
from ggl_cli.errors import AssetError

HOSTILE = Path(__file__).parent / "hostile"
ASSETS = Path(__file__).resolve().parents[2] / "shared" / "assets"

# top half red, bottom half blue, a green pixel at the top-left corner: shows flips at once
H, W = 8, 6
RGB = np.zeros((H, W, 3), np.uint8)
RGB[: H // 2] = (255, 0, 0)
RGB[H // 2:] = (0, 0, 255)
RGB[0, 0] = (0, 255, 0)
ALPHA = np.tile(np.linspace(0, 255, W).astype(np.uint8), (H, 1))


def rgba(rgb: np.ndarray, a: np.ndarray | int = 255) -> np.ndarray:
    out = np.empty(rgb.shape[:2] + (4,), np.uint8)
    out[..., :3] = rgb
    out[..., 3] = a
    return out


def check(img: ImageData, expected: np.ndarray, has_alpha: bool, tol: int = 0):
    assert isinstance(img, ImageData)
    assert img.pixels.dtype == np.uint8 and img.pixels.shape == (H, W, 4)
    assert (img.width, img.height) == (W, H)
    assert img.has_alpha is has_alpha
    diff = np.abs(img.pixels.astype(int) - expected.astype(int))
    assert diff.max() <= tol, diff.max()


@pytest.mark.parametrize("fmt,ext", [("PNG", ".png"), ("BMP", ".bmp"), ("TGA", ".tga")])
def test_rgb_lossless(tmp_path, fmt, ext):
    p = tmp_path / f"rgb{ext}"
    Image.fromarray(RGB, "RGB").save(p, format=fmt)
    check(load_image(p), rgba(RGB), has_alpha=False)


@pytest.mark.parametrize("fmt,ext", [("PNG", ".png"), ("TGA", ".tga")])
def test_rgba_lossless(tmp_path, fmt, ext):
    p = tmp_path / f"rgba{ext}"
    Image.fromarray(rgba(RGB, ALPHA), "RGBA").save(p, format=fmt)
    check(load_image(p), rgba(RGB, ALPHA), has_alpha=True)


def test_tga_rle_and_bottom_left_origin(tmp_path):
    p = tmp_path / "rle.tga"
    Image.fromarray(RGB, "RGB").save(p, format="TGA", compression="tga_rle", orientation=1)
    check(load_image(p), rgba(RGB), has_alpha=False)


def test_grayscale_and_grayscale_alpha(tmp_path):
    g = RGB[..., 0] // 2 + RGB[..., 2] // 3
    Image.fromarray(g, "L").save(tmp_path / "l.png")
    check(load_image(tmp_path / "l.png"), rgba(np.repeat(g[..., None], 3, 2)), False)
    Image.fromarray(np.dstack([g, ALPHA]), "LA").save(tmp_path / "la.png")
    check(load_image(tmp_path / "la.png"), rgba(np.repeat(g[..., None], 3, 2), ALPHA), True)


def test_16_bit_grayscale_is_scaled_to_8_bit(tmp_path):
    g16 = (np.arange(H * W, dtype=np.uint16).reshape(H, W) * 1200).astype(np.uint16)
    Image.fromarray(g16).save(tmp_path / "g16.png")
    g8 = np.round(g16 / 257.0).astype(np.uint8)
    check(load_image(tmp_path / "g16.png"), rgba(np.repeat(g8[..., None], 3, 2)), False)


def test_palette_png_with_and_without_transparency(tmp_path):
    pal = Image.fromarray(RGB, "RGB").quantize(colors=4, method=Image.Quantize.MEDIANCUT)
    pal.save(tmp_path / "p.png")
    check(load_image(tmp_path / "p.png"), rgba(RGB), has_alpha=False)
    idx = np.asarray(pal)
    transparent_index = int(idx[-1, -1])            # the bottom colour (blue)
    pal.save(tmp_path / "pt.png", transparency=transparent_index)
    expected = rgba(RGB, np.where(idx == transparent_index, 0, 255).astype(np.uint8))
    check(load_image(tmp_path / "pt.png"), expected, has_alpha=True)


def test_8_bit_palette_bmp(tmp_path):
    pal = Image.fromarray(RGB, "RGB").quantize(colors=4, method=Image.Quantize.MEDIANCUT)
    pal.save(tmp_path / "p.bmp")
    assert Image.open(tmp_path / "p.bmp").mode == "P"
    check(load_image(tmp_path / "p.bmp"), rgba(RGB), has_alpha=False)


def test_one_bit_png(tmp_path):
    bits = np.zeros((H, W), bool)
    bits[: H // 2] = True
    Image.fromarray(bits).save(tmp_path / "b.png")
    expected = np.where(bits[..., None], 255, 0).astype(np.uint8).repeat(3, 2)
    check(load_image(tmp_path / "b.png"), rgba(expected), has_alpha=False)


# JPEG: blocks of flat colour survive compression closely
BIG = np.zeros((64, 48, 3), np.uint8)
BIG[:32] = (200, 40, 40)
BIG[32:] = (40, 40, 200)


@pytest.mark.parametrize("progressive", [False, True])
def test_jpeg_baseline_and_progressive(tmp_path, progressive):
    p = tmp_path / "c.jpg"
    Image.fromarray(BIG).save(p, quality=95, progressive=progressive)
    assert bool(Image.open(p).info.get("progressive")) is progressive
    img = load_image(p)
    assert img.pixels.shape == (64, 48, 4) and not img.has_alpha
    inner = np.r_[4:28, 36:60]
    ref = rgba(BIG)[inner]
    assert np.abs(img.pixels[inner].astype(int) - ref.astype(int)).max() <= 6


def test_grayscale_and_cmyk_jpeg(tmp_path):
    Image.fromarray(BIG).convert("L").save(tmp_path / "g.jpg", quality=95)
    g = load_image(tmp_path / "g.jpg")
    assert (g.pixels[..., 0] == g.pixels[..., 1]).all() and (g.pixels[..., 3] == 255).all()
    Image.fromarray(BIG).convert("CMYK").save(tmp_path / "k.jpg", quality=95)
    k = load_image(tmp_path / "k.jpg")
    assert np.abs(k.pixels[10, 10, :3].astype(int) - [200, 40, 40]).max() <= 12


# ----------------------------------------------------------------------------- errors

def expect_error(path: Path, fragment: str, **kw) -> str:
    with pytest.raises(AssetError) as ei:
        load_image(path, **kw)
    text = ei.value.format()
    assert text.startswith(f"{path}: "), text
    assert fragment.lower() in text.lower(), text
    return text


def test_missing_and_directory(tmp_path):
    expect_error(tmp_path / "nope.png", "not found")
    (tmp_path / "d.png").mkdir()
    expect_error(tmp_path / "d.png", "directory")


def test_truncated_png_and_jpeg(tmp_path):
    big = np.random.default_rng(1).integers(0, 255, (64, 64, 3), dtype=np.uint8)
    Image.fromarray(big).save(tmp_path / "full.png")
    data = (tmp_path / "full.png").read_bytes()
    (tmp_path / "half.png").write_bytes(data[: len(data) // 2])
    expect_error(tmp_path / "half.png", "truncated")
    Image.fromarray(big).save(tmp_path / "full.jpg", quality=90)
    data = (tmp_path / "full.jpg").read_bytes()
    (tmp_path / "half.jpg").write_bytes(data[: len(data) // 2])
    expect_error(tmp_path / "half.jpg", "truncated")


def test_unknown_format_lists_supported_extensions(tmp_path):
    Image.fromarray(RGB).save(tmp_path / "x.gif")
    text = expect_error(tmp_path / "x.gif", "unknown image format")
    for ext in SUPPORTED_IMAGE_EXTENSIONS:
        assert ext in text


def test_too_large(tmp_path):
    Image.fromarray(np.zeros((4, 100, 3), np.uint8)).save(tmp_path / "wide.png")
    expect_error(tmp_path / "wide.png", "100x4", max_size=64)
    assert load_image(tmp_path / "wide.png", max_size=100).width == 100


def test_registry_rejects_unknown_extensions(tmp_path):
    Image.fromarray(RGB).save(tmp_path / "x.webp")
    with pytest.raises(AssetError, match=r"unsupported image format.*\.png"):
        load_image_file(tmp_path / "x.webp")
    Image.fromarray(RGB).save(tmp_path / "ok.png")
    assert load_image_file(tmp_path / "ok.png").height == H


HOSTILE_IMAGES = {
    "empty.png": "empty",
    "garbage.png": "unknown image format",
    "truncated.png": "truncated",
    "bad-crc.png": "corrupt",
    "bomb.png": "too large",
    "wide.png": "20000x1",
    "text.jpg": "unknown image format",
    "truncated.jpg": "corrupt",
}


def test_hostile_images_complete():
    found = {p.name for p in HOSTILE.iterdir() if p.suffix in (".png", ".jpg")}
    assert found == set(HOSTILE_IMAGES)


@pytest.mark.parametrize("name", sorted(HOSTILE_IMAGES))
def test_hostile_image(name):
    # anything but an AssetError escapes pytest.raises and fails the test
    expect_error(HOSTILE / name, HOSTILE_IMAGES[name])


# ----------------------------------------------------------------------------- real files

def _need_assets():
    require(ASSETS.is_dir(), f"shared assets folder missing: {ASSETS}")


@pytest.mark.parametrize("rel,mode", [
    ("tex-kenney-prototype/prototype/dark/texture_01.png", "P"),
    ("tex-kenney-prototype/prototype/orange/texture_08.png", "P"),
    ("tex-bmp-irrlicht-sydney/sydney.bmp", "P"),
    ("assimp-spider/engineflare1.jpg", "RGB"),
    ("mglw-crate/crate.png", "RGBA"),
])
def test_real_textures_match_pillows_own_rgba(rel, mode):
    _need_assets()
    path = ASSETS / rel
    with Image.open(path) as im:
        assert im.mode == mode
        if rel.endswith("engineflare1.jpg"):
            assert im.info.get("progressive")
        ref = np.asarray(im.convert("RGBA"))
    img = load_image(path)
    assert img.pixels.shape == ref.shape and (img.width, img.height) == ref.shape[1::-1]
    np.testing.assert_array_equal(img.pixels, ref)
    assert img.source == str(path)


# ----------------------------------------------------------------------------- EXIF orientation

# An upright photo, as a viewer shows it: 4 x 3 blocks of 16 px (64 wide, 48 tall), each
# block its own colour, so every flip and turn (and a width/height swap) is visible.
BLOCK = 16
UPRIGHT_BLOCKS = np.array([[(250, 20, 20), (20, 250, 20), (20, 20, 250), (250, 250, 20)],
                           [(250, 20, 250), (20, 250, 250), (130, 130, 130), (250, 140, 20)],
                           [(120, 20, 60), (20, 120, 60), (60, 20, 120), (250, 250, 250)]],
                          np.uint8)
UPRIGHT = np.repeat(np.repeat(UPRIGHT_BLOCKS, BLOCK, axis=0), BLOCK, axis=1)    # (48, 64, 3)

# what a camera stores for each orientation: the upright picture transformed by the inverse
# of the transposition the tag asks for (2, 3, 4, 5 and 7 are their own inverses)
STORED = {
    1: lambda a: a,
    2: lambda a: a[:, ::-1],
    3: lambda a: a[::-1, ::-1],
    4: lambda a: a[::-1],
    5: lambda a: a.transpose(1, 0, 2),
    6: lambda a: np.rot90(a, k=1),      # tag 6 means "turn right to view": stored turned left
    7: lambda a: a[::-1, ::-1].transpose(1, 0, 2),
    8: lambda a: np.rot90(a, k=-1),
}


def _jpeg_with_orientation(path: Path, pixels: np.ndarray, orientation: int) -> None:
    img = Image.fromarray(np.ascontiguousarray(pixels))
    exif = Image.Exif()
    exif[0x0112] = orientation
    img.save(path, quality=95, exif=exif)


def _block_colours(pixels: np.ndarray) -> np.ndarray:
    """The mean colour of each 16 px block's inner 8 x 8 pixels (JPEG edges blur)."""
    h, w = pixels.shape[0] // BLOCK, pixels.shape[1] // BLOCK
    inner = pixels[:, :, :3].reshape(h, BLOCK, w, BLOCK, 3)[:, 4:12, :, 4:12]
    return inner.mean(axis=(1, 3))


@pytest.mark.parametrize("orientation", range(1, 9))
def test_jpeg_exif_orientation_is_applied(tmp_path, orientation):
    from PIL import ImageOps
    p = tmp_path / f"o{orientation}.jpg"
    _jpeg_with_orientation(p, STORED[orientation](UPRIGHT), orientation)
    with Image.open(p) as im:
        assert im.getexif()[0x0112] == orientation
        stored_size = im.size
        reference = np.array(ImageOps.exif_transpose(im).convert("RGBA"))
    img = load_image(p)
    assert (img.width, img.height) == (64, 48) and img.pixels.shape == (48, 64, 4)
    assert stored_size == ((48, 64) if orientation >= 5 else (64, 48))
    assert img.pixels.flags.c_contiguous
    # upright: every block where the viewer shows it
    assert np.abs(_block_colours(img.pixels) - UPRIGHT_BLOCKS).max() <= 8
    # and exactly what Pillow's own exif_transpose gives
    np.testing.assert_array_equal(img.pixels, reference)


def test_exif_orientation_in_png_too(tmp_path):
    p = tmp_path / "o6.png"
    img = Image.fromarray(np.ascontiguousarray(STORED[6](UPRIGHT)))
    exif = Image.Exif()
    exif[0x0112] = 6
    img.save(p, exif=exif)
    np.testing.assert_array_equal(load_image(p).pixels[..., :3], UPRIGHT)


@pytest.mark.parametrize("value", [0, 9, 255])
def test_out_of_range_orientation_means_as_stored(tmp_path, value):
    p = tmp_path / "odd.jpg"
    _jpeg_with_orientation(p, UPRIGHT, value)
    img = load_image(p)
    assert (img.width, img.height) == (64, 48)
    assert np.abs(_block_colours(img.pixels) - UPRIGHT_BLOCKS).max() <= 8


def test_damaged_exif_block_is_ignored(tmp_path):
    p = tmp_path / "bad-exif.jpg"
    Image.fromarray(UPRIGHT).save(p, quality=95, exif=b"Exif\x00\x00MM\x00\x2a\xff\xff\xff\xff")
    img = load_image(p)
    assert (img.width, img.height) == (64, 48)


def test_size_limits_hold_for_rotated_images(tmp_path):
    # stored 100 x 4 with "turn right": upright it is 4 x 100; either way a side is over 64
    p = tmp_path / "tall.jpg"
    _jpeg_with_orientation(p, np.zeros((4, 100, 3), np.uint8), 6)
    expect_error(p, "100x4", max_size=64)
    img = load_image(p, max_size=100)
    assert (img.width, img.height) == (4, 100)


def test_rotated_decompression_bomb_is_still_refused(tmp_path, monkeypatch):
    # Pillow's pixel-count guard, lowered so a small file trips it, still speaks for
    # a file carrying an orientation tag
    p = tmp_path / "bomb.jpg"
    _jpeg_with_orientation(p, np.zeros((64, 64, 3), np.uint8), 8)
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 1000)
    expect_error(p, "too large")
