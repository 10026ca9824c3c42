"""glTF 2.0 / GLB objects as ggl draws them, against the independent numpy reference
(``contract_gltf.py``) and the rules each Khronos sample model targets (CONTRACT.md "Model
files"). Nothing here asks ggl_cli for an expected value: ggl only renders.

Silhouettes. A model is drawn ``shading: unlit`` with the scene material ``white`` and a black
background, at 160 x 120 without MSAA, through a camera placed from the reference's triangle
bounds (centre C, distance 2.5 x radius along a fixed oblique direction that sees the planar
models' front sides). Mask = any channel > 8. Expected = :func:`contract_gltf.silhouette` of
:func:`contract_gltf.scene_triangles` through the same ``look_at`` / ``perspective``. The masks
must agree everywhere except on the reference outline's 1-pixel ring (pixels whose 3 x 3
neighbourhood in the expected mask holds both classes).

Culling: ggl culls back faces of glTF triangles except for ``doubleSided`` materials, and a
scene ``material:`` replaces the file's materials, ``doubleSided`` included, so with the
override every face is single-sided. The reference rasteriser draws either winding, so the
expected silhouette keeps only the triangles that face the camera (counter-clockwise on screen,
OpenGL's front faces). For the closed models that changes nothing; for the open ones
(TextureCoordinateTest's back plane, TextureSettingsTest's "wrong way" polygons) it is what
makes the two agree.

1. every sample model at rest (Box in its three forms), MeshPrimitiveModes' points and lines
   left to its own test; 2. clips (BoxAnimated, InterpolationTest's nine, SimpleSkin,
   RiggedSimple, AnimatedMorphCube, SimpleMorph, the project's arm) at frames between keys and
   past the end, the object's transform on top, ``clip_loop``, ``clip_speed``, ``clip_start``,
   frame-order independence; 3. each sample's own rule, checked at pixels computed with the
   reference's projection (texture lookups by the glTF conventions, alpha against two
   backgrounds). Models are read in place from the shared assets (``conftest.shared_assets``);
   the AlphaBlendModeTest variant without its backdrop is written to ``tmp_path``.
"""

from __future__ import annotations

import copy
import itertools
import json
from dataclasses import dataclass
from pathlib import Path

import contract_gltf as cg
import numpy as np
import pytest
import yaml
from conftest import ROOT, require, shared_assets
from numpy.lib.stride_tricks import sliding_window_view
from PIL import Image

W, H = 160, 120
FOV = 40.0
FPS = 10
#: the oblique direction from the model's centre to the camera (sees +Z facing planes' fronts)
DIRECTION = np.array([0.45, 0.35, 0.82]) / np.linalg.norm([0.45, 0.35, 0.82])
ARM = ROOT / "assets" / "models" / "arm.glb"
STUDIO_HDR = ROOT / "assets" / "hdr" / "studio.hdr"
WHITE = {"white": {"diffuse": [1, 1, 1]}}


# --------------------------------------------------------------------------------------------
# Helpers: sample paths, views, rendering, masks
# --------------------------------------------------------------------------------------------

def sample_path(model: str, variant: str = "glTF") -> Path:
    """A Khronos sample model file (read in place from the shared assets)."""
    ext = ".glb" if variant == "glTF-Binary" else ".gltf"
    path = shared_assets() / "gltf-khronos-samples" / model / variant / f"{model}{ext}"
    require(path.is_file(), f"Khronos sample model missing: {path}")
    return path


def model_path(model: str) -> Path:
    """A sample model's glTF variant, or the project's own arm (``"arm"``)."""
    return ARM if model == "arm" else sample_path(model)


def srgb(c) -> np.ndarray:
    """The sRGB transfer curve of linear values in 0..1, times 255."""
    c = np.clip(np.asarray(c, np.float64), 0.0, 1.0)
    return 255.0 * np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)


def linear(v) -> np.ndarray:
    """sRGB-encoded 0..255 values decoded to linear 0..1."""
    c = np.asarray(v, np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, np.power((c + 0.055) / 1.055, 2.4))


def apply(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    return np.asarray(p, np.float64) @ m[:3, :3].T + m[:3, 3]


@dataclass(frozen=True)
class View:
    """A perspective camera in the reference's terms (and as a scene ``camera:``)."""

    position: tuple
    target: tuple
    near: float
    far: float
    width: int = W
    height: int = H
    fov: float = FOV

    @classmethod
    def around(cls, triangles, direction=DIRECTION, width=W, height=H) -> View:
        """Centre C of the triangles' bounds, radius R, the camera at C + 2.5 R direction."""
        pts = np.asarray(triangles, np.float64).reshape(-1, 3)
        lo, hi = pts.min(0), pts.max(0)
        centre = (lo + hi) / 2
        radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-3)
        d = 2.5 * radius
        return cls(tuple(centre + d * np.asarray(direction)), tuple(centre), 0.1 * d, d + 3 * radius,
                   width, height)

    @classmethod
    def facing(cls, centre, half_height, width=W, height=H, fov=FOV) -> View:
        """Straight down -Z at ``centre``, ``half_height`` world units above and below it."""
        d = half_height / np.tan(np.radians(fov) / 2)
        c = np.asarray(centre, np.float64)
        return cls(tuple(c + [0, 0, d]), tuple(c), 0.05 * d, 4 * d, width, height, fov)

    def camera(self) -> dict:
        return {"position": list(self.position), "target": list(self.target), "fov": self.fov,
                "near": self.near, "far": self.far}

    @property
    def view(self) -> np.ndarray:
        return cg.look_at(self.position, self.target)

    @property
    def projection(self) -> np.ndarray:
        return cg.perspective(self.fov, self.width / self.height, self.near, self.far)

    def pixels(self, points) -> np.ndarray:
        """(..., 2) pixel coordinates (x right, y down from the top) of world points."""
        px, _ = cg.project(points, self.view, self.projection, self.width, self.height)
        return px[..., :2]

    def silhouette(self, triangles) -> np.ndarray:
        """The reference mask of the camera-facing triangles (see the module docstring)."""
        return facing_silhouette(triangles, self.view, self.projection, self.width, self.height)

    def on_plane(self, point, normal) -> np.ndarray:
        """(H, W, 3) world points where each pixel centre's ray meets a plane."""
        inv = np.linalg.inv(self.projection @ self.view)
        x = (np.arange(self.width) + 0.5) / self.width * 2 - 1
        y = 1 - (np.arange(self.height) + 0.5) / self.height * 2
        nx, ny = np.meshgrid(x, y)
        ends = []
        for z in (-1.0, 1.0):
            h = np.stack([nx, ny, np.full_like(nx, z), np.ones_like(nx)], -1) @ inv.T
            ends.append(h[..., :3] / h[..., 3:])
        a, b = ends
        n = np.asarray(normal, np.float64)
        s = ((np.asarray(point, np.float64) - a) @ n) / ((b - a) @ n)
        return a + s[..., None] * (b - a)


def front_facing(triangles, view: np.ndarray, projection: np.ndarray, width: int, height: int) -> np.ndarray:
    """The triangles counter-clockwise on screen, OpenGL's front faces (pixel y runs down in
    :func:`contract_gltf.project`: a negative signed area)."""
    tris = np.asarray(triangles, np.float64).reshape(-1, 3, 3)
    if not len(tris):
        return tris
    px, _ = cg.project(tris, view, projection, width, height)
    x, y = px[..., 0], px[..., 1]
    area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    return tris[area < 0]


def facing_silhouette(triangles, view: np.ndarray, projection: np.ndarray, width: int, height: int) -> np.ndarray:
    """The reference mask of the camera-facing triangles (see the module docstring)."""
    return cg.silhouette(front_facing(triangles, view, projection, width, height), view, projection, width, height)


def _plain(value):
    """numpy values to plain Python, for yaml.safe_dump."""
    return json.loads(json.dumps(value, default=lambda a: a.tolist() if hasattr(a, "tolist") else float(a)))


@pytest.fixture
def draw(renderer, tmp_path):
    """Render a scene dict (written to ``tmp_path/<name>``) at a frame: the (H, W, 3) pixels."""
    def run(scene: dict, frame: int = 0, name: str = "scene.yaml") -> np.ndarray:
        path = tmp_path / name
        path.write_text(yaml.safe_dump(_plain(scene), sort_keys=False), encoding="utf-8")
        return np.asarray(renderer.render(path, frame=frame).pixels)
    return run


def model_scene(path, view: View, material: str | None = "white", shading: str | None = "unlit",
                background=None, **obj) -> dict:
    """One object standing for the file's scene, seen through ``view``."""
    o = {"name": "model", "mesh": str(path)}
    if shading is not None:
        o["shading"] = shading
    if material is not None:
        o["material"] = material
    o.update(obj)
    output = {"width": view.width, "height": view.height, "samples": 1}
    if background is not None:
        output["background"] = list(background)
    scene = {"ggl": 1, "output": output, "camera": view.camera(), "objects": [o]}
    if material == "white":
        scene["materials"] = WHITE
    return scene


def lit(pixels) -> np.ndarray:
    return np.asarray(pixels, np.float64).max(axis=2) > 8


def _windows(mask: np.ndarray, r: int):
    return sliding_window_view(np.pad(mask, r, mode="edge"), (2 * r + 1, 2 * r + 1))


def dilate(mask: np.ndarray, r: int = 1) -> np.ndarray:
    return _windows(mask, r).any(axis=(-1, -2))


def erode(mask: np.ndarray, r: int = 1) -> np.ndarray:
    return _windows(mask, r).all(axis=(-1, -2))


def outline(mask: np.ndarray) -> np.ndarray:
    """Pixels whose 3 x 3 neighbourhood holds both classes."""
    return dilate(mask) & ~erode(mask)


def assert_silhouette(pixels, expected: np.ndarray, what: str, allowed: np.ndarray | None = None):
    """Drawn mask == expected mask off the expected outline (and off ``allowed``)."""
    mask = lit(pixels)
    assert expected.any(), f"{what}: the reference silhouette is empty (the camera misses the model)"
    assert mask.any(), f"{what}: nothing was drawn"
    bad = (mask ^ expected) & ~outline(expected)
    if allowed is not None:
        bad &= ~allowed
    where = np.argwhere(bad)[:6].tolist()
    assert not bad.any(), (f"{what}: {int(bad.sum())} pixels differ from the reference off its outline "
                           f"(drawn {int(mask.sum())}, expected {int(expected.sum())}; "
                           f"extra {int((bad & mask).sum())}, missing {int((bad & ~mask).sum())}; "
                           f"first [row, col]: {where})")


def sub_scene(g: cg.Gltf, roots: list[int]) -> cg.Gltf:
    """The file with one scene of the given root nodes (for per-object reference masks)."""
    assert set(roots) <= set(g.scenes[cg.default_scene(g)]["nodes"]), "sub_scene takes root nodes"
    doc = copy.deepcopy(g.doc)
    doc["scenes"] = [{"nodes": list(roots)}]
    doc["scene"] = 0
    return cg.Gltf(doc, g.buffers, g.path)


def node_triangles(g: cg.Gltf, node: int) -> np.ndarray:
    """World-space triangles of one static node's own mesh (no skin, morph or instances)."""
    world = cg.world_matrices(g)[node]
    tris = []
    for prim in g.meshes[g.nodes[node]["mesh"]]["primitives"]:
        pos = apply(world, g.accessor(prim["attributes"]["POSITION"]))
        idx = g.accessor(prim["indices"]) if "indices" in prim else np.arange(len(pos))
        tris.append(pos[cg.triangle_indices(prim.get("mode", 4), idx)])
    return np.concatenate(tris)


def node_named(g: cg.Gltf, name: str) -> int:
    return [n.get("name") for n in g.nodes].index(name)


def primitive(g: cg.Gltf, node: int, index: int = 0) -> dict:
    return g.meshes[g.nodes[node]["mesh"]]["primitives"][index]


def world_attribute(g: cg.Gltf, node: int, attr: str = "POSITION", index: int = 0) -> np.ndarray:
    """A static node's primitive attribute in world space (POSITION) or as stored (others)."""
    data = g.accessor(primitive(g, node, index)["attributes"][attr])
    return apply(cg.world_matrices(g)[node], data) if attr == "POSITION" else data


def uv_map(positions, uvs):
    """The affine map world (x, y) -> uv of a flat, axis-aligned quad (exact for the samples)."""
    a = np.column_stack([positions[:, 0], positions[:, 1], np.ones(len(positions))])
    coef, *_ = np.linalg.lstsq(a, uvs, rcond=None)
    assert np.abs(a @ coef - uvs).max() < 1e-4, "the quad's texture coordinates are not affine in x, y"
    return lambda xy: xy[..., 0:1] * coef[0] + xy[..., 1:2] * coef[1] + coef[2]


def texel(image: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Nearest texel, glTF convention: uv (0, 0) is the image's top-left corner; clamped."""
    h, w = image.shape[:2]
    col = np.clip(np.floor(uv[..., 0] * w).astype(int), 0, w - 1)
    row = np.clip(np.floor(uv[..., 1] * h).astype(int), 0, h - 1)
    return image[row, col]


def image_of(g: cg.Gltf, texture: int) -> np.ndarray:
    """A texture's image (external URI) as float RGB 0..255."""
    source = g.doc["textures"][texture]["source"]
    uri = g.doc["images"][source]["uri"]
    return np.asarray(Image.open(Path(g.path).parent / uri).convert("RGB"), np.float64)


def mat_texture(g: cg.Gltf, node: int) -> int:
    mat = g.doc["materials"][primitive(g, node)["material"]]
    return mat["pbrMetallicRoughness"]["baseColorTexture"]["index"]


def off_by(pixels: np.ndarray, want: np.ndarray) -> np.ndarray:
    """Per pixel, how far (max over channels) it lies outside the range of ``want`` over the
    pixel's 3 x 3 neighbourhood: a filtered feature edge, or one a pixel off, is no difference."""
    shifted = np.stack([np.roll(want, (dy, dx), axis=(0, 1)) for dy in (-1, 0, 1) for dx in (-1, 0, 1)])
    lo, hi = shifted.min(axis=0), shifted.max(axis=0)
    return np.maximum(np.maximum(lo - pixels, pixels - hi), 0).max(axis=-1)


# --------------------------------------------------------------------------------------------
# 1. Silhouettes of every sample model at rest
# --------------------------------------------------------------------------------------------

STATIC = [("AlphaBlendModeTest", "glTF-Binary"), ("AnimatedMorphCube", "glTF"), ("Box", "glTF"),
          ("Box", "glTF-Binary"), ("Box", "glTF-Embedded"), ("Box With Spaces", "glTF"),
          ("BoxAnimated", "glTF"), ("BoxTextured", "glTF"), ("BoxVertexColors", "glTF"),
          ("Cameras", "glTF"), ("EmissiveStrengthTest", "glTF"), ("InterpolationTest", "glTF"),
          ("MeshPrimitiveModes", "glTF"), ("MetalRoughSpheresNoTextures", "glTF-Binary"),
          ("MultipleScenes", "glTF"), ("RiggedSimple", "glTF"), ("SimpleInstancing", "glTF"),
          ("SimpleMorph", "glTF"), ("SimpleSkin", "glTF"), ("SimpleSparseAccessor", "glTF"),
          ("TextureCoordinateTest", "glTF"), ("TextureSettingsTest", "glTF"),
          ("TextureTransformTest", "glTF"), ("Triangle", "glTF"), ("TriangleWithoutIndices", "glTF"),
          ("UnlitTest", "glTF")]


def test_every_sample_model_is_in_the_silhouette_list():
    """Every sample folder (Box: its three forms; others: the glTF form) is in STATIC."""
    root = shared_assets() / "gltf-khronos-samples"
    require(root.is_dir(), f"Khronos samples missing: {root}")
    found = set()
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        variants = sorted(v.name for v in folder.iterdir() if v.name.startswith("glTF") and v.is_dir())
        assert variants, f"{folder.name}: no glTF variant"
        if folder.name == "Box":
            found |= {(folder.name, v) for v in variants}
        else:
            found.add((folder.name, "glTF" if "glTF" in variants else variants[0]))
    assert found == set(STATIC)


def point_line_geometry(g: cg.Gltf, scene: int | None = None):
    """World-space points (P, 3) and segments (S, 2, 3) of the scene's POINTS (0), LINES (1),
    LINE_LOOP (2) and LINE_STRIP (3) primitives, by the spec's topology, per node and mode:
    ``{(node, mode): (points, segments)}``."""
    out = {}
    for index, m in cg.world_matrices(g, scene).items():
        node = g.nodes[index]
        if "mesh" not in node:
            continue
        for prim in g.meshes[node["mesh"]]["primitives"]:
            mode = prim.get("mode", 4)
            if mode not in (0, 1, 2, 3):
                continue
            pos = apply(m, g.accessor(prim["attributes"]["POSITION"]))
            idx = g.accessor(prim["indices"]) if "indices" in prim else np.arange(len(pos))
            if mode == 0:
                pairs = np.zeros((0, 2), np.int64)
            elif mode == 1:
                pairs = idx[: len(idx) // 2 * 2].reshape(-1, 2)
            elif mode == 2:
                pairs = np.stack([idx, np.roll(idx, -1)], axis=1)
            else:
                pairs = np.stack([idx[:-1], idx[1:]], axis=1)
            out[(index, mode)] = (pos[idx], pos[pairs])
    return out


def point_line_pixels(g: cg.Gltf, view: View, radius: int = 2) -> np.ndarray:
    """Pixels within ``radius`` of the projected points and line segments."""
    mask = np.zeros((view.height, view.width), bool)
    for points, segments in point_line_geometry(g).values():
        s = np.linspace(0, 1, 400)[:, None, None]
        along = (segments[None, :, 0] * (1 - s) + segments[None, :, 1] * s).reshape(-1, 3)
        for p in view.pixels(np.concatenate([points, along])):
            c, r = int(np.floor(p[0])), int(np.floor(p[1]))
            if 0 <= r < view.height and 0 <= c < view.width:
                mask[r, c] = True
    return dilate(mask, radius)


@pytest.mark.parametrize("model, variant", STATIC, ids=[f"{m}-{v}" for m, v in STATIC])
def test_silhouette_at_rest(draw, model, variant):
    """The file's default scene at rest (no clip) covers the reference's pixels."""
    path = sample_path(model, variant)
    g = cg.read(path)
    tris = cg.scene_triangles(g)
    assert len(tris), f"{model}: no triangles"
    view = View.around(tris)
    pixels = draw(model_scene(path, view))
    # MeshPrimitiveModes: points and lines are 1-2 px wide; the triangles are compared, and the
    # pixels at the points and lines may be lit either way (they are checked on their own below)
    allowed = point_line_pixels(g, view) if point_line_geometry(g) else None
    assert_silhouette(pixels, view.silhouette(tris), f"{model}/{variant}", allowed)


# --------------------------------------------------------------------------------------------
# 2. Clips: animated, skinned and morphed models at several clip times
# --------------------------------------------------------------------------------------------

INTERPOLATIONS = ["Step Scale", "Linear Scale", "CubicSpline Scale", "Step Rotation",
                  "CubicSpline Rotation", "Linear Rotation", "Step Translation",
                  "CubicSpline Translation", "Linear Translation"]
ANIMATED = ([("BoxAnimated", 0), ("SimpleSkin", 0), ("RiggedSimple", 0), ("AnimatedMorphCube", 0),
             ("SimpleMorph", 0)] + [("InterpolationTest", name) for name in INTERPOLATIONS]
            + [("arm", "Wave"), ("arm", "Bend")])
#: at 10 fps: 0.3, 0.5, 0.7, 1.2 s (between keys), 1.9 and 3.3 s (past a short clip's end: wrapped)
FRAMES = (3, 5, 7, 12, 19, 33)


def animation_index(g: cg.Gltf, clip) -> int:
    return clip if isinstance(clip, int) else [a.get("name") for a in g.animations].index(clip)


def moving_view(g: cg.Gltf, anim: int, clip_times) -> View:
    """A view of the triangles the clip moves (at rest and at the times), so that a cube
    among many (InterpolationTest) fills the picture."""
    rest = cg.scene_triangles(g)
    poses = [cg.scene_triangles(g, t=t, animation=anim) for t in clip_times]
    moving = np.zeros(len(rest), bool)
    for p in poses:
        moving |= np.abs(p - rest).max(axis=(1, 2)) > 1e-6
    if not moving.any():
        return View.around(rest)
    return View.around(np.concatenate([rest[moving]] + [p[moving] for p in poses]))


def clip_scene(path, view: View, frames: int = 40, **obj) -> dict:
    scene = model_scene(path, view, **obj)
    scene["animation"] = {"fps": FPS, "frames": frames}
    return scene


@pytest.mark.parametrize("model, clip", ANIMATED, ids=[f"{m}-{c}" for m, c in ANIMATED])
def test_clip_silhouettes(draw, model, clip):
    """``clip:`` on the scene clock: frame k shows clip time ``k / fps`` wrapped at the clip's end."""
    path = model_path(model)
    g = cg.read(path)
    anim = animation_index(g, clip)
    duration = cg.animation_duration(g, anim)
    clip_times = [cg.clip_time(k / FPS, duration, loop=True) for k in FRAMES]
    view = moving_view(g, anim, clip_times)
    scene = clip_scene(path, view, clip=clip)
    rest = view.silhouette(cg.scene_triangles(g))
    poses = []
    for k, t in zip(FRAMES, clip_times):
        expected = view.silhouette(cg.scene_triangles(g, t=t, animation=anim))
        assert_silhouette(draw(scene, frame=k), expected,
                          f"{model} clip {clip!r} frame {k} (clip time {t:.4f} of {duration:.4f})")
        poses.append(expected)
    # the frames exercise the clip: several poses, most of them away from the rest pose
    assert sum(int((p ^ rest).sum()) > 30 for p in poses) >= 2, "the chosen frames barely move"
    assert len({p.tobytes() for p in poses}) >= 2, "the chosen frames show a single pose"


def object_matrix(position, rotation, scale) -> np.ndarray:
    """A scene object's model matrix: T * Rz * Ry * Rx * S (CONTRACT.md, Euler degrees)."""
    rx, ry, rz = np.radians(rotation)
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    m = np.eye(4)
    m[:3, :3] = (np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]) @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
                 @ np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]]) @ np.diag(scale))
    m[:3, 3] = position
    return m


TRANSFORMED = [("Box", None, 0), ("SimpleSkin", None, 0), ("SimpleInstancing", None, 0),
               ("AnimatedMorphCube", 0, 12), ("RiggedSimple", 0, 7), ("arm", "Wave", 5)]


@pytest.mark.parametrize("model, clip, frame", TRANSFORMED, ids=[m for m, _, _ in TRANSFORMED])
def test_object_transform_applies_on_top_of_the_file(draw, model, clip, frame):
    """The object's position, rotation, scale apply on top of the file's nodes, skins, morphs, instances."""
    path = model_path(model)
    g = cg.read(path)
    if clip is None:
        tris = cg.scene_triangles(g)
    else:
        anim = animation_index(g, clip)
        tris = cg.scene_triangles(g, t=cg.clip_time(frame / FPS, cg.animation_duration(g, anim)), animation=anim)
    size = float(np.ptp(tris.reshape(-1, 3), axis=0).max())
    position, rotation, scale = [0.3 * size, -0.2 * size, 0.1 * size], [20, 35, -15], [1.2, 0.8, 1.0]
    m = object_matrix(position, rotation, scale)
    moved = apply(m, tris.reshape(-1, 3)).reshape(tris.shape)
    view = View.around(moved)
    obj = {"position": position, "rotation": rotation, "scale": scale}
    if clip is None:
        pixels = draw(model_scene(path, view, **obj))
    else:
        pixels = draw(clip_scene(path, view, clip=clip, **obj), frame=frame)
    assert int((view.silhouette(moved) ^ view.silhouette(tris)).sum()) > 200, "the transform should show"
    assert_silhouette(pixels, view.silhouette(moved), f"{model} moved, turned and scaled")


def test_clip_loop_false_holds_the_last_pose(draw):
    """``clip_loop: false``: past the clip's end the last pose holds (looping wraps instead)."""
    path = sample_path("BoxAnimated")
    g = cg.read(path)
    duration = cg.animation_duration(g, 0)                 # 3.708 s: frames 38, 39, 55 lie past it
    view = moving_view(g, 0, [0.5, 1.5, 2.5, duration])
    held = clip_scene(path, view, frames=60, clip=0, clip_loop=False)
    looped = clip_scene(path, view, frames=60, clip=0)
    last = view.silhouette(cg.scene_triangles(g, t=duration, animation=0))
    frames = [draw(held, frame=k, name="held.yaml") for k in (38, 39, 55)]
    for k, pixels in zip((38, 39, 55), frames):
        assert cg.clip_time(k / FPS, duration, loop=False) == duration
        assert_silhouette(pixels, last, f"clip_loop: false, frame {k}")
        assert np.array_equal(pixels, frames[0]), f"clip_loop: false, frame {k} moved after the clip's end"
    wrapped_t = cg.clip_time(5.5, duration, loop=True)
    wrapped = view.silhouette(cg.scene_triangles(g, t=wrapped_t, animation=0))
    assert int((wrapped ^ last).sum()) > 100, "the test needs a looped pose unlike the last one"
    assert_silhouette(draw(looped, frame=55, name="looped.yaml"), wrapped, "clip_loop: true, frame 55")
    # before the end the two agree
    assert np.array_equal(draw(held, frame=12, name="held.yaml"), draw(looped, frame=12, name="looped.yaml"))


def test_clip_speed_scales_the_clip_time(draw):
    """``clip_speed: 2`` at frame k is ``clip_speed: 1`` at frame 2k."""
    g = cg.read(ARM)
    anim = animation_index(g, "Wave")
    duration = cg.animation_duration(g, anim)
    view = moving_view(g, anim, [0.3, 0.6, 1.2, 1.6])
    normal = clip_scene(ARM, view, clip="Wave")
    fast = clip_scene(ARM, view, clip="Wave", clip_speed=2)
    for k in (3, 8):
        a = draw(fast, frame=k, name="fast.yaml")
        b = draw(normal, frame=2 * k, name="normal.yaml")
        assert np.array_equal(a, b), f"clip_speed 2 at frame {k} != clip_speed 1 at frame {2 * k}"
        assert not np.array_equal(a, draw(normal, frame=k, name="normal.yaml")), "speed changed nothing"
        t = cg.clip_time(2 * k / FPS, duration)
        assert_silhouette(a, view.silhouette(cg.scene_triangles(g, t=t, animation=anim)),
                          f"clip_speed 2, frame {k} (clip time {t})")


def test_clip_start_offsets_the_clip_time(draw):
    """``clip_start`` is added to the clip time (with the speed, wrapping, and in a still)."""
    g = cg.read(ARM)
    anim = animation_index(g, "Wave")
    duration = cg.animation_duration(g, anim)
    view = moving_view(g, anim, [0.3, 0.7, 1.0, 1.7])
    normal = clip_scene(ARM, view, clip="Wave")
    started = clip_scene(ARM, view, clip="Wave", clip_start=0.4)
    a = draw(started, frame=3, name="started.yaml")
    assert np.array_equal(a, draw(normal, frame=7, name="normal.yaml")), "clip_start 0.4 at 0.3 s != 0.7 s"
    assert_silhouette(a, view.silhouette(cg.scene_triangles(g, t=0.7, animation=anim)), "clip_start 0.4, frame 3")
    # start and speed together: clip time = 0.4 + 2 * 0.3 = 1.0
    both = clip_scene(ARM, view, clip="Wave", clip_start=0.4, clip_speed=2)
    assert np.array_equal(draw(both, frame=3, name="both.yaml"), draw(normal, frame=10, name="normal.yaml"))
    # past the end it wraps: 0.4 + 1.3 = 1.7; 0.4 + 3.3 = 3.7 -> 1.7
    assert np.array_equal(draw(started, frame=33, name="started.yaml"), draw(normal, frame=17, name="normal.yaml"))
    assert cg.clip_time(0.4 + 3.3, duration) == pytest.approx(1.7)
    # a still (no animation:) shows clip time clip_start
    still = model_scene(ARM, view, clip="Wave", clip_start=1.7)
    pixels = draw(still, name="still.yaml")
    assert_silhouette(pixels, view.silhouette(cg.scene_triangles(g, t=1.7, animation=anim)), "still at clip_start 1.7")
    assert np.array_equal(pixels, draw(normal, frame=17, name="normal.yaml"))


def test_frame_alone_equals_the_frame_of_a_sequence(draw):
    """A frame's bytes do not depend on the frames rendered before it."""
    g = cg.read(ARM)
    view = moving_view(g, animation_index(g, "Wave"), [0.2, 0.7, 1.1])
    scene = clip_scene(ARM, view, clip="Wave")
    alone = draw(scene, frame=7, name="alone.yaml")
    forward = [draw(scene, frame=k, name="forward.yaml") for k in range(10)]
    backward = {k: draw(scene, frame=k, name="backward.yaml") for k in range(9, 4, -1)}
    again = draw(scene, frame=7, name="alone.yaml")
    assert not np.array_equal(forward[6], forward[7]), "frames 6 and 7 are alike: the clip does not play"
    assert np.array_equal(alone, forward[7]), "frame 7 alone != frame 7 after frames 0..6"
    assert np.array_equal(alone, backward[7]), "frame 7 alone != frame 7 after frames 9, 8"
    assert np.array_equal(alone, again), "frame 7 changed on a second render"


# --------------------------------------------------------------------------------------------
# 3. The rules each sample model targets
# --------------------------------------------------------------------------------------------

def test_texture_coordinate_origin_is_the_image_top_left(draw):
    """TextureCoordinateTest: uv (0, 0) is the image's top-left corner."""
    path = sample_path("TextureCoordinateTest")
    g = cg.read(path)
    # the whole model, face on: the quad whose texture says "Top Left" sits at the top left
    whole = View.facing((0, 0, 0), 1.4, width=W, height=W)
    pixels = draw(model_scene(path, whole, material=None), name="whole.yaml").astype(np.float64)
    quads = {"TopLeftObj": (0.8, 0.8, 0.0), "TopRightObj": (0.8, 0.08, 0.0),
             "BottomLeftObj": (0.0, 0.16, 0.8), "BottomRightObj": (0.0, 0.8, 0.0)}
    for name, colour in quads.items():
        node = node_named(g, name)
        mat = g.doc["materials"][primitive(g, node)["material"]]
        assert mat["pbrMetallicRoughness"]["baseColorFactor"][:3] == pytest.approx(colour)
    for name, (rows, cols) in {"TopLeftObj": (slice(0, W // 2), slice(0, W // 2)),
                               "BottomRightObj": (slice(W // 2, W), slice(W // 2, W))}.items():
        region = pixels[rows, cols][lit(pixels[rows, cols])]
        factor = np.array(quads[name])
        # the quad's brightest pixels are its colour (times a white texel)
        bright = region[region.sum(axis=1) >= np.percentile(region.sum(axis=1), 60)]
        assert np.abs(np.median(bright, axis=0) - srgb(factor)).max() < 8, name
    # the Top Left quad up close: its texture pattern (the checker corner, the "Top Left"
    # label) is the image's top-left part, as uv (0, 0) = the image's top-left corner says
    node = node_named(g, "TopLeftObj")
    pos = world_attribute(g, node)
    uv = world_attribute(g, node, "TEXCOORD_0")
    assert uv.max(axis=0) == pytest.approx([0.4, 0.4], abs=1e-3) and uv.min() == pytest.approx(0, abs=1e-3)
    centre = (pos.min(0) + pos.max(0)) / 2
    view = View.facing(centre, 0.6, width=320, height=240)
    pixels = draw(model_scene(path, view, material=None), name="topleft.yaml").astype(np.float64)
    world = view.on_plane(centre, (0, 0, 1))
    quad_uv = uv_map(pos, uv)(world[..., :2])
    inside = np.all((quad_uv > 0.01) & (quad_uv < 0.39), axis=-1)
    image = image_of(g, mat_texture(g, node))
    factor = np.asarray(quads["TopLeftObj"])

    def reading(u, v) -> np.ndarray:                       # the unlit colour of texels at (u, v)
        return srgb(factor * linear(texel(image, np.stack([u, v], -1)))).mean(axis=-1)[inside]

    u, v = quad_uv[..., 0], quad_uv[..., 1]
    drawn = pixels.mean(axis=-1)[inside]
    corr = {name: float(np.corrcoef(drawn, reading(*uv))[0, 1])
            for name, uv in {"top-left origin": (u, v), "bottom-left origin": (u, 1 - v),
                             "u mirrored": (1 - u, v), "both": (1 - u, 1 - v)}.items()}
    best = max(corr, key=corr.get)
    assert best == "top-left origin" and corr[best] > 0.85, f"the Top Left quad's pattern correlates {corr}"
    assert all(c < corr[best] - 0.05 for k, c in corr.items() if k != best), f"readings too alike: {corr}"


def test_texture_settings_test_column_matches_sample_pass(draw):
    """TextureSettingsTest: each row's Test box looks like its Sample pass box (doubleSided, wrap modes)."""
    path = sample_path("TextureSettingsTest")
    g = cg.read(path)
    rows = ["SingleSidedMesh", "DoubleSidedMesh", "TextureClampMeshS", "TextureClampMeshT",
            "TextureRepeatMeshS", "TextureRepeatMeshT", "TextureMirrorMeshS", "TextureMirrorMeshT"]
    nodes = {g.meshes[n["mesh"]]["name"]: i for i, n in enumerate(g.nodes) if "mesh" in n}
    view = View.facing((1.53, -1.09, 0), 4.3, width=240, height=480)
    pixels = draw(model_scene(path, view, material=None)).astype(np.float64)
    s = np.linspace(0.08, 0.92, 20)
    rel = np.stack(np.meshgrid(s, s), -1).reshape(-1, 2)
    results = {}
    for name in rows:
        pos = world_attribute(g, nodes[name])
        flat = pos[np.abs(pos[:, 2]) < 1e-3]
        samples = []
        for column in (flat[flat[:, 0] < 1.5], flat[flat[:, 0] > 1.5]):   # "Test", "Sample pass"
            lo, hi = column.min(0), column.max(0)
            pts = np.column_stack([lo[0] + rel[:, 0] * (hi[0] - lo[0]), lo[1] + rel[:, 1] * (hi[1] - lo[1]),
                                   np.zeros(len(rel))])
            px = np.floor(view.pixels(pts)).astype(int)
            samples.append(pixels[px[:, 1], px[:, 0]])
        test, sample = samples
        red = lambda c: (c[:, 0] > 120) & (c[:, 1] < 100)           # noqa: E731
        green = lambda c: (c[:, 1] > 120) & (c[:, 0] < 100)         # noqa: E731
        results[name] = (red(test).mean(), red(sample).mean(), green(test).mean(), green(sample).mean(),
                         float(np.abs(test - sample).mean()))
    bad = {k: v for k, v in results.items()
           if v[0] > 0.01 or v[1] > 0.01 or abs(v[2] - v[3]) > 0.06 or v[4] > 25 or v[3] < 0.15}
    assert not bad, ("rows whose Test column differs from Sample pass "
                     "(red test, red sample, green test, green sample, mean |diff|): "
                     + ", ".join(f"{k}: ({', '.join(f'{x:.2f}' for x in v)})" for k, v in bad.items()))


def test_simple_sparse_accessor_draws_the_substituted_peaks(draw):
    """SimpleSparseAccessor: the sparse-substituted vertices (the peaks) are drawn."""
    path = sample_path("SimpleSparseAccessor")
    g = cg.read(path)
    tris = cg.scene_triangles(g)
    dense_doc = copy.deepcopy(g.doc)
    for acc in dense_doc["accessors"]:
        acc.pop("sparse", None)
    flat = cg.scene_triangles(cg.Gltf(dense_doc, g.buffers, g.path))
    view = View.around(tris)
    expected = view.silhouette(tris)
    peaks = expected & ~view.silhouette(flat) & ~outline(expected)
    assert peaks.sum() > 100, "the sparse substitution should raise peaks above the flat grid"
    pixels = draw(model_scene(path, view))
    missing = peaks & ~lit(pixels)
    assert not missing.any(), f"{int(missing.sum())} of {int(peaks.sum())} peak pixels are not drawn"
    assert_silhouette(pixels, expected, "SimpleSparseAccessor")


def test_mesh_primitive_modes(draw):
    """MeshPrimitiveModes: points and lines drawn at the reference's places, loops closed, strips and fans filled."""
    path = sample_path("MeshPrimitiveModes")
    g = cg.read(path)
    view = View.facing((0, 0, 0), 4.4, width=320, height=240)
    pixels = draw(model_scene(path, view))
    drawn = lit(pixels)
    geometry = point_line_geometry(g)
    assert sorted(mode for _, mode in geometry) == [0, 1, 2, 3]

    def near(p) -> bool:                      # a lit pixel within 1 px of the point's pixel
        c, r = np.floor(view.pixels(p)).astype(int)
        return bool(drawn[max(r - 1, 0):r + 2, max(c - 1, 0):c + 2].any())

    for (node, mode), (points, segments) in geometry.items():
        for p in points:
            assert near(p), f"node {node} mode {mode}: nothing drawn at vertex {p.round(2).tolist()}"
        for a, b in segments:
            for s in (0.25, 0.5, 0.75):
                assert near(a + s * (b - a)), f"node {node} mode {mode}: segment {a.round(2)}-{b.round(2)} missing"
    # LINE_LOOP closes the loop, LINE_STRIP does not
    loop_pts = next(v[0] for k, v in geometry.items() if k[1] == 2)
    strip_pts = next(v[0] for k, v in geometry.items() if k[1] == 3)
    assert near((loop_pts[-1] + loop_pts[0]) / 2), "LINE_LOOP: the closing segment is missing"
    assert not near((strip_pts[-1] + strip_pts[0]) / 2), "LINE_STRIP: drawn as a loop"
    # POINTS are small, and point_size makes them larger
    big = lit(draw(model_scene(path, view, point_size=7), name="big.yaml"))
    points = geometry[next(k for k in geometry if k[1] == 0)][0]
    for p in points:
        c, r = np.floor(view.pixels(p)).astype(int)
        small_n = drawn[r - 4:r + 5, c - 4:c + 5].sum()
        big_n = big[r - 4:r + 5, c - 4:c + 5].sum()
        assert 1 <= small_n <= 9 and big_n >= 25, f"point {p.round(2).tolist()}: {small_n} px, {big_n} px at size 7"
    # strips and fans fill their hexagons like the TRIANGLES one
    tris = cg.scene_triangles(g)
    assert_silhouette(pixels, view.silhouette(tris), "MeshPrimitiveModes triangles", point_line_pixels(g, view))
    for mode in (4, 5, 6):
        node = next(i for i, n in enumerate(g.nodes) if primitive(g, i).get("mode", 4) == mode)
        centre = apply(cg.world_matrices(g)[node], np.zeros(3)) + [0.3, 0.1, 0]
        assert near(centre), f"mode {mode}: the hexagon is not filled"


def test_multiple_scenes(draw):
    """MultipleScenes: the file's default scene (1) and ``gltf_scene: 0`` are the reference's two scenes."""
    path = sample_path("MultipleScenes")
    g = cg.read(path)
    assert g.doc["scene"] == 1 and len(g.scenes) == 2
    default, first = cg.scene_triangles(g), cg.scene_triangles(g, scene=0)
    view = View.around(np.concatenate([default, first]))
    a, b = view.silhouette(default), view.silhouette(first)
    assert int((a ^ b).sum()) > 500, "the two scenes should look different"
    pixels = draw(model_scene(path, view), name="default.yaml")
    assert_silhouette(pixels, a, "MultipleScenes, the file's default scene (1: the square)")
    assert_silhouette(draw(model_scene(path, view, gltf_scene=0), name="scene0.yaml"), b,
                      "MultipleScenes, gltf_scene: 0 (the triangle)")
    assert np.array_equal(draw(model_scene(path, view, gltf_scene=1), name="scene1.yaml"), pixels), \
        "gltf_scene: 1 != the default"


def test_cameras(draw):
    """Cameras: the file's two cameras, and the model through a scene orthographic camera and through them."""
    path = sample_path("Cameras")
    g = cg.read(path)
    cams = g.doc["cameras"]
    assert [c["type"] for c in cams] == ["perspective", "orthographic"]
    holders = {n["camera"]: i for i, n in enumerate(g.nodes) if "camera" in n}
    assert sorted(holders) == [0, 1]
    tris = cg.scene_triangles(g)
    # a scene orthographic camera on the file
    view = View.around(tris)
    half = 0.75
    ortho = dict(view.camera(), type="orthographic", ortho_height=2 * half)
    ortho.pop("fov")
    scene = model_scene(path, view)
    scene["camera"] = ortho
    proj = cg.orthographic(half * W / H, half, view.near, view.far)
    expected = facing_silhouette(tris, view.view, proj, W, H)
    assert_silhouette(draw(scene), expected, "Cameras through a scene orthographic camera")
    # and through the file's own cameras (named <object>/<index>), square output = aspectRatio 1
    for index, cam in enumerate(cams):
        scene = model_scene(path, view)
        scene["output"].update(width=120, height=120)
        scene["camera"] = {"use": f"model/{index}"}
        eye = np.linalg.inv(cg.world_matrices(g)[holders[index]])
        if cam["type"] == "perspective":
            p = cam["perspective"]
            assert p["aspectRatio"] == 1.0
            proj = cg.perspective(np.degrees(p["yfov"]), 1.0, p["znear"], p["zfar"])
        else:
            o = cam["orthographic"]
            proj = cg.orthographic(o["xmag"], o["ymag"], o["znear"], o["zfar"])
        expected = facing_silhouette(tris, eye, proj, 120, 120)
        assert_silhouette(draw(scene, name=f"cam{index}.yaml"), expected,
                          f"Cameras through model/{index} ({cam['type']})")


def object_interiors(g: cg.Gltf, view: View, roots: list[int], margin: int = 2) -> dict[int, np.ndarray]:
    """Each root node's reference mask, eroded by ``margin`` and clear of the others'."""
    masks = {r: view.silhouette(cg.scene_triangles(sub_scene(g, [r]))) for r in roots}
    out = {}
    for r, m in masks.items():
        others = np.zeros_like(m)
        for o, mo in masks.items():
            if o != r:
                others |= mo
        out[r] = erode(m, margin) & ~dilate(others, margin)
        assert out[r].sum() > 100, f"node {r}: too small in the view"
    return out


def test_unlit_material_is_one_flat_colour(draw):
    """UnlitTest: KHR_materials_unlit surfaces show their base colour, flat, in a non-uniform environment."""
    path = sample_path("UnlitTest")
    g = cg.read(path)
    roots = g.scenes[0]["nodes"]
    view = View.around(cg.scene_triangles(g), direction=np.array([0.5, 0.6, 0.62]) / np.linalg.norm([0.5, 0.6, 0.62]))
    scene = model_scene(path, view, material=None, shading=None)
    scene["environment"] = {"source": str(STUDIO_HDR), "intensity": 1.0}
    pixels = draw(scene).astype(np.float64)
    lit_scene = copy.deepcopy(scene)
    lit_scene["objects"][0]["shading"] = "blinn"        # the same environment does shade a lit surface
    shaded = draw(lit_scene, name="shaded.yaml").astype(np.float64)
    for node, interior in object_interiors(g, view, roots).items():
        mat = g.doc["materials"][primitive(g, node)["material"]]
        assert "KHR_materials_unlit" in mat["extensions"]
        want = srgb(mat["pbrMetallicRoughness"]["baseColorFactor"][:3])
        got = pixels[interior]
        name = g.nodes[node]["name"]
        assert got.std(axis=0).max() < 1.0, f"{name}: not flat, std {got.std(axis=0).round(2)}"
        assert np.abs(got.mean(axis=0) - want).max() <= 2.0, f"{name}: {got.mean(axis=0).round(1)} != {want.round(1)}"
        assert shaded[interior].std(axis=0).max() > 3.0, f"{name}: the environment is too uniform to test"


def test_emissive_strength_brightens_left_to_right(draw):
    """EmissiveStrengthTest: emissive x emissiveStrength, so brighter left to right (tone mapping none)."""
    path = sample_path("EmissiveStrengthTest")
    g = cg.read(path)
    cubes = sorted((i for i, n in enumerate(g.nodes) if n.get("name", "").startswith("Cube")),
                   key=lambda i: g.nodes[i].get("translation", [0, 0, 0])[0])
    # the cubes' front faces (+Z, toward the camera): the grid's dividers hide their sides
    view = View.facing((0, 0, 0), 3.6, width=240, height=120)
    scene = model_scene(path, view, material=None, shading=None)
    scene["output"]["tone_mapping"] = "none"
    pixels = draw(scene).astype(np.float64)
    means, strengths = [], []
    for node in cubes:
        tris = node_triangles(g, node)
        normal = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        front = tris[normal[:, 2] > 0.9 * np.linalg.norm(normal, axis=1)]
        interior = erode(view.silhouette(front), 2)
        assert interior.sum() > 100, f"{g.nodes[node]['name']}: too small in the view"
        mat = g.doc["materials"][primitive(g, node)["material"]]
        strength = mat.get("extensions", {}).get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0)
        want = srgb(np.asarray(mat["emissiveFactor"]) * strength)
        got = pixels[interior].mean(axis=0)
        name = g.nodes[node]["name"]
        assert np.abs(got - want).max() <= 3.0, f"{name} (x{strength}): {got.round(1)} != {want.round(1)}"
        assert pixels[interior].std(axis=0).max() < 1.0, f"{name}: not uniform"
        means.append(float(got @ [0.2126, 0.7152, 0.0722]))
        strengths.append(strength)
    assert strengths == sorted(strengths) and len(set(strengths)) == 5
    assert all(b > a + 1 for a, b in itertools.pairwise(means)), f"not brighter left to right: {np.round(means, 1)}"


def khr_transform(uv: np.ndarray, ext: dict) -> np.ndarray:
    """KHR_texture_transform: uv' = T(offset) R(rotation) S(scale) uv, the spec's matrices."""
    ox, oy = ext.get("offset", (0.0, 0.0))
    r = ext.get("rotation", 0.0)
    sx, sy = ext.get("scale", (1.0, 1.0))
    u, v = uv[..., 0] * sx, uv[..., 1] * sy
    c, s = np.cos(r), np.sin(r)
    return np.stack([c * u + s * v + ox, -s * u + c * v + oy], axis=-1)


def test_texture_transform(draw):
    """TextureTransformTest: KHR_texture_transform offset, rotation, scale; the arrows point at the green markers."""
    path = sample_path("TextureTransformTest")
    g = cg.read(path)
    view = View.facing((0, 0, 0), 1.15, width=320, height=240)
    background = (0.0, 0.0, 1.0)
    pixels = draw(model_scene(path, view, material=None, background=background)).astype(np.float64)
    world = view.on_plane((0, 0, 0), (0, 0, 1))
    markers = [i for i, n in enumerate(g.nodes) if " - " in n.get("name", "")]
    covered = dilate(np.any([view.silhouette(node_triangles(g, i)) for i in markers], axis=0), 2)
    quads = ["Offset U", "Offset V", "Offset UV", "Rotation", "Scale", "All"]
    for name in quads:
        node = node_named(g, name)
        mat = g.doc["materials"][primitive(g, node)["material"]]
        info = mat["pbrMetallicRoughness"]["baseColorTexture"]
        ext = info["extensions"]["KHR_texture_transform"]
        image = image_of(g, info["index"])
        pos = world_attribute(g, node)
        uv = uv_map(pos, world_attribute(g, node, "TEXCOORD_0"))(world[..., :2])
        lo, hi = pos.min(0), pos.max(0)
        inside = (np.all((world[..., :2] > lo[:2] + 0.03) & (world[..., :2] < hi[:2] - 0.03), axis=-1)
                  & ~covered)
        want = texel(image, np.clip(khr_transform(uv, ext), 0, 1))
        plain = texel(image, np.clip(uv, 0, 1))
        wrong = (off_by(pixels, want) > 48)[inside].mean()
        untransformed = (off_by(pixels, plain) > 48)[inside].mean()
        assert wrong < 0.005, f"{name}: {wrong:.1%} of the quad differs from the transformed texture"
        assert untransformed > 0.015, f"{name}: the untransformed texture would pass too"
    # the top row shows the U, V, UV tiles (green, blue, cyan), never the yellow "not supported" one
    for name, hue in (("Offset U", (0, 1, 0)), ("Offset V", (0, 0, 1)), ("Offset UV", (0, 1, 1))):
        pos = world_attribute(g, node_named(g, name))
        lo, hi = pos.min(0), pos.max(0)
        inside = np.all((world[..., :2] > lo[:2] + 0.05) & (world[..., :2] < hi[:2] - 0.05), axis=-1)
        colour = pixels[inside]
        coloured = colour[colour.min(axis=1) < 200]          # not the tick and letters (white)
        mean = coloured.mean(axis=0) / 255
        assert np.all((mean > 0.4) == np.array(hue, bool)), f"{name}: mean colour {mean.round(2)}"
        yellow = (colour[:, 0] > 150) & (colour[:, 1] > 150) & (colour[:, 2] < 100)
        assert yellow.mean() < 0.01, f"{name}: shows the yellow (offset not applied) tile"
    # the arrows point at the green markers: the arrow's black tip reaches the green marker,
    # not the yellow (not applied) or red (applied the wrong way) one
    black = pixels.max(axis=-1) < 60
    rows, cols = np.nonzero(black)

    def gap(marker: str) -> float:
        node = node_named(g, marker)
        c = view.pixels(apply(cg.world_matrices(g)[node], np.zeros(3)))
        return float(np.hypot(cols + 0.5 - c[0], rows + 0.5 - c[1]).min())

    size = view.height / (2 * 1.15)                         # pixels per world unit
    for quad, others in (("Rotation", ("Rotation - Not Supported", "Rotation - Error")),
                         ("Scale", ("Scale - Not Supported",)), ("All", ())):
        green = gap(f"{quad} - Correct")
        assert green < 0.25 * size, f"{quad}: the arrow tip is {green:.1f} px from the green marker"
        for other in others:
            assert gap(other) > green + 0.1 * size, f"{quad}: the arrow points at {other!r}, not the green marker"


def test_simple_instancing_expands_every_instance(draw):
    """SimpleInstancing: all 125 EXT_mesh_gpu_instancing instances are drawn."""
    path = sample_path("SimpleInstancing")
    g = cg.read(path)
    instances = cg.instance_matrices(g, 0)
    assert instances is not None and len(instances) == 125
    tris = cg.scene_triangles(g)
    doc = copy.deepcopy(g.doc)
    doc["nodes"][0].pop("extensions")
    single = cg.scene_triangles(cg.Gltf(doc, g.buffers, g.path))
    assert len(tris) == 125 * len(single)
    view = View.around(tris, direction=np.array([-0.5, 0.45, 0.74]) / np.linalg.norm([-0.5, 0.45, 0.74]))
    expected = view.silhouette(tris)
    assert int((expected ^ view.silhouette(single)).sum()) > 2000
    assert_silhouette(draw(model_scene(path, view)), expected, "SimpleInstancing (125 instances)")


def test_alpha_blend_modes(draw, tmp_path):
    """AlphaBlendModeTest: OPAQUE ignores alpha, BLEND mixes with what is behind, MASK keeps or drops each pixel."""
    src = sample_path("AlphaBlendModeTest", "glTF-Binary")
    g = cg.read(src)
    names = ["TestOpaque", "TestBlend", "TestCutoff25", "TestCutoffDefault", "TestCutoff75"]
    roots = [node_named(g, n) for n in names]
    modes = [g.doc["materials"][primitive(g, r)["material"]].get("alphaMode", "OPAQUE") for r in roots]
    assert modes == ["OPAQUE", "BLEND", "MASK", "MASK", "MASK"]
    # the test quads alone (the file minus its "bed" backdrop), so the background is behind them:
    # a .gltf beside the GLB's binary chunk, in tmp_path
    (tmp_path / "alpha.bin").write_bytes(g.buffers[0])
    doc = copy.deepcopy(g.doc)
    doc["buffers"] = [{"byteLength": len(g.buffers[0]), "uri": "alpha.bin"}]
    doc["scenes"], doc["scene"] = [{"nodes": roots}], 0
    path = tmp_path / "AlphaQuads.gltf"
    path.write_text(json.dumps(doc), encoding="utf-8")
    quads = cg.read(path)
    view = View.facing((0, 1.035, 0), 1.05, width=400, height=150)
    blue = draw(model_scene(path, view, material=None, background=(0, 0, 1)), name="blue.yaml").astype(np.float64)
    red = draw(model_scene(path, view, material=None, background=(1, 0, 0)), name="red.yaml").astype(np.float64)
    inner = object_interiors(quads, view, roots)
    same = np.abs(blue - red).max(axis=-1) <= 1
    is_bg = (np.abs(blue - [0, 0, 255]).max(axis=-1) <= 1) & (np.abs(red - [255, 0, 0]).max(axis=-1) <= 1)
    opaque, blend = inner[roots[0]], inner[roots[1]]
    assert same[opaque].all(), f"OPAQUE: the background shows through {int((~same & opaque).sum())} pixels"
    # BLEND: out = a C + (1 - a) bg in linear light: blue - red backgrounds give (1 - a) in B and -(1 - a) in R
    d = linear(blue) - linear(red)
    k = d[..., 2][blend]
    assert np.abs(d[..., 2] + d[..., 0])[blend].max() < 0.03 and np.abs(d[..., 1])[blend].max() < 0.02
    assert ((k > 0.1) & (k < 0.9)).mean() > 0.2, "BLEND: too few pixels mix with the background"
    assert (k > 0.02).mean() > 0.3, "BLEND: the background does not show through"
    discarded = []
    for r, name in zip(roots[2:], names[2:]):
        m = inner[r]
        mixed = m & ~same & ~is_bg
        assert not mixed.any(), f"{name}: {int(mixed.sum())} pixels are neither opaque nor background"
        discarded.append(float(is_bg[m].mean()))
    cut25, cut50, cut75 = discarded
    assert 0.02 < cut25 < cut50 - 0.03 < cut75 - 0.06 < 0.95, f"MASK cutoffs 0.25 / 0.5 / 0.75 discard {discarded}"


def test_box_vertex_colors_show(draw):
    """BoxVertexColors: COLOR_0 (here = the position) multiplies the base colour, interpolated per pixel."""
    path = sample_path("BoxVertexColors")
    g = cg.read(path)
    prim = primitive(g, 0)
    pos, col = g.accessor(prim["attributes"]["POSITION"]), g.accessor(prim["attributes"]["COLOR_0"])
    assert np.allclose(col[:, :3], pos)                     # docs/model-files.md: each vertex's colour is its position
    assert np.allclose(cg.world_matrices(g)[0], np.eye(4))
    view = View.around(cg.scene_triangles(g))
    pixels = draw(model_scene(path, view, material=None)).astype(np.float64)
    eye = np.asarray(view.position)
    seen = []
    for axis in range(3):
        for side in (0.0, 1.0):
            normal = np.eye(3)[axis] * (1 if side else -1)
            centre = np.full(3, 0.5)
            centre[axis] = side
            if (eye - centre) @ normal <= 0:
                continue                                     # a face turned away
            world = view.on_plane(centre, normal)
            for corner in ((0.15, 0.15), (0.15, 0.85), (0.85, 0.15), (0.85, 0.85)):
                p = centre.copy()
                others = [a for a in range(3) if a != axis]
                p[others[0]], p[others[1]] = corner
                c, r = np.floor(view.pixels(p)).astype(int)
                at = world[r, c]                             # the surface point of that pixel's centre
                want = srgb(at)
                got = pixels[r, c]
                assert np.abs(got - want).max() <= 3, f"face {axis}{side} near {p}: {got} != {want.round(1)}"
                seen.append(got)
    assert len(seen) == 12, "three faces should face the camera"
    seen = np.array(seen)
    hue = seen / np.maximum(seen.max(axis=1, keepdims=True), 1)
    distinct = {tuple(np.round(h, 1)) for h in hue}
    assert len(distinct) >= 6, f"corner colours too alike: {sorted(distinct)}"
