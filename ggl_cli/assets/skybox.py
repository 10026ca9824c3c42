"""Skybox images -> CPU data: six cube faces, or one latitude-longitude (equirect) image.

Owns the four forms of CONTRACT.md ("Skybox") and their orientation:

* ``faces``: six files, px nx py ny pz nz; each must be square and all of one size.
* ``cross``: one image, a 4 x 3 horizontal cross (row 1: left front right back; top above
  front, bottom below it) or a 3 x 4 vertical cross (top / left front right / bottom / back,
  the back tile turned 180 degrees), told apart by the aspect.
* ``strip``: one 6:1 (tiles left to right) or 1:6 (top to bottom) image, px nx py ny pz nz.
* ``equirect``: one 2:1 image, kept whole (the shader samples it with the contract's u/v).

Every face comes out as the image of the contract: seen from the centre of the cube it is
upright and unmirrored (row 0 at the top). :func:`gl_face` turns such a face into the texel
order of OpenGL's cube-map face of the same axis (the GL spec's face table, with row 0
uploaded first), so a cube texture sampled with the world direction shows the contract's
picture. Decoding goes through the :class:`~ggl_cli.assets.library.AssetLibrary` (cached,
released with the rest of its images); the bad-file checks are
:func:`~ggl_cli.assets.images.load_image`'s. A layout problem is an :class:`AssetError`
naming the file.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import AssetError
from ..schema.models import SKYBOX_FACES

#: The smallest equirect image (height; the width is twice that).
MIN_EQUIRECT_HEIGHT = 2


@dataclass(frozen=True, eq=False)
class SkyboxData:
    """Decoded skybox: ``faces`` (six (S, S, 4) uint8 RGBA, px nx py ny pz nz, each upright
    and unmirrored seen from inside) for the cube forms, or ``equirect`` ((H, 2H, 4) uint8).
    From HDR images (``hdr``) they are (S, S, 3) / (H, 2H, 3) float32 linear radiance."""

    form: str
    faces: tuple[np.ndarray, ...] = ()
    equirect: np.ndarray | None = None
    sources: tuple[str, ...] = ()            # the image files, for messages

    @property
    def hdr(self) -> bool:
        first = self.equirect if self.equirect is not None else self.faces[0]
        return first.dtype == np.float32

    @property
    def size(self) -> int:
        """Edge of a face in pixels (cube forms), or the equirect's height."""
        if self.equirect is not None:
            return int(self.equirect.shape[0])
        return int(self.faces[0].shape[0])


def source_paths(sky, resolve: Callable[[str], Path]) -> tuple[Path, ...]:
    """The image files of a validated :class:`~ggl_cli.schema.models.Skybox`, resolved:
    the six faces in the order px nx py ny pz nz, or the one image."""
    if sky.faces is not None:
        return tuple(resolve(sky.faces[f]) for f in SKYBOX_FACES)
    return (resolve(getattr(sky, sky.form)),)


def _name(img) -> str:
    return str(img.source)


def _check_faces(images: Sequence) -> None:
    first = images[0]
    for face, img in zip(SKYBOX_FACES, images):
        if img.width != img.height:
            raise AssetError.at(_name(img), f"skybox face {face} is {img.width}x{img.height} pixels: "
                                            f"faces must be square")
        if (img.width, img.height) != (first.width, first.height):
            raise AssetError.at(_name(img), f"skybox face {face} is {img.width}x{img.height} pixels, but face "
                                            f"px ({Path(_name(first)).name}) is {first.width}x{first.height}: "
                                            f"all six faces must be the same size")


def _cross_layout(img) -> str:
    w, h = img.width, img.height
    if w * 3 == h * 4:
        return "horizontal"
    if w * 4 == h * 3:
        return "vertical"
    raise AssetError.at(_name(img), f"skybox cross is {w}x{h} pixels: a cross must be 4:3 (horizontal, "
                                    f"4 x 3 tiles) or 3:4 (vertical, 3 x 4 tiles)")


def _strip_layout(img) -> str:
    w, h = img.width, img.height
    if w == 6 * h:
        return "row"
    if h == 6 * w:
        return "column"
    raise AssetError.at(_name(img), f"skybox strip is {w}x{h} pixels: a strip must be 6:1 or 1:6 "
                                    f"(six square tiles px nx py ny pz nz)")


def _check_equirect(img) -> None:
    w, h = img.width, img.height
    if h < MIN_EQUIRECT_HEIGHT:
        raise AssetError.at(_name(img), f"skybox equirect is {w}x{h} pixels: too small (at least "
                                        f"{2 * MIN_EQUIRECT_HEIGHT}x{MIN_EQUIRECT_HEIGHT})")
    if w != 2 * h:
        raise AssetError.at(_name(img), f"skybox equirect is {w}x{h} pixels: it must be 2:1 "
                                        f"(width twice the height)")


def check(form: str, images: Sequence) -> None:
    """Raise AssetError when the decoded ``images`` of a skybox of ``form`` have the wrong layout."""
    if form == "faces":
        _check_faces(images)
    elif form == "cross":
        _cross_layout(images[0])
    elif form == "strip":
        _strip_layout(images[0])
    elif form == "equirect":
        _check_equirect(images[0])
    else:
        raise ValueError(f"unknown skybox form {form!r}")


# tile (column, row) of each face in the crosses, and the vertical cross's turned back tile
_HORIZONTAL = {"px": (2, 1), "nx": (0, 1), "py": (1, 0), "ny": (1, 2), "pz": (3, 1), "nz": (1, 1)}
_VERTICAL = {"px": (2, 1), "nx": (0, 1), "py": (1, 0), "ny": (1, 2), "pz": (1, 3), "nz": (1, 1)}


def _tile(p: np.ndarray, col: int, row: int, s: int) -> np.ndarray:
    return p[row * s:(row + 1) * s, col * s:(col + 1) * s]


def split(form: str, images: Sequence) -> tuple[np.ndarray, ...]:
    """The six contract faces (px nx py ny pz nz) of a checked cube-form skybox."""
    if form == "faces":
        return tuple(np.ascontiguousarray(img.pixels) for img in images)
    img = images[0]
    p = img.pixels
    if form == "cross":
        horizontal = _cross_layout(img) == "horizontal"
        s = img.width // (4 if horizontal else 3)
        tiles = _HORIZONTAL if horizontal else _VERTICAL
        out = []
        for face in SKYBOX_FACES:
            t = _tile(p, *tiles[face], s)
            if not horizontal and face == "pz":
                t = t[::-1, ::-1]                    # the vertical cross's back tile is turned 180
            out.append(np.ascontiguousarray(t))
        return tuple(out)
    if form == "strip":
        row = _strip_layout(img) == "row"
        s = img.height if row else img.width
        return tuple(np.ascontiguousarray(_tile(p, i, 0, s) if row else _tile(p, 0, i, s)) for i in range(6))
    raise ValueError(f"skybox form {form!r} has no faces")


def gl_face(index: int, face: np.ndarray) -> np.ndarray:
    """A contract face (upright, unmirrored from inside; row 0 at the top) as the texels of GL
    cube face ``index`` (0..5: +X -X +Y -Y +Z -Z), first row uploaded first.

    The GL spec's table maps a direction on a side face to s along -z, +z, +x, -x (for +X,
    -X, +Z, -Z) and t along -y: t follows the face's rows, s runs against its columns (the
    viewer's right is +Z looking down +X, -X looking down +Z...), so side faces are mirrored
    left-right. On +Y, t runs toward +z, the face's rows toward -z; on -Y, t toward -z and the
    rows toward +z: the top and bottom faces are flipped top-bottom."""
    out = face[:, ::-1] if index in (0, 1, 4, 5) else face[::-1]
    return np.ascontiguousarray(out)


def _images(library, keys: Sequence[str]) -> list:
    """The decoded images: 8-bit sRGB (``ImageData``) or linear HDR (``HdrImage``, ``.hdr`` / ``.exr``).
    A set of faces must not mix the two."""
    images = [library.any_image(k) for k in keys]
    kinds = {img.pixels.dtype == np.float32 for img in images}
    if len(kinds) > 1:
        hdr = next(img for img in images if img.pixels.dtype == np.float32)
        raise AssetError.at(_name(hdr), "skybox faces mix HDR (.hdr, .exr) and 8-bit images: use one kind for all six")
    return images


def load(library, form: str, keys: Sequence[str]) -> SkyboxData:
    """Decode (through ``library``) and check the images under ``keys``; the skybox's CPU data
    (uint8 RGBA for sRGB images, float32 RGB linear radiance for HDR ones)."""
    images = _images(library, keys)
    check(form, images)
    sources = tuple(_name(img) for img in images)
    if form == "equirect":
        return SkyboxData(form=form, equirect=np.ascontiguousarray(images[0].pixels), sources=sources)
    return SkyboxData(form=form, faces=split(form, images), sources=sources)


def validate(library, form: str, keys: Sequence[str]) -> None:
    """Decode and check without building the faces (``ggl check`` and compiling)."""
    check(form, _images(library, keys))
