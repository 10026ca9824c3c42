"""The skybox (CONTRACT.md, "Skybox"), rendered and checked against values computed here in
numpy from the contract: every face upright and unmirrored seen from the centre, through all
four forms (six faces, horizontal and vertical cross, strip 6:1 and 1:6, and an equirect built
here with the contract's u/v formula); no seam across an edge, no line at the equirect's wrap
or poles; rotation; fog only with ``sky: true``; the background unused; exact sRGB decode.
Bad skybox files are exit 2 naming the file, nothing written; one GPU texture per skybox,
shared by scenes and released when unused.
"""

from __future__ import annotations

import math
import os
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from ggl_cli.pipeline import Renderer
from ggl_cli.renderlist import SkyboxRef

ROOT = Path(__file__).resolve().parents[1]
FACES = ("px", "nx", "py", "ny", "pz", "nz")
# flat face colours (0 or 255 per channel: linear output shows them exactly), marker white
COLORS = {"px": (255, 0, 0), "nx": (0, 255, 0), "py": (0, 0, 255), "ny": (255, 255, 0),
          "pz": (255, 0, 255), "nz": (0, 255, 255)}
MARKER = (255, 255, 255)
S = 32                                 # face size
N = 64                                 # output size (square, fov 90: one face fills the view)
# (forward, up) of each face's view (the contract), and the face's right = forward x up
VIEWS = {"nz": ((0, 0, -1), (0, 1, 0)), "px": ((1, 0, 0), (0, 1, 0)), "pz": ((0, 0, 1), (0, 1, 0)),
         "nx": ((-1, 0, 0), (0, 1, 0)), "py": ((0, 1, 0), (0, 0, 1)), "ny": ((0, -1, 0), (0, 0, -1))}


def srgb_to_linear(c):
    c = np.asarray(c, np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


# -- building skyboxes in numpy ---------------------------------------------------------------
def marked_faces(size: int = S) -> dict[str, np.ndarray]:
    """Flat faces with a white marker in the top-left quarter's corner (1/4 of the edge)."""
    out = {}
    for f in FACES:
        a = np.zeros((size, size, 3), np.uint8)
        a[:] = COLORS[f]
        a[: size // 4, : size // 4] = MARKER
        out[f] = a
    return out


def horizontal_cross(faces: dict[str, np.ndarray]) -> np.ndarray:
    s = faces["px"].shape[0]
    img = np.zeros((3 * s, 4 * s, 3), np.uint8)
    for f, (c, r) in {"nx": (0, 1), "nz": (1, 1), "px": (2, 1), "pz": (3, 1), "py": (1, 0), "ny": (1, 2)}.items():
        img[r * s:(r + 1) * s, c * s:(c + 1) * s] = faces[f]
    return img


def vertical_cross(faces: dict[str, np.ndarray]) -> np.ndarray:
    s = faces["px"].shape[0]
    img = np.zeros((4 * s, 3 * s, 3), np.uint8)
    for f, (c, r) in {"py": (1, 0), "nx": (0, 1), "nz": (1, 1), "px": (2, 1), "ny": (1, 2), "pz": (1, 3)}.items():
        tile = faces[f][::-1, ::-1] if f == "pz" else faces[f]        # back turned 180 degrees
        img[r * s:(r + 1) * s, c * s:(c + 1) * s] = tile
    return img


def strip(faces: dict[str, np.ndarray], vertical: bool = False) -> np.ndarray:
    return np.concatenate([faces[f] for f in FACES], axis=0 if vertical else 1)


def face_lookup(faces: dict[str, np.ndarray], d: np.ndarray) -> np.ndarray:
    """The contract's cube: the face pixel each direction (..., 3) sees (nearest texel)."""
    s = faces["px"].shape[0]
    out = np.zeros(d.shape[:-1] + (3,), np.uint8)
    ax = np.argmax(np.abs(d), axis=-1)
    for f, (fwd, up) in VIEWS.items():
        F, U = np.array(fwd, float), np.array(up, float)
        R = np.cross(F, U)
        i = int(np.nonzero(F)[0][0])
        sel = (ax == i) & (np.sign(d[..., i]) == F[i])
        dd = d[sel]
        m = dd @ F
        col = np.clip(((dd @ R / m + 1) / 2 * s).astype(int), 0, s - 1)
        row = np.clip(((-(dd @ U) / m + 1) / 2 * s).astype(int), 0, s - 1)
        out[sel] = faces[f][row, col]
    return out


def equirect_directions(h: int) -> np.ndarray:
    """The direction of each pixel centre of a (h, 2h) equirect, inverting the contract's
    u = 0.5 + atan2(d.x, -d.z) / 2pi, v = 0.5 - asin(d.y) / pi."""
    v, u = (np.mgrid[0:h, 0:2 * h] + 0.5) / np.array([h, 2 * h])[:, None, None]
    phi = (u - 0.5) * 2 * np.pi
    lat = (0.5 - v) * np.pi
    return np.stack([np.cos(lat) * np.sin(phi), np.sin(lat), -np.cos(lat) * np.cos(phi)], -1)


def equirect_from_faces(faces: dict[str, np.ndarray], h: int = 256) -> np.ndarray:
    return face_lookup(faces, equirect_directions(h))


def save(path: Path, a: np.ndarray) -> str:
    Image.fromarray(a).save(path)
    return path.name


def write_form(tmp_path: Path, form: str, faces: dict[str, np.ndarray]) -> dict:
    """The ``skybox:`` mapping of ``form`` built from ``faces`` (files in tmp_path)."""
    if form == "faces":
        return {"faces": {f: save(tmp_path / f"{f}.png", faces[f]) for f in FACES}}
    if form == "cross_h":
        return {"cross": save(tmp_path / "cross_h.png", horizontal_cross(faces))}
    if form == "cross_v":
        return {"cross": save(tmp_path / "cross_v.png", vertical_cross(faces))}
    if form == "strip_row":
        return {"strip": save(tmp_path / "strip_row.png", strip(faces))}
    if form == "strip_column":
        return {"strip": save(tmp_path / "strip_col.png", strip(faces, vertical=True))}
    assert form == "equirect"
    return {"equirect": save(tmp_path / "equirect.png", equirect_from_faces(faces))}


def sky_scene(sky: dict, forward=(0, 0, -1), up=(0, 1, 0), size=N, fov=90, **extra) -> dict:
    scene = {"ggl": 1, "output": {"width": size, "height": size, "samples": 1, "color_space": "linear",
                                  "background": [0.5, 0.5, 0.5]},
             "camera": {"position": [0, 0, 0], "target": [float(x) for x in forward], "up": list(up), "fov": fov},
             "skybox": sky}
    for k, v in extra.items():
        if isinstance(v, dict) and isinstance(scene.get(k), dict):
            scene[k] = {**scene[k], **v}
        else:
            scene[k] = v
    return scene


def view_directions(forward, up, size=N, fov=90.0, aspect=1.0) -> np.ndarray:
    """World direction through each pixel centre (row 0 at the top) of a look-at camera."""
    F = np.array(forward, float)
    F /= np.linalg.norm(F)
    R = np.cross(F, up)
    R /= np.linalg.norm(R)
    U = np.cross(R, F)
    t = math.tan(math.radians(fov) / 2)
    y, x = (np.mgrid[0:size, 0:size] + 0.5) / size * 2 - 1
    d = F + (x * t * aspect)[..., None] * R - (y * t)[..., None] * U
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


# -- orientation through every form -------------------------------------------------------------
def assert_face_seen(px: np.ndarray, face: str, tol: float = 2.0) -> None:
    """The view shows ``face``: its colour in the centre and three corners, the marker in the
    top-left corner (upright and unmirrored)."""
    want = np.array(COLORS[face], float)
    c = N // 2
    q = N // 8                        # inside the marker's quarter (N / 4) with a margin
    for (r, col) in ((c, c), (N - q, N - q), (q, N - q), (N - q, q), (c, N - q), (N - q, c)):
        assert np.abs(px[r, col] - want).max() <= tol, (face, (r, col), px[r, col], want)
    assert np.abs(px[q, q] - np.array(MARKER)).max() <= tol, (face, "marker", px[q, q])


FORMS = ("faces", "cross_h", "cross_v", "strip_row", "strip_column", "equirect")


@pytest.mark.parametrize("form", FORMS)
def test_every_face_upright_and_unmirrored(form, render_dict, tmp_path):
    sky = write_form(tmp_path, form, marked_faces())
    for face, (fwd, up) in VIEWS.items():
        px = render_dict(sky_scene(sky, fwd, up), name=f"{face}.yaml").astype(float)
        # the equirect is resampled twice (built here, then filtered): looser at the edges
        assert_face_seen(px, face, tol=2.0 if form != "equirect" else 12.0)


def test_orientation_matches_the_contracts_cube_everywhere(render_dict, tmp_path):
    """A view across three faces (a corner) against the contract's cube in numpy: the faces
    meet where the contract says (top's bottom edge on front's top edge, and so on)."""
    faces = marked_faces()
    sky = write_form(tmp_path, "cross_h", faces)
    fwd, up = (1.0, 0.8, -1.0), (0, 1, 0)
    px = render_dict(sky_scene(sky, fwd, up, fov=100))
    want = face_lookup(faces, view_directions(fwd, up, fov=100)).astype(float)
    close = np.abs(px.astype(float) - want).max(axis=-1) <= 2
    inner = interior(want)
    assert close[inner].all() and inner.mean() > 0.9, (close[inner].mean(), inner.mean())


def interior(img: np.ndarray) -> np.ndarray:
    """Pixels whose 3 x 3 neighbourhood has one colour (off the edges, where filtering mixes)."""
    flat = img.astype(np.int64) @ np.array([1, 256, 65536])
    pad = np.pad(flat, 1, mode="edge")
    h, w = flat.shape
    same = np.ones_like(flat, bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            same &= pad[1 + dy:1 + dy + h, 1 + dx:1 + dx + w] == flat
    return same


# -- seams, wrap, poles -----------------------------------------------------------------------------
def smooth(d: np.ndarray) -> np.ndarray:
    """A colour that varies smoothly with direction over the whole sphere, sRGB 8-bit."""
    return np.round(255 * (0.5 + 0.45 * d)).astype(np.uint8)


def smooth_faces(size: int) -> dict[str, np.ndarray]:
    out = {}
    for f, (fwd, up) in VIEWS.items():
        F, U = np.array(fwd, float), np.array(up, float)
        R = np.cross(F, U)
        y, x = (np.mgrid[0:size, 0:size] + 0.5) / size * 2 - 1
        d = F + x[..., None] * R - y[..., None] * U
        out[f] = smooth(d / np.linalg.norm(d, axis=-1, keepdims=True))
    return out


def test_no_seam_across_an_edge(render_dict, tmp_path):
    """Flat 4 x 4 faces, magnified: across the front/right edge every pixel is front's
    colour, right's, or a mix of the two, and the mix is a ramp half a texel wide on each side
    (seamless filtering reads both faces; clamped per face it would be a step). A sky
    continuous in direction: the view equals the formula within filtering tolerance, at two
    face sizes (one minified, through the mipmaps)."""
    flat = {f: np.full((4, 4, 3), COLORS[f], np.uint8) for f in FACES}
    sky = write_form(tmp_path, "faces", flat)
    px = render_dict(sky_scene(sky, (1, 0, -1), fov=40)).astype(float)      # clear of the top face
    a, b = np.array(COLORS["nz"], float), np.array(COLORS["px"], float)
    t = np.clip(((px - b) @ (a - b)) / ((a - b) @ (a - b)), 0, 1)
    off = np.linalg.norm(px - (b + t[..., None] * (a - b)), axis=-1)
    assert off.max() <= 2.0, off.max()
    assert (t > 0.99).any() and (t < 0.01).any()               # both faces are in view
    steps = np.abs(np.diff(px[:, :, 0], axis=1))               # red: 0 on front, 255 on right
    assert steps.max() <= 48, steps.max()                      # a ramp, no step at the edge
    assert (px[N // 2, :, 0] > 5).sum() - (px[N // 2, :, 0] > 250).sum() >= 8   # about 12 px of ramp

    for size, tol in ((64, 3.0), (256, 3.0)):
        d = tmp_path / f"smooth{size}"
        d.mkdir()
        sky = {"faces": {f: f"{d.name}/{n}" for f, n in write_form(d, "faces", smooth_faces(size))["faces"].items()}}
        for fwd in ((1, 0.2, -1), (1, 1, -1), (-1, -1, 1)):
            px = render_dict(sky_scene(sky, fwd, fov=60), name=f"s{size}.yaml").astype(float)
            want = 255 * srgb_to_linear(255 * (0.5 + 0.45 * view_directions(fwd, (0, 1, 0), fov=60)))
            err = np.abs(px - want).max()
            assert err <= tol, (size, fwd, err)


def smooth_equirect(h: int) -> np.ndarray:
    return smooth(equirect_directions(h))


@pytest.mark.parametrize("fwd,up", [((0, 0, 1), (0, 1, 0)),       # the atan2 wrap is straight behind
                                    ((0.2, 0.3, 1), (0, 1, 0)),
                                    ((0, 1, 0), (0, 0, 1)),       # the north pole
                                    ((0.1, -1, 0.05), (0, 0, -1))])  # the south pole
def test_equirect_has_no_line_at_the_wrap_or_the_poles(fwd, up, render_dict, tmp_path):
    save(tmp_path / "eq.png", smooth_equirect(128))
    px = render_dict(sky_scene({"equirect": "eq.png"}, fwd, up, fov=70)).astype(float)
    want = 255 * srgb_to_linear(255 * (0.5 + 0.45 * view_directions(fwd, up, fov=70)))
    err = np.abs(px - want).max(axis=-1)
    assert err.max() <= 4.0, (err.max(), np.unravel_index(err.argmax(), err.shape))


def test_equirect_centre_is_front_and_x_a_quarter_right(render_dict, tmp_path):
    """The contract's equirect layout, with four flat quarters (no formula round trip)."""
    h = 64
    img = np.zeros((h, 2 * h, 3), np.uint8)
    sectors = [(255, 0, 255), (0, 255, 0), (0, 255, 255), (255, 0, 0)]   # back, left, front, right
    u = (np.arange(2 * h) + 0.5) / (2 * h)
    img[:] = np.array(sectors, np.uint8)[np.floor(u * 4 + 0.5).astype(int) % 4][None]   # centred on u = i/4
    img[: h // 8] = (0, 0, 255)                        # top rows: straight up
    save(tmp_path / "q.png", img)
    for face, want in (("nz", (0, 255, 255)), ("px", (255, 0, 0)), ("nx", (0, 255, 0)), ("py", (0, 0, 255))):
        fwd, up = VIEWS[face]
        px = render_dict(sky_scene({"equirect": "q.png"}, fwd, up, fov=30), name=f"{face}.yaml").astype(float)
        assert np.abs(px[N // 2, N // 2] - np.array(want)).max() <= 1, (face, px[N // 2, N // 2])


# -- rotation, fog, background, colour ----------------------------------------------------------------
def test_rotation_90_moves_front_to_the_left(render_dict, tmp_path):
    sky = write_form(tmp_path, "faces", marked_faces()) | {"rotation": 90}
    left = render_dict(sky_scene(sky, (-1, 0, 0)), name="l.yaml").astype(float)
    assert_face_seen(left, "nz")                       # front, still upright
    ahead = render_dict(sky_scene(sky, (0, 0, -1)), name="f.yaml").astype(float)
    assert_face_seen(ahead, "px")                      # what was on the right is in front


def test_sky_fogged_only_with_sky_true(render_dict, tmp_path):
    grey = {f: np.full((8, 8, 3), 200, np.uint8) for f in FACES}
    sky = write_form(tmp_path, "faces", grey)
    fog = {"mode": "linear", "color": [0.1, 0.3, 0.9], "start": 0, "end": 400}
    cam = {"far": 300}
    plain = render_dict(sky_scene(sky, camera={"far": 300}), name="a.yaml")
    no_sky = render_dict(sky_scene(sky, camera=cam, fog=fog), name="b.yaml")
    fogged = render_dict(sky_scene(sky, camera=cam, fog=fog | {"sky": True}), name="c.yaml")
    sky_lin = srgb_to_linear(200)
    assert np.all(np.abs(plain - round(255 * sky_lin)) <= 0.5)
    assert np.array_equal(no_sky, plain)
    f = min(1.0, max(0.0, (400 - 300) / (400 - 0)))   # the contract's linear visibility at d = far
    want = np.round(255 * (f * sky_lin + (1 - f) * np.array(fog["color"])))
    assert np.all(np.abs(fogged - want) <= 1), (fogged[0, 0], want)
    exp2 = render_dict(sky_scene(sky, camera=cam, fog={"mode": "exp2", "density": 0.004, "sky": True,
                                                        "color": [1, 1, 1]}), name="d.yaml")
    f = math.exp(-(0.004 * 300) ** 2)
    assert np.all(np.abs(exp2 - np.round(255 * (f * sky_lin + (1 - f)))) <= 1)


def test_background_is_not_used_under_a_skybox(render_dict, tmp_path):
    sky = write_form(tmp_path, "cross_h", marked_faces())
    objs = {"objects": [{"mesh": "cube", "position": [0, 0, -3]}],
            "lights": [{"type": "directional", "direction": [0, 0, -1]}]}
    red = render_dict(sky_scene(sky, output={"background": [1, 0, 0]}, **objs), name="r.yaml")
    blue = render_dict(sky_scene(sky, output={"background": [0, 0, 1]}, **objs), name="b.yaml")
    assert np.array_equal(red, blue)
    assert (np.abs(red.astype(float) - COLORS["nz"]).max(axis=-1) <= 1).mean() > 0.5   # the sky is there
    assert red[N // 2, N // 2].max() < 250          # and the cube in front of it


def test_srgb_face_is_decoded_exactly(render_dict, tmp_path):
    faces = {f: np.full((4, 4, 3), (128, 64, 230), np.uint8) for f in FACES}
    px = render_dict(sky_scene(write_form(tmp_path, "faces", faces)))
    want = np.round(255 * srgb_to_linear((128, 64, 230)))        # (55, 13, 201)
    assert np.all(px == want), (px[0, 0], want)


def test_srgb_output_shows_the_image_value(render_dict, tmp_path):
    """Decoded, then encoded with the output: an sRGB output shows the face's own bytes."""
    faces = {f: np.full((4, 4, 3), (128, 64, 230), np.uint8) for f in FACES}
    scene = sky_scene(write_form(tmp_path, "faces", faces), output={"color_space": "srgb"})
    px = render_dict(scene)
    assert np.all(np.abs(px.astype(int) - (128, 64, 230)) <= 1), px[0, 0]


def test_orthographic_camera_sees_the_sky_of_its_orientation(render_dict, tmp_path):
    sky = write_form(tmp_path, "faces", marked_faces())
    persp = render_dict(sky_scene(sky, (1, 0, 0)), name="p.yaml")
    ortho = render_dict(sky_scene(sky, (1, 0, 0), camera={"type": "orthographic", "ortho_height": 4}),
                        name="o.yaml")
    assert np.array_equal(persp, ortho)
    assert_face_seen(ortho.astype(float), "px")


def test_msaa_edges_against_the_sky(render_dict, tmp_path):
    """With 4 samples, the sky fills every sample no object covers: an object's edge blends
    with the sky colour, never with the background."""
    flat = {f: np.full((4, 4, 3), (0, 255, 0), np.uint8) for f in FACES}
    scene = sky_scene(write_form(tmp_path, "faces", flat), output={"samples": 4, "background": [1, 0, 0]},
                      objects=[{"mesh": "sphere", "position": [0, 0, -2], "material": "k"}],
                      materials={"k": {"diffuse": [0, 0, 0], "ambient": [0, 0, 0]}})
    px = render_dict(scene)
    assert px[..., 0].max() == 0                        # no red anywhere
    assert px[N // 2, N // 2].max() == 0 and px[0, 0, 1] == 255


# -- the two figure-4-29 scenes, the labelled cube ---------------------------------------------------
def test_fig_4_29_faces_and_cross_render_the_same(renderer):
    a = renderer.render(ROOT / "scenes" / "fig_4_29_skybox_faces.yaml").pixels
    b = renderer.render(ROOT / "scenes" / "fig_4_29_skybox_cube.yaml").pixels
    assert np.array_equal(a, b)


def test_project_sky_assets_agree(tmp_path):
    """assets/textures/skybox: the cross PNGs hold the same tiles as the face files."""
    from ggl_cli.assets.images import load_image
    from ggl_cli.assets.skybox import split
    base = ROOT / "assets" / "textures" / "skybox"
    for name in ("sky", "labels"):
        cross = split("cross", [load_image(base / f"{name}_cross.png")])
        for face, tile in zip(FACES, cross):
            assert np.array_equal(tile, load_image(base / name / f"{face}.png").pixels), (name, face)


def test_labelled_cube_faces_seen_one_to_one(render_dict):
    """The labelled test cube: from the centre, fov 90 and a face-sized square output, each
    view is its face image pixel for pixel (the face plane is the image plane), so the label
    reads upright and unmirrored; the scene of it renders."""
    from ggl_cli.assets.images import load_image
    base = ROOT / "assets" / "textures" / "skybox"
    for face in ("nz", "px", "py"):
        fwd, up = VIEWS[face]
        scene = sky_scene({"cross": str(base / "labels_cross.png")}, fwd, up, size=256,
                          output={"color_space": "srgb"})
        px = render_dict(scene, name=f"{face}.yaml").astype(int)
        want = load_image(base / "labels" / f"{face}.png").pixels[..., :3].astype(int)
        assert np.abs(px - want).max() <= 1, (face, np.abs(px - want).max())


# -- bad files -----------------------------------------------------------------------------------------
def run_ggl(*args: str, cwd: Path, timeout: float = 60) -> subprocess.CompletedProcess:
    env = dict(os.environ, XDG_CACHE_HOME=str(cwd / "cache"))
    return subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", *args], cwd=cwd, capture_output=True,
                          text=True, env=env, timeout=timeout)


def png_header(path: Path, w: int, h: int) -> None:
    """A PNG whose header claims w x h (and no pixel data)."""
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    chunk = b"IHDR" + ihdr
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + struct.pack(">I", len(ihdr)) + chunk
                     + struct.pack(">I", zlib.crc32(chunk)))


def _faces_sky(d: Path, change=None) -> tuple[dict, str]:
    faces = {f: np.full((8, 8, 3), COLORS[f], np.uint8) for f in FACES}
    names = {f: save(d / f"{f}.png", faces[f]) for f in FACES}
    bad = change(d) if change else ""
    return {"faces": names}, bad


def _missing(d):
    os.remove(d / "py.png")
    return "py.png"


def _other_size(d):
    save(d / "ny.png", np.zeros((16, 16, 3), np.uint8))
    return "ny.png"


def _not_square(d):
    for f in FACES:
        save(d / f"{f}.png", np.zeros((8, 12, 3), np.uint8))
    return "px.png"


def _text_jpeg(d):
    (d / "nz.jpg").write_text("this is not a JPEG, just text\n" * 20)
    return "nz.jpg"


def _one_file(name, make):
    def build(d):
        make(d / name)
        return name
    return build


HOSTILE = {
    "missing_face": ("faces", _missing),
    "face_of_another_size": ("faces", _other_size),
    "non_square_faces": ("faces", _not_square),
    "jpeg_that_is_text": ("faces_jpg", _text_jpeg),
    "equirect_1x1": ("equirect", _one_file("eq.png", lambda p: save(p, np.zeros((1, 1, 3), np.uint8)))),
    "equirect_not_2_to_1": ("equirect", _one_file("eq.png", lambda p: save(p, np.zeros((30, 40, 3), np.uint8)))),
    "png_header_100000x50000": ("equirect", _one_file("huge.png", lambda p: png_header(p, 100000, 50000))),
    "cross_wrong_aspect": ("cross", _one_file("cross.png", lambda p: save(p, np.zeros((30, 50, 3), np.uint8)))),
    "strip_wrong_aspect": ("strip", _one_file("strip.png", lambda p: save(p, np.zeros((10, 50, 3), np.uint8)))),
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_bad_skybox_file_is_exit_2_naming_it(name, tmp_path):
    kind, make = HOSTILE[name]
    if kind in ("faces", "faces_jpg"):
        sky, bad = _faces_sky(tmp_path, make)
        if kind == "faces_jpg":
            sky["faces"]["nz"] = bad
    else:
        bad = make(tmp_path)
        sky = {kind: bad}
    scene = tmp_path / "scene.yaml"
    data = sky_scene(sky)
    scene.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "out.png"
    proc = run_ggl("render", str(scene), "-o", str(out), cwd=tmp_path)
    err = proc.stderr.strip()
    assert proc.returncode == 2, proc.stderr
    assert bad in err and "Traceback" not in err and len(err.splitlines()) == 1, err
    assert not out.exists()
    check = run_ggl("check", str(scene), cwd=tmp_path)
    assert check.returncode == 2 and bad in check.stderr, check.stderr


@pytest.mark.parametrize("names", ["canonical", "aliases"])
def test_missing_face_reported_at_its_scene_line(tmp_path, names):
    """py.png is missing: the message points at its line (the 7th), however the face is named."""
    _faces_sky(tmp_path, _missing)
    key = {"px": "right", "nx": "left", "py": "top", "ny": "bottom", "pz": "back", "nz": "front"}
    written = {f: f if names == "canonical" else key[f] for f in FACES}
    scene = tmp_path / "scene.yaml"
    scene.write_text("ggl: 1\ncamera: {position: [0, 0, 1]}\nskybox:\n  faces:\n"
                     + "".join(f"    {written[f]}: {f}.png\n" for f in FACES))
    proc = run_ggl("check", str(scene), cwd=tmp_path)
    assert proc.returncode == 2
    assert f"{scene}:7:" in proc.stderr and "py.png" in proc.stderr, proc.stderr
    assert f"skybox.faces.{written['py']}:" in proc.stderr, proc.stderr


def test_skybox_files_are_declared(tmp_path):
    from ggl_cli.io.scene_files import declared_files
    data = {"skybox": {"faces": {"front": "f.png", "px": "r.png"}}}
    files = declared_files(data, tmp_path)
    assert [(f.kind, f.loc, f.written) for f in files] == [
        ("skybox", ("skybox", "faces", "front"), "f.png"), ("skybox", ("skybox", "faces", "px"), "r.png")]
    assert [f.loc for f in declared_files({"skybox": {"equirect": "e.jpg"}}, tmp_path)] == [("skybox", "equirect")]


# -- GPU resources -----------------------------------------------------------------------------------
def test_one_gpu_texture_per_skybox_shared_and_released(tmp_path):
    sky = write_form(tmp_path, "cross_h", marked_faces())
    scenes = []
    for name, extra in (("a", {"objects": [{"mesh": "cube", "position": [0, 0, -3]}]}),
                        ("b", {"objects": [{"mesh": "sphere", "position": [0, 0, -3]}]}),
                        ("c", {})):
        data = sky_scene(sky if name != "c" else {}, **extra)
        if name == "c":
            del data["skybox"]
        p = tmp_path / f"{name}.yaml"
        p.write_text(yaml.safe_dump(data, sort_keys=False))
        scenes.append(p)
    with Renderer(gpu_cache_mb=0) as r:
        r.render(scenes[0])
        cache = r.executor.resources.textures.cache
        refs = [k for k in cache if isinstance(k, SkyboxRef)]
        assert len(refs) == 1 and refs[0].form == "cross"
        tex = cache.peek(refs[0])
        assert tex.size == (S, S) and cache.nbytes(refs[0]) > 6 * S * S * 4
        res = r.render(scenes[1])                        # same skybox: the same texture, no upload
        assert res.stats.uploads["textures"] == 0 and cache.peek(refs[0]) is tex
        assert cache.refcount(refs[0]) == 1
        res = r.render(scenes[2])                        # no skybox: released (budget 0)
        assert refs[0] not in cache and res.stats.releases["textures"] == 1
    with Renderer() as r:                                # default budget: idle, then reused
        r.render(scenes[0])
        cache = r.executor.resources.textures.cache
        r.render(scenes[2])
        assert cache.is_idle(refs[0])
        assert r.render(scenes[1]).stats.uploads["textures"] == 0
        assert not cache.is_idle(refs[0])


def test_edited_face_uploads_a_new_version(tmp_path):
    sky = write_form(tmp_path, "faces", marked_faces())
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(sky_scene(sky), sort_keys=False))
    with Renderer(gpu_cache_mb=64) as r:
        before = r.render(p).pixels
        faces = marked_faces()
        faces["nz"][:] = (10, 20, 30)
        save(tmp_path / "nz.png", faces["nz"])
        st = os.stat(tmp_path / "nz.png")
        os.utime(tmp_path / "nz.png", ns=(st.st_atime_ns, st.st_mtime_ns + 10 ** 9))
        after = r.render(p)
        assert not np.array_equal(before, after.pixels)
        assert np.abs(after.pixels[N // 2, N // 2] - np.round(255 * srgb_to_linear((10, 20, 30)))).max() <= 1
        refs = [k for k in r.executor.resources.textures.cache if isinstance(k, SkyboxRef)]
        assert len(refs) == 1                            # the old version was dropped


def test_check_decodes_the_skybox(tmp_path):
    from ggl_cli.errors import AssetError
    from ggl_cli.pipeline import check_scene
    sky, _ = _faces_sky(tmp_path, _other_size)
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(sky_scene(sky), sort_keys=False))
    with pytest.raises(AssetError) as e:
        check_scene(p)
    assert "ny.png" in e.value.diagnostics[0].file
