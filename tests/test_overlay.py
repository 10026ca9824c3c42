"""Overlay (CONTRACT.md "Composition"): sprites and text in output pixels from the top-left,
drawn over the finished frame. Pixels are checked against the blend written out here
(``round(a * src + (1 - a) * dst)``, ``a`` = alpha / 255 * opacity, in the 8-bit space of the
PNG): opaque sprite pixels at scale 1 are byte-equal to the file, half-transparent ones follow
the formula, the rest is unchanged, and edges clip; text stays inside the box its font's
metrics give and gets its linear colour encoded like the output; placeholders change per
frame. Hostile layers exit 2 at their line with nothing written."""

from __future__ import annotations

import math
import subprocess
import sys
from io import BytesIO
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image, ImageFont

from ggl_cli.composition import overlay as ov
from ggl_cli.io.scene_files import declared_files
from ggl_cli.schema.validate import parse_scene_file

W, H = 64, 48
BG = (0.2, 0.3, 0.4)                     # linear; in a linear output: round(c * 255)
BG8 = np.array([round(c * 255) for c in BG], np.uint8)


def srgb8(c: float) -> int:
    """A linear channel as an sRGB 8-bit value (the contract's curve)."""
    c = min(1.0, max(0.0, c))
    s = c * 12.92 if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055
    return math.floor(s * 255 + 0.5)


def blend(dst: np.ndarray, src: np.ndarray, alpha: np.ndarray, opacity: float = 1.0) -> np.ndarray:
    a = alpha.astype(np.float64)[..., None] / 255.0 * opacity
    return np.floor(a * src.astype(np.float64) + (1 - a) * dst.astype(np.float64) + 0.5).astype(np.uint8)


def sprite_pixels() -> np.ndarray:
    """12 x 8 RGBA: random colours; left half opaque, right half alpha 128, one transparent corner."""
    rng = np.random.default_rng(5)
    px = rng.integers(0, 256, size=(8, 12, 4), dtype=np.uint8)
    px[:, :6, 3] = 255
    px[:, 6:, 3] = 128
    px[0, 0, 3] = 0
    return px


@pytest.fixture
def folder(tmp_path):
    Image.fromarray(sprite_pixels(), "RGBA").save(tmp_path / "sprite.png")
    return tmp_path


def scene(layers: list, color_space: str = "linear", **extra) -> dict:
    return {"ggl": 1, "output": {"width": W, "height": H, "samples": 1, "color_space": color_space,
                                 "background": list(BG)},
            "camera": {"position": [0, 0, 5]}, "overlay": layers, **extra}


def render(renderer, folder: Path, data: dict, name: str = "scene.yaml", **kw) -> np.ndarray:
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return renderer.render(path, **kw).pixels


def background() -> np.ndarray:
    return np.broadcast_to(BG8, (H, W, 3)).copy()


def expected_sprite(x: int, y: int, opacity: float = 1.0, base: np.ndarray | None = None) -> np.ndarray:
    """The frame with the sprite's top-left pixel at (x, y), clipped, computed here."""
    out = background() if base is None else base.copy()
    px = sprite_pixels()
    for j in range(px.shape[0]):
        for i in range(px.shape[1]):
            if 0 <= x + i < W and 0 <= y + j < H:
                out[y + j, x + i] = blend(out[y + j, x + i][None, None], px[j, i, :3][None, None],
                                          px[j, i, 3][None, None], opacity)[0, 0]
    return out


# -- sprites -----------------------------------------------------------------------------------

def test_a_sprite_lands_on_exactly_its_pixels(renderer, folder):
    got = render(renderer, folder, scene([{"image": "sprite.png", "position": [10, 7]}]))
    px = sprite_pixels()
    opaque = got[7:15, 10:16]
    assert np.array_equal(opaque[1:], px[1:, :6, :3])               # byte-equal where opaque
    assert np.array_equal(opaque[0, 1:], px[0, 1:6, :3])
    assert np.array_equal(got[7, 10], BG8)                           # the transparent corner
    assert np.array_equal(got[7:15, 16:22], blend(np.broadcast_to(BG8, (8, 6, 3)), px[:, 6:, :3], px[:, 6:, 3]))
    outside = np.ones((H, W), bool)
    outside[7:15, 10:22] = False
    assert np.all(got[outside] == BG8)                               # unchanged elsewhere
    assert np.array_equal(got, expected_sprite(10, 7))


@pytest.mark.parametrize("x, y", [(-5, -3), (W - 6, H - 4), (-12, 0), (W, 5), (3, -8)])
def test_a_sprite_is_clipped_at_the_edges(renderer, folder, x, y):
    got = render(renderer, folder, scene([{"image": "sprite.png", "position": [x, y]}]))
    assert np.array_equal(got, expected_sprite(x, y))


def test_opacity_scales_the_alpha(renderer, folder):
    got = render(renderer, folder, scene([{"image": "sprite.png", "position": [4, 4], "opacity": 0.5}]))
    assert np.array_equal(got, expected_sprite(4, 4, opacity=0.5))


def test_layers_draw_in_file_order(renderer, folder):
    got = render(renderer, folder, scene([{"image": "sprite.png", "position": [4, 4]},
                                          {"image": "sprite.png", "position": [9, 6], "opacity": 0.7}]))
    assert np.array_equal(got, expected_sprite(9, 6, 0.7, base=expected_sprite(4, 4)))


def test_a_sprite_in_srgb_output_is_still_copied_as_stored(renderer, folder):
    got = render(renderer, folder, scene([{"image": "sprite.png", "position": [2, 3]}], color_space="srgb"))
    assert np.array_equal(got[4:11, 2:8], sprite_pixels()[1:, :6, :3])


@pytest.mark.parametrize("scale, x, y", [(2.0, 5, 4), (0.5, 20, 20), (3.0, -7, 30)])
def test_a_scaled_sprite_is_pillows_lanczos_resize(renderer, folder, scale, x, y):
    """Scale != 1: the sprite resized with Pillow's Lanczos filter to round(w * scale) by
    round(h * scale), then blended like any sprite (only the visible part is resampled)."""
    px = sprite_pixels()
    sw, sh = round(12 * scale), round(8 * scale)
    big = np.asarray(Image.fromarray(px, "RGBA").resize((sw, sh), Image.Resampling.LANCZOS))
    got = render(renderer, folder, scene([{"image": "sprite.png", "position": [x, y], "scale": scale}]))
    want = background()
    x0, y0, x1, y1 = max(x, 0), max(y, 0), min(x + sw, W), min(y + sh, H)
    part = big[y0 - y:y1 - y, x0 - x:x1 - x]
    want[y0:y1, x0:x1] = blend(want[y0:y1, x0:x1], part[..., :3], part[..., 3])
    assert np.array_equal(got, want)               # resampling only the visible part changes nothing
    outside = np.ones((H, W), bool)
    outside[y0:y1, x0:x1] = False
    assert np.all(got[outside] == BG8)


def test_the_same_frame_gives_the_same_bytes(renderer, folder):
    data = scene([{"image": "sprite.png", "position": [3, 3], "scale": 1.7},
                  {"text": "t={time}", "position": [2, 20], "size": 12}])
    assert np.array_equal(render(renderer, folder, data), render(renderer, folder, data))


# -- text --------------------------------------------------------------------------------------

def default_font(size: int):
    return ImageFont.load_default(size=size)


def text_box(text: str, size: int) -> tuple[int, int]:
    """The box the contract's text keys give: advance width (rounded up) by ascent + descent."""
    font = default_font(size)
    ascent, descent = font.getmetrics()
    return math.ceil(font.getlength(text)), ascent + descent


@pytest.mark.parametrize("text, x, y, size", [("Hello 42", 6, 5, 18), ("jq|Wy", 2, 10, 24), ("AVA", 1, 30, 12)])
def test_text_stays_inside_its_box(renderer, folder, text, x, y, size):
    got = render(renderer, folder, scene([{"text": text, "position": [x, y], "size": size, "color": [1, 1, 1]}]))
    changed = np.any(got != BG8, axis=-1)
    w, h = text_box(text, size)
    ys, xs = np.nonzero(changed)
    assert len(ys) > 0.04 * w * h                                       # some ink
    assert xs.min() >= x and xs.max() < x + w, (xs.min(), xs.max(), x, w)
    assert ys.min() >= y and ys.max() < y + h, (ys.min(), ys.max(), y, h)
    assert ys.min() < y + h // 2 and ys.max() >= y + h // 3            # ink spans the box's height


def test_text_is_the_pillow_font_at_its_pixel_size(renderer, folder):
    """Same font, same size: the coverage Pillow's own drawing gives, blended in the colour."""
    text, size, color = "ggl 12", 18, (1.0, 0.5, 0.0)
    got = render(renderer, folder, scene([{"text": text, "position": [3, 9], "size": size, "color": list(color)}]))
    w, h = text_box(text, size)
    font = ImageFont.truetype(BytesIO(default_font(size).path.getvalue()), size,
                              layout_engine=ImageFont.Layout.BASIC)
    mask = Image.new("L", (w, h), 0)
    from PIL import ImageDraw
    ImageDraw.Draw(mask).text((0, 0), text, fill=255, font=font, anchor="la")
    cov = np.asarray(mask)
    want = background()
    src = np.array([round(c * 255) for c in color], np.uint8)
    want[9:9 + h, 3:3 + w] = blend(want[9:9 + h, 3:3 + w], np.broadcast_to(src, (h, w, 3)), cov)
    assert np.array_equal(got, want)


@pytest.mark.parametrize("space", ["srgb", "linear"])
def test_text_colour_is_encoded_like_the_output(renderer, folder, space):
    color = (0.5, 0.2, 0.9)
    got = render(renderer, folder, scene([{"text": "HHH", "position": [2, 2], "size": 40, "color": list(color)}],
                                         color_space=space, ))
    want = tuple(srgb8(c) if space == "srgb" else math.floor(c * 255 + 0.5) for c in color)
    other = tuple(math.floor(c * 255 + 0.5) if space == "srgb" else srgb8(c) for c in color)
    full = np.all(got == np.array(want, np.uint8), axis=-1)
    assert full.sum() > 100                          # the letters' fully covered stems
    assert not np.all(got == np.array(other, np.uint8), axis=-1).any()


def test_a_font_file(renderer, folder):
    """``font:`` a TTF path: the same text as the bundled font written to a file."""
    (folder / "aileron.ttf").write_bytes(default_font(10).path.getvalue())
    a = render(renderer, folder, scene([{"text": "Hi!", "position": [4, 4], "size": 22}]))
    b = render(renderer, folder, scene([{"text": "Hi!", "position": [4, 4], "size": 22, "font": "aileron.ttf"}]))
    assert np.array_equal(a, b) and not np.array_equal(a, background())


# -- placeholders ------------------------------------------------------------------------------

def test_fill_formats_frame_time_and_shot():
    values = {"frame": 7, "time": 1.0 / 3.0, "shot": "intro"}
    assert ov.fill("frame {frame}  t={time}", values) == "frame 7  t=0.33"
    assert ov.fill("{frame:04d} {time:.1f} {time:.3f}s {shot:>6}|{shot!r} {{x}}", values) == \
        "0007 0.3 0.333s  intro|'intro' {x}"
    assert ov.fill("{time}", {"frame": 0, "time": 12.5, "shot": ""}) == "12.50"
    assert ov.template_problem("frame {frame:04d} {time:.1f} {shot}") is None
    assert "unknown placeholder {fram}" in ov.template_problem("{fram}")
    assert "did you mean {frame}" in ov.template_problem("{fram}")
    assert ov.template_problem("{time:d}") is not None
    assert ov.template_problem("{}") is not None and ov.template_problem("{0}") is not None


ANIM = {"fps": 4, "frames": 3}


def test_placeholders_change_per_frame(renderer, folder):
    """Each frame of a sequence equals a still whose text is that frame's values written out."""
    data = scene([{"text": "{frame:03d}|{time}", "position": [2, 10], "size": 14}], animation=ANIM)
    frames = [render(renderer, folder, data, frame=k) for k in range(3)]
    assert not np.array_equal(frames[0], frames[1]) and not np.array_equal(frames[1], frames[2])
    for k, got in enumerate(frames):
        lit = render(renderer, folder, scene([{"text": f"{k:03d}|{k / 4:.2f}", "position": [2, 10], "size": 14}]),
                     name="literal.yaml")
        assert np.array_equal(got, lit), k


def test_overlay_values_override_the_defaults(renderer, folder):
    data = scene([{"text": "{frame:04d} {time:.1f} {shot}", "position": [2, 10], "size": 14}], animation=ANIM)
    got = render(renderer, folder, data, frame=1, overlay_values={"frame": 41, "time": 9.25, "shot": "intro"})
    lit = render(renderer, folder, scene([{"text": "0041 9.2 intro", "position": [2, 10], "size": 14}]),
                 name="literal.yaml")
    assert np.array_equal(got, lit)


def test_a_sequence_folder_gets_the_frame_numbers(folder):
    data = scene([{"text": "frame {frame}", "position": [2, 10], "size": 14}], animation=ANIM)
    (folder / "anim.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    proc = subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "render", "anim.yaml", "-o", "out/", "-q"],
                          cwd=folder, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    frames = [np.asarray(Image.open(folder / "out" / f"frame_{k:04d}.png").convert("RGB")) for k in range(3)]
    w, h = text_box("frame 0", 14)
    for a, b in ((0, 1), (1, 2)):
        diff = np.any(frames[a] != frames[b], axis=-1)
        ys, xs = np.nonzero(diff)
        assert len(ys) > 0                                           # the digit changed ...
        assert xs.min() >= 2 + text_box("frame ", 14)[0] - 1 and xs.max() < 2 + w
        assert ys.min() >= 10 and ys.max() < 10 + h                  # ... and nothing else


def test_unchanged_text_is_rasterised_once(renderer, folder):
    data = scene([{"text": "static title", "position": [2, 2], "size": 13},
                  {"text": "{frame}", "position": [2, 20], "size": 13}], animation={"fps": 4, "frames": 4})
    render(renderer, folder, data, frame=0)
    before = ov.TEXTS.misses
    for k in (1, 2, 3):
        render(renderer, folder, data, frame=k)
    assert ov.TEXTS.misses - before == 3                            # only "{frame}" changed


# -- the files a scene names -------------------------------------------------------------------

def test_declared_files_name_overlay_images_and_fonts(folder):
    (folder / "f.ttf").write_bytes(default_font(10).path.getvalue())
    path = folder / "s.yaml"
    path.write_text(yaml.safe_dump(scene([{"image": "sprite.png"}, {"text": "x", "font": "f.ttf"}])))
    files = [(f.kind, f.loc, f.path.name) for f in declared_files(parse_scene_file(path).scene, folder)]
    assert ("image", ("overlay", 0, "image"), "sprite.png") in files
    assert ("font", ("overlay", 1, "font"), "f.ttf") in files


# -- hostile -----------------------------------------------------------------------------------

BAD = {
    "missing_image": ("{image: nothere.png, position: [1, 2]}", "image file not found"),
    "corrupt_image": ("{image: corrupt.png}", "corrupt.png: corrupt or truncated PNG"),
    "not_an_image": ("{image: bad.png}", "bad.png: unknown image format"),
    "missing_font": ("{text: hi, font: nofont.ttf}", "font file not found"),
    "not_a_font": ("{text: hi, font: bad.ttf}", "bad.ttf: not a font file"),
    "font_is_a_folder": ("{text: hi, font: sub}", "font path is a directory"),
    "both": ("{image: sprite.png, text: hi}", "not both"),
    "neither": ("{position: [1, 2]}", "needs 'image' (a sprite file) or 'text'"),
    "not_a_mapping": ("sprite.png", "an overlay layer is a mapping"),
    "unknown_placeholder": ('{text: "frame {fram}"}', "unknown placeholder {fram} (did you mean {frame}?)"),
    "bad_format_spec": ('{text: "{time:04d}"}', "placeholder {time:04d}"),
    "unbalanced_brace": ('{text: "frame {"}', "literal braces"),
    "negative_size": ("{text: hi, size: -4}", "greater than or equal to 1"),
    "huge_size": ("{text: hi, size: 5000}", "less than or equal to 1024"),
    "zero_scale": ("{image: sprite.png, scale: 0}", "greater than 0"),
    "opacity_over_1": ("{image: sprite.png, opacity: 1.5}", "less than or equal to 1"),
    "float_position": ("{image: sprite.png, position: [1.5, 2]}", "position"),
    "text_key_on_image": ("{image: sprite.png, size: 3}", "unknown key 'size'"),
}


def bad_scene(folder: Path, layer: str) -> Path:
    (folder / "bad.png").write_text("hello, not an image")
    (folder / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 40)
    (folder / "bad.ttf").write_text("not a font")
    (folder / "sub").mkdir(exist_ok=True)
    path = folder / "bad.yaml"
    path.write_text("ggl: 1\noutput: {width: 32, height: 24, samples: 1}\ncamera: {position: [0, 2, 6]}\n"
                    "overlay:\n  - {image: sprite.png}\n  - " + layer + "\n")
    return path


CHECKED = ("corrupt_image", "not_a_font", "missing_image", "unknown_placeholder", "both")


@pytest.mark.parametrize("name, command", [(n, "render") for n in sorted(BAD)] + [(n, "check") for n in CHECKED])
def test_bad_layers_exit_2_at_their_line(folder, name, command):
    layer, needle = BAD[name]
    path = bad_scene(folder, layer)
    out = folder / "out.png"
    args = [sys.executable, "-m", "ggl_cli.cli.main", command, str(path)] + (["-o", str(out)] if command == "render"
                                                                            else [])
    proc = subprocess.run(args, capture_output=True, text=True, cwd=folder, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert f"{path}:6:" in proc.stderr, proc.stderr
    assert "overlay[1]" in proc.stderr and needle in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert not out.exists()
