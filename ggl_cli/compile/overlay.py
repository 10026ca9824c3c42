"""The scene's ``overlay`` as the frame's pure-data layers (:class:`~ggl_cli.renderlist.OverlayImage`,
:class:`~ggl_cli.renderlist.OverlayText`), drawn over the read-back frame by
``composition/overlay.py``.

Sprite images are decoded and fonts loaded here, so a corrupt PNG or a file that is not a
font is a scene error at the key that names it (``ggl check`` too, which compiles frame 0).
Text colours are linear RGB in the scene; they are encoded here the way the output pass
encodes the frame (clamped to 0..1, the sRGB curve for ``color_space: srgb``, rounded to 8
bits), so a text drawn in a colour matches a surface rendered in it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..errors import AssetError, Diagnostic, SceneError
from ..renderlist import OverlayImage, OverlayLayer, OverlayText, Vec3
from ..schema import models as m

if TYPE_CHECKING:
    from .builder import FrameBuilder


def encode_channel(c: float, color_space: str) -> int:
    """One linear colour channel as the output's 8-bit value (``shaders/encode.frag``)."""
    c = min(1.0, max(0.0, float(c)))
    if color_space == "srgb":
        c = c * 12.92 if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055
    return int(min(255, max(0, int(c * 255.0 + 0.5))))


def encode_color(color: Vec3, color_space: str) -> tuple[int, int, int]:
    r, g, b = (encode_channel(c, color_space) for c in color)
    return r, g, b


def layers(b: FrameBuilder) -> tuple[OverlayLayer, ...]:
    """The frame's overlay layers, in file order (``()`` without ``overlay``)."""
    parsed = b.parsed
    scene = parsed.scene
    if not scene.overlay:
        return ()
    from ..assets.library import file_key
    from ..composition.overlay import load_font
    color_space = b.instant.output.color_space
    out: list[OverlayLayer] = []
    problems: list[Diagnostic] = []

    def problem(loc: tuple, exc: AssetError) -> None:
        line, col = parsed.marks.find(loc)
        problems.append(Diagnostic(str(parsed.path), line, col, f"overlay[{loc[1]}].{loc[2]}",
                                   exc.diagnostics[0].format()))

    for i, layer in enumerate(scene.overlay):
        if isinstance(layer, m.OverlayImage):
            key = b.library.image_key(parsed.resolve(layer.image))
            try:
                b.library.image(key)
            except AssetError as exc:
                problem(("overlay", i, "image"), exc)
                continue
            out.append(OverlayImage(key=key, position=(layer.position[0], layer.position[1]),
                                    scale=layer.scale, opacity=layer.opacity))
        else:
            font = file_key(parsed.resolve(layer.font).resolve()) if layer.font is not None else None
            try:
                load_font(font, layer.size)
            except AssetError as exc:
                problem(("overlay", i, "font" if layer.font is not None else "text"), exc)
                continue
            out.append(OverlayText(template=layer.text, position=(layer.position[0], layer.position[1]),
                                   size=layer.size, color=encode_color(layer.color, color_space),
                                   opacity=layer.opacity, font=font))
    if problems:
        raise SceneError(problems)
    return tuple(out)
