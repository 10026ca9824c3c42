"""Generate the project's own procedural assets (textures and meshes) deterministically.

Run ``python assets/make_assets.py``; outputs land in ``assets/textures``, ``assets/meshes``,
``assets/hdr`` and ``assets/models`` (the glTF / PLY demo models of ``make_models.py``) and are
committed. Nothing here comes from outside the project.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parent


def checker(size: int = 256, cells: int = 8) -> np.ndarray:
    y, x = np.mgrid[0:size, 0:size]
    on = ((x * cells // size) + (y * cells // size)) % 2 == 0
    img = np.where(on[..., None], [235, 235, 228], [60, 64, 72]).astype(np.uint8)
    return img


def uv_grid(size: int = 256) -> np.ndarray:
    """Hue ramps in u and v with grid lines and a marker in the top-left cell (orientation)."""
    y, x = np.mgrid[0:size, 0:size] / (size - 1)
    img = np.stack([x, 1.0 - y, 0.35 + 0.3 * np.sin(6 * x) * np.sin(6 * y)], -1)
    lines = ((np.mod(x * 8, 1) < 0.04) | (np.mod(y * 8, 1) < 0.04))
    img[lines] = 0.1
    img[(x < 0.125) & (y < 0.125)] = (1.0, 1.0, 1.0)
    return (np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)


def bricks(w: int = 256, h: int = 256) -> np.ndarray:
    rng = np.random.default_rng(7)
    y, x = np.mgrid[0:h, 0:w]
    row = y // 32
    xs = (x + (row % 2) * 32) % 64
    mortar = (y % 32 < 3) | (xs < 3)
    tint = rng.uniform(0.8, 1.1, size=(h // 32 + 1, w // 64 + 2))
    col = ((x + (row % 2) * 32) // 64)
    base = np.array([150, 62, 45]) * tint[row, col][..., None]
    noise = rng.normal(0, 6, size=(h, w, 1))
    img = np.where(mortar[..., None], [190, 185, 175], base + noise)
    return np.clip(img, 0, 255).astype(np.uint8)


def bricks_normal(w: int = 256, h: int = 256, depth: float = 2.0) -> np.ndarray:
    """A tangent-space normal map (OpenGL / Y+ convention: +y toward the image's top) for
    ``bricks``: the mortar lines are grooves with rounded (smoothstep) brick edges."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    row = y // 32
    xs = (x + (row % 2) * 32) % 64
    d = np.minimum(np.minimum(y % 32, 32 - y % 32), np.minimum(xs, 64 - xs))   # distance to the mortar
    t = np.clip((d - 1.5) / 4.0, 0, 1)
    height = t * t * (3 - 2 * t) * depth
    gy, gx = np.gradient(height)                 # per pixel; rows run down the image
    n = np.stack([-gx, gy, np.ones_like(height)], -1)      # +y toward the top row
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return np.round((n * 0.5 + 0.5) * 255).astype(np.uint8)


def marble(size: int = 256) -> np.ndarray:
    rng = np.random.default_rng(11)
    y, x = np.mgrid[0:size, 0:size] / size
    turb = np.zeros_like(x)
    for octave in range(1, 6):
        f = 2 ** octave
        phase = rng.uniform(0, 2 * np.pi, 4)
        turb += (np.sin(f * 6.28 * x + phase[0]) * np.sin(f * 6.28 * y + phase[1])) / f
    v = 0.5 + 0.5 * np.sin(10 * x + 4 * turb)
    img = np.stack([0.85 + 0.12 * v, 0.82 + 0.1 * v, 0.78 + 0.1 * v], -1) * (0.75 + 0.25 * v[..., None])
    return (np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)


def leaf(size: int = 128) -> np.ndarray:
    """RGBA cut-out (alpha 0 or 255 only, for ``alpha_cutoff``): a green leaf with veins and a stem."""
    y, x = (np.mgrid[0:size, 0:size] + 0.5) / size
    u, v = x - 0.5, 1.0 - y                        # v: 0 at the bottom (stem), 1 at the tip
    half = 0.42 * np.sin(np.pi * np.clip((v - 0.12) / 0.84, 0, 1)) ** 0.8   # half-width along the leaf
    inside = np.abs(u) < half
    stem = (np.abs(u) < 0.018) & (v < 0.16) & (v > 0.0)
    vein = (np.abs(u) < 0.012) | (np.abs(np.mod(v - 1.6 * np.abs(u), 0.14) - 0.07) < 0.008)
    shade = 0.75 + 0.25 * (1 - np.abs(u) / np.maximum(half, 1e-3))
    rgb = np.stack([0.20 * shade, 0.55 * shade, 0.12 * shade], -1)
    rgb[vein & inside] = (0.55, 0.75, 0.25)
    rgb[stem] = (0.35, 0.25, 0.1)
    alpha = (inside | stem).astype(np.float64)
    return (np.clip(np.concatenate([rgb, alpha[..., None]], -1), 0, 1) * 255 + 0.5).astype(np.uint8)


def soft_spots(size: int = 128) -> np.ndarray:
    """RGBA with soft alpha (about 0.06 .. 0.95): coloured round spots fading out, for blending."""
    y, x = (np.mgrid[0:size, 0:size] + 0.5) / size
    spots = ((0.3, 0.3, (1.0, 0.35, 0.2)), (0.72, 0.35, (0.2, 0.6, 1.0)), (0.5, 0.75, (1.0, 0.85, 0.2)))
    rgb = np.full((size, size, 3), 0.9)
    alpha = np.full((size, size), 0.06)
    for cx, cy, col in spots:
        w = np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * 0.11 ** 2))
        rgb = rgb * (1 - w[..., None]) + np.array(col) * w[..., None]
        alpha = np.maximum(alpha, 0.95 * w)
    return (np.clip(np.concatenate([rgb, alpha[..., None]], -1), 0, 1) * 255 + 0.5).astype(np.uint8)


def logo(size: int = 64, supersample: int = 4) -> np.ndarray:
    """RGBA overlay sprite (scenes/overlay.yaml): an opaque disc, orange at the top to magenta
    at the bottom, with a white ring and a white play triangle, inside a half-transparent dark
    halo; numpy only (4 x 4 samples per pixel), so the same pixels everywhere."""
    n = size * supersample
    y, x = (np.mgrid[0:n, 0:n] + 0.5) / n * 2.0 - 1.0          # -1..1, y down
    r = np.hypot(x, y)
    disc = r < 0.78
    ring = (r > 0.58) & (r < 0.66)
    tri = (x > -0.22) & (np.abs(y) < 0.62 * (0.38 - x) / 0.6) & (x < 0.38)
    t = (y + 1.0) / 2.0
    rgb = np.stack([1.0 - 0.1 * t, 0.55 - 0.4 * t, 0.1 + 0.55 * t], -1)
    rgb[ring | tri] = (1.0, 1.0, 1.0)
    halo = (r >= 0.78) & (r < 0.98)
    rgb[halo] = (0.05, 0.05, 0.1)
    alpha = np.where(disc, 1.0, np.where(halo, 0.45, 0.0))
    img = np.concatenate([rgb * alpha[..., None], alpha[..., None]], -1)       # premultiplied, to average
    img = img.reshape(size, supersample, size, supersample, 4).mean(axis=(1, 3))
    a = img[..., 3:]
    img[..., :3] = np.where(a > 0, img[..., :3] / np.maximum(a, 1e-9), 0.0)
    return (np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)


# -- skyboxes (assets/textures/skybox): faces px nx py ny pz nz as CONTRACT.md "Skybox" orients them
SKY_FACES = ("px", "nx", "py", "ny", "pz", "nz")
#: (forward, up) of each face's view; the face's right is forward x up
SKY_VIEWS = {"px": ((1, 0, 0), (0, 1, 0)), "nx": ((-1, 0, 0), (0, 1, 0)), "py": ((0, 1, 0), (0, 0, 1)),
             "ny": ((0, -1, 0), (0, 0, -1)), "pz": ((0, 0, 1), (0, 1, 0)), "nz": ((0, 0, -1), (0, 1, 0))}
SUN = np.array([-0.45, 0.32, -1.0]) / np.linalg.norm([-0.45, 0.32, -1.0])   # ahead, left, low


def face_directions(face: str, size: int, supersample: int = 1) -> np.ndarray:
    """Unit directions through the pixel (sub)centres of a face, (size*ss, size*ss, 3), row 0 on top."""
    fwd, up = (np.array(v, float) for v in SKY_VIEWS[face])
    right = np.cross(fwd, up)
    n = size * supersample
    y, x = (np.mgrid[0:n, 0:n] + 0.5) / n * 2 - 1
    d = fwd + x[..., None] * right - y[..., None] * up
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def sky_color(d: np.ndarray) -> np.ndarray:
    """The procedural sky (sRGB 0..1): zenith-to-horizon gradient, a bright haze line on the
    horizon, a sun disc with a glow, a darker ground below the horizon."""
    h = d[..., 1]
    up = np.clip(h, 0, 1)[..., None]
    sky = (np.array([0.93, 0.90, 0.82]) * (1 - up ** 0.45) + np.array([0.22, 0.42, 0.78]) * up ** 0.45)
    down = np.clip(-h, 0, 1)[..., None]
    ground = np.array([0.42, 0.38, 0.30]) * (1 - down ** 0.5) + np.array([0.16, 0.14, 0.11]) * down ** 0.5
    col = np.where((h >= 0)[..., None], sky, ground)
    haze = np.exp(-(h / 0.012) ** 2)[..., None]                # a thin bright line on the horizon
    col = col * (1 - 0.6 * haze) + np.array([1.0, 0.96, 0.88]) * 0.6 * haze
    cos_sun = d @ SUN
    angle = np.degrees(np.arccos(np.clip(cos_sun, -1, 1)))
    glow = (np.exp(-angle / 9.0) * 0.45)[..., None] * (h > -0.01)[..., None]
    col = col * (1 - glow) + np.array([1.0, 0.9, 0.7]) * glow
    disc = (angle < 2.6)[..., None]
    return np.where(disc, np.array([1.0, 0.98, 0.9]), np.clip(col, 0, 1))


def sky_faces(size: int = 256, supersample: int = 3) -> dict[str, np.ndarray]:
    """The procedural sky's six faces, box-filtered from ``supersample`` squared samples per pixel."""
    out = {}
    for face in SKY_FACES:
        c = sky_color(face_directions(face, size, supersample))
        c = c.reshape(size, supersample, size, supersample, 3).mean(axis=(1, 3))
        out[face] = (np.clip(c, 0, 1) * 255 + 0.5).astype(np.uint8)
    return out


#: The labelled test cube: background colour and label of each face.
LABELS = {"px": ((200, 60, 50), "+X", "right"), "nx": ((60, 160, 70), "-X", "left"),
          "py": ((70, 110, 210), "+Y", "top"), "ny": ((150, 120, 60), "-Y", "bottom"),
          "pz": ((150, 70, 170), "+Z", "back"), "nz": ((40, 150, 170), "-Z", "front")}


def label_face(face: str, size: int = 256) -> np.ndarray:
    """One face of the labelled cube: its colour, its axis and name in large letters (Pillow's
    built-in bitmap font, scaled up with nearest-neighbour: the same pixels everywhere), an
    arrow pointing up and a white square in the top-left corner."""
    from PIL import ImageDraw, ImageFont
    color, axis, name = LABELS[face]
    small = size // 4
    img = Image.new("RGB", (small, small), color)
    draw = ImageDraw.Draw(img)
    font = ImageFont.load_default_imagefont() if hasattr(ImageFont, "load_default_imagefont") else None
    for text, y, scale in ((axis, small * 0.30, 2), (name, small * 0.66, 1)):
        box = draw.textbbox((0, 0), text, font=font)
        w, h = box[2] - box[0], box[3] - box[1]
        layer = Image.new("L", (w + 2, h + 2), 0)
        ImageDraw.Draw(layer).text((1 - box[0], 1 - box[1]), text, fill=255, font=font)
        layer = layer.resize(((w + 2) * scale, (h + 2) * scale), Image.NEAREST)
        img.paste((255, 255, 255), (int((small - layer.width) / 2), int(y - layer.height / 2)), layer)
    c = small // 2
    draw.polygon([(c, 2), (c - 4, 7), (c + 4, 7)], fill=(255, 255, 255))      # up
    draw.rectangle([0, 0, 5, 5], fill=(255, 255, 255))                         # the top-left corner
    draw.rectangle([0, 0, small - 1, small - 1], outline=(20, 20, 20))
    return np.asarray(img.resize((size, size), Image.NEAREST), np.uint8)


def label_faces(size: int = 256) -> dict[str, np.ndarray]:
    return {face: label_face(face, size) for face in SKY_FACES}


def horizontal_cross(faces: dict[str, np.ndarray]) -> np.ndarray:
    """4 x 3 tiles: row 1 left front right back, top above front, bottom below it; black elsewhere."""
    s = faces["px"].shape[0]
    img = np.zeros((3 * s, 4 * s, 3), np.uint8)
    for face, (col, row) in {"nx": (0, 1), "nz": (1, 1), "px": (2, 1), "pz": (3, 1),
                             "py": (1, 0), "ny": (1, 2)}.items():
        img[row * s:(row + 1) * s, col * s:(col + 1) * s] = faces[face]
    return img


def write_skybox(folder: Path, name: str, faces: dict[str, np.ndarray]) -> None:
    (folder / name).mkdir(parents=True, exist_ok=True)
    for face, img in faces.items():
        Image.fromarray(img).save(folder / name / f"{face}.png", optimize=False, compress_level=9)
    Image.fromarray(horizontal_cross(faces)).save(folder / f"{name}_cross.png", optimize=False, compress_level=9)


def torus_knot_obj(p: int = 2, q: int = 3, segments: int = 240, sides: int = 16,
                   radius: float = 0.12) -> str:
    """A (p, q) torus knot tube as OBJ text with v/vt/vn, unit-ish size, centred on the origin."""
    t = np.linspace(0, 2 * np.pi, segments, endpoint=False)

    def curve(t):
        r = 0.5 + 0.2 * np.cos(q * t)
        return np.stack([r * np.cos(p * t), 0.2 * np.sin(q * t), r * np.sin(p * t)], -1)

    c = curve(t)
    tangent = curve(t + 1e-4) - curve(t - 1e-4)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    ref = np.array([0.0, 1.0, 0.0])
    n1 = np.cross(tangent, ref)
    n1 /= np.linalg.norm(n1, axis=1, keepdims=True)
    n2 = np.cross(tangent, n1)
    a = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    normals = (np.cos(a)[None, :, None] * n1[:, None, :] + np.sin(a)[None, :, None] * n2[:, None, :])
    pos = c[:, None, :] + radius * normals
    lines = ["# (2,3) torus knot generated by assets/make_assets.py", "o torus_knot"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in pos.reshape(-1, 3)]
    for i in range(segments + 1):
        for j in range(sides + 1):
            lines.append(f"vt {i / segments * 4:.6f} {j / sides:.6f}")
    lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in normals.reshape(-1, 3)]
    for i in range(segments):
        for j in range(sides):
            i2, j2 = (i + 1) % segments, (j + 1) % sides
            v = [i * sides + j, i2 * sides + j, i2 * sides + j2, i * sides + j2]
            vt = [i * (sides + 1) + j, (i + 1) * (sides + 1) + j, (i + 1) * (sides + 1) + j + 1,
                  i * (sides + 1) + j + 1]
            lines.append("f " + " ".join(f"{a + 1}/{b + 1}/{a + 1}" for a, b in zip(v[::-1], vt[::-1])))
    return "\n".join(lines) + "\n"


def studio_hdr(width: int = 1024, supersample: int = 3) -> np.ndarray:
    """A procedural photo studio as an equirect of linear radiance (CONTRACT.md's equirect
    mapping: u = 0.5 + atan2(x, -z) / 2pi, v = 0.5 - asin(y) / pi): a dim grey dome, darker
    toward the floor, with four bright softboxes: a key light front-left, a weaker fill
    front-right, a rim light behind and a long strip overhead. (height, width, 3) float32."""
    h = width // 2
    n = supersample
    v, u = np.mgrid[0:h * n, 0:width * n]
    u = (u + 0.5) / (width * n)
    v = (v + 0.5) / (h * n)
    lon = (u - 0.5) * 2 * np.pi
    lat = (0.5 - v) * np.pi
    d = np.stack([np.cos(lat) * np.sin(lon), np.sin(lat), -np.cos(lat) * np.cos(lon)], -1)
    up = d[..., 1]
    dome = 0.06 + 0.05 * np.clip(up, 0, 1)
    img = np.where(up[..., None] < 0, np.array([0.025, 0.024, 0.022]) * (1 + up[..., None]) + 0.01,
                   dome[..., None] * np.array([1.0, 0.98, 0.95]))

    def softbox(centre, width_deg, height_deg, radiance):
        c = np.asarray(centre, float)
        c /= np.linalg.norm(c)
        right = np.cross(c, [0.0, 1.0, 0.0])
        right /= np.linalg.norm(right) if np.linalg.norm(right) > 0 else 1.0
        upv = np.cross(right, c)
        facing = d @ c
        x = np.degrees(np.arctan2(d @ right, facing))
        y = np.degrees(np.arctan2(d @ upv, facing))
        inside = (facing > 0) & (np.abs(x) < width_deg / 2) & (np.abs(y) < height_deg / 2)
        return inside[..., None] * np.asarray(radiance, float)

    img = img + softbox((-1.0, 0.6, -1.0), 34, 24, (9.0, 8.6, 8.0))        # key, front-left
    img = img + softbox((1.2, 0.3, -0.8), 30, 30, (2.0, 2.1, 2.3))        # fill, front-right
    img = img + softbox((0.3, 0.5, 1.0), 20, 36, (6.0, 6.0, 6.0))          # rim, behind
    img = img + softbox((0.0, 1.0, 0.001), 12, 70, (3.0, 3.0, 3.0))        # strip overhead
    img = img.reshape(h, n, width, n, 3).mean(axis=(1, 3))
    return img.astype(np.float32)


def main() -> None:
    tex = ROOT / "textures"
    tex.mkdir(exist_ok=True)
    meshes = ROOT / "meshes"
    meshes.mkdir(exist_ok=True)
    for name, img in (("checker", checker()), ("uv_grid", uv_grid()), ("bricks", bricks()),
                      ("bricks_normal", bricks_normal()),
                      ("marble", marble()), ("leaf", leaf()), ("soft_spots", soft_spots()),
                      ("logo", logo())):
        Image.fromarray(img).save(tex / f"{name}.png", optimize=False, compress_level=9)
    (meshes / "torus_knot.obj").write_text(torus_knot_obj(), encoding="utf-8")
    write_skybox(tex / "skybox", "sky", sky_faces())
    write_skybox(tex / "skybox", "labels", label_faces())
    import sys
    sys.path.insert(0, str(ROOT.parent))
    from ggl_cli.assets.hdr import write_hdr
    (ROOT / "hdr").mkdir(exist_ok=True)
    write_hdr(ROOT / "hdr" / "studio.hdr", studio_hdr())
    sys.path.insert(0, str(ROOT))
    from make_models import write_models
    write_models(ROOT / "models")
    print("wrote", ", ".join(sorted(str(p.relative_to(ROOT)) for p in ROOT.rglob("*.*") if p.suffix != ".py")))


if __name__ == "__main__":
    main()
