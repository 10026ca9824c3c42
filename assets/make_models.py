"""The project's procedural demo models, glTF 2.0 binary (.glb) and PLY, byte-for-byte deterministic.

``python assets/make_assets.py`` calls :func:`write_models`; outputs land in ``assets/models``:

- ``arm.glb``: a skinned jointed arm on a pedestal (joints Root, Shoulder, Elbow, Wrist) with a
  morph target on the hand ("Squeeze") and two animations: "Wave" (LINEAR rotations, 2 s,
  last key = first, plus a STEP "weights" channel) and "Bend" (CUBICSPLINE rotations, 1.5 s).
- ``bottle.glb``: a lathed bottle for turntables: a green dielectric body, a label band with an
  embedded PNG base colour texture, a metal cap with an embedded PNG knurl normal map (no
  TANGENT attribute: a loader generates tangents).
- ``scan.ply`` (binary, 160,000 points: under 5 MB) and ``scan_small.ply`` (ASCII, 2,000 points): a rocky
  terrain patch as a scanner would give it: positions, normals, height-based colours, no faces.

numpy and Pillow only (not ggl_cli: tests/test_demo_models.py checks the files independently).
Float data are snapped to fixed grids (:func:`snap`) before they become float32, so the last-bit
differences of sin / cos between numpy builds and CPUs do not reach the files; the PNGs are
written here with stored (uncompressed) deflate blocks, so no zlib version changes their bytes.
"""

from __future__ import annotations

import json
import struct
import zlib
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

FLOAT, UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT = 5126, 5121, 5123, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
LINEAR_FILTER, LINEAR_MIPMAP_LINEAR, REPEAT, CLAMP_TO_EDGE = 9729, 9987, 10497, 33071
_COMPONENTS = {np.dtype("<f4"): FLOAT, np.dtype("u1"): UNSIGNED_BYTE, np.dtype("<u2"): UNSIGNED_SHORT,
               np.dtype("<u4"): UNSIGNED_INT}
_TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}
GENERATOR = "ggl assets/make_models.py"


def snap(a, scale: float = 1e5) -> np.ndarray:
    """``a`` rounded to multiples of 1 / scale (float64): the same values from any libm. Zeros
    are +0.0 (``+ 0.0``): a value that rounds to zero keeps no sign of the last bits that one
    machine's BLAS or libm gives and another's does not."""
    return np.round(np.asarray(a, np.float64) * scale) / scale + 0.0


def f32(a, scale: float = 1e5) -> np.ndarray:
    return snap(a, scale).astype("<f4")


def smoothstep(t) -> np.ndarray:
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


# -- PNG (stored deflate: the same bytes from any zlib) -------------------------------------------
def png_bytes(pixels: np.ndarray, palette: np.ndarray | None = None) -> bytes:
    """An 8-bit PNG: ``pixels`` (h, w) palette indices with ``palette`` (n, 3), or (h, w, 3) RGB."""
    pixels = np.ascontiguousarray(pixels, np.uint8)
    h, w = pixels.shape[:2]
    raw = b"".join(b"\x00" + row.tobytes() for row in pixels)            # filter 0 on every row
    blocks = [raw[i:i + 65535] for i in range(0, len(raw), 65535)]
    deflate = b"\x78\x01" + b"".join(
        struct.pack("<BHH", int(k == len(blocks) - 1), len(b), len(b) ^ 0xFFFF) + b for k, b in enumerate(blocks)
    ) + struct.pack(">I", zlib.adler32(raw))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    color_type = 3 if palette is not None else 2
    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, color_type, 0, 0, 0))
    if palette is not None:
        out += chunk(b"PLTE", np.asarray(palette, np.uint8).tobytes())
    return out + chunk(b"IDAT", deflate) + chunk(b"IEND", b"")


# -- GLB writer ----------------------------------------------------------------------------------
class Gltf:
    """A glTF 2.0 document with one binary buffer; :meth:`glb` packs it. Every accessor gets its
    own bufferView at a 4-byte aligned offset (so no byteStride is needed)."""

    def __init__(self) -> None:
        self.doc: dict = {"asset": {"version": "2.0", "generator": GENERATOR}, "scene": 0}
        self.bin = bytearray()

    def add(self, key: str, item: dict) -> int:
        items = self.doc.setdefault(key, [])
        items.append(item)
        return len(items) - 1

    def view(self, data: bytes, target: int | None = None) -> int:
        self.bin += b"\x00" * (-len(self.bin) % 4)
        view = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.bin += data
        return self.add("bufferViews", view)

    def accessor(self, array: np.ndarray, target: int | None = None, bounds: bool = False,
                 mat4: bool = False) -> int:
        """``array`` (count,) or (count, n) of float32 / uint8 / uint16 / uint32; ``bounds``: write
        min and max (required for POSITION and animation inputs); ``mat4``: (count, 16) column-major."""
        a = np.ascontiguousarray(array)
        a = a.astype(a.dtype.newbyteorder("<"), copy=False)
        n = 1 if a.ndim == 1 else a.shape[1]
        acc = {"bufferView": self.view(a.tobytes(), target), "componentType": _COMPONENTS[a.dtype],
               "count": int(a.shape[0]), "type": "MAT4" if mat4 else _TYPES[n]}
        if bounds:
            flat = a.reshape(a.shape[0], n)
            cast = float if a.dtype.kind == "f" else int
            acc["min"] = [cast(v) for v in flat.min(axis=0)]
            acc["max"] = [cast(v) for v in flat.max(axis=0)]
        return self.add("accessors", acc)

    def primitive(self, mesh: dict, material: int, targets: list[dict[str, np.ndarray]] | None = None) -> dict:
        """A triangle primitive from :func:`lathe`'s dict (positions, normals, optional uv, joints,
        weights, indices)."""
        attrs = {"POSITION": self.accessor(f32(mesh["positions"]), ARRAY_BUFFER, bounds=True),
                 "NORMAL": self.accessor(f32(mesh["normals"]), ARRAY_BUFFER)}
        if "uv" in mesh:
            attrs["TEXCOORD_0"] = self.accessor(f32(mesh["uv"]), ARRAY_BUFFER)
        if "joints" in mesh:
            attrs["JOINTS_0"] = self.accessor(mesh["joints"].astype(np.uint8), ARRAY_BUFFER)
            attrs["WEIGHTS_0"] = self.accessor(mesh["weights"].astype("<f4"), ARRAY_BUFFER)
        prim = {"attributes": attrs, "indices": self.accessor(mesh["indices"].reshape(-1).astype("<u2"),
                                                              ELEMENT_ARRAY_BUFFER),
                "material": material, "mode": 4}
        if targets:
            prim["targets"] = [{k: self.accessor(f32(v), ARRAY_BUFFER, bounds=k == "POSITION")
                                for k, v in t.items()} for t in targets]
        return prim

    def image_png(self, name: str, png: bytes) -> int:
        return self.add("images", {"name": name, "mimeType": "image/png", "bufferView": self.view(png)})

    def glb(self) -> bytes:
        self.bin += b"\x00" * (-len(self.bin) % 4)
        self.doc["buffers"] = [{"byteLength": len(self.bin)}]
        js = json.dumps(self.doc, separators=(",", ":"), ensure_ascii=True).encode("ascii")
        js += b" " * (-len(js) % 4)
        total = 12 + 8 + len(js) + 8 + len(self.bin)
        return (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<I4s", len(js), b"JSON") + js
                + struct.pack("<I4s", len(self.bin), b"BIN\x00") + bytes(self.bin))


# -- surfaces of revolution ------------------------------------------------------------------------
def lathe(r: np.ndarray, y: np.ndarray, segments: int, sx: np.ndarray | None = None,
          sz: np.ndarray | None = None) -> dict:
    """The surface of revolution about +Y of the profile rows (r[i], y[i]), bottom to top (a row
    with r == 0 is a pole), optionally scaled per row by sx / sz (an elliptical cross section).
    Column j sits at angle 2 pi j / segments, x = r cos, z = -r sin (u grows to the right seen
    from outside), plus a seam column (j = segments) for the UVs. Smooth normals: area-weighted
    face normals on the closed grid. Returns positions (R * (S+1), 3), normals, the grid shape and
    triangles (M, 3), counter-clockwise seen from outside, none degenerate at the poles."""
    r = np.asarray(r, float)
    y = np.asarray(y, float)
    rows = len(r)
    sx = np.ones(rows) if sx is None else np.asarray(sx, float)
    sz = np.ones(rows) if sz is None else np.asarray(sz, float)
    theta = 2 * np.pi * np.arange(segments) / segments
    p = np.stack([(r * sx)[:, None] * np.cos(theta)[None], np.repeat(y[:, None], segments, 1),
                  -(r * sz)[:, None] * np.sin(theta)[None]], -1)                   # (R, S, 3)
    i, j = np.mgrid[0:rows - 1, 0:segments]
    pole = r == 0

    def triangles(cols: int, j1: np.ndarray) -> np.ndarray:
        a, b = i * cols + j, i * cols + j1
        c, d = b + cols, a + cols
        lower = np.stack([a, b, c], -1)[~pole[:-1]].reshape(-1, 3)     # degenerate when row i is a pole
        upper = np.stack([a, c, d], -1)[~pole[1:]].reshape(-1, 3)      # ... when row i + 1 is
        return np.concatenate([lower, upper])

    closed = triangles(segments, (j + 1) % segments)
    flat = p.reshape(-1, 3)
    fn = np.cross(flat[closed[:, 1]] - flat[closed[:, 0]], flat[closed[:, 2]] - flat[closed[:, 0]])
    n = np.zeros_like(flat)
    for k in range(3):
        np.add.at(n, closed[:, k], fn)
    n = n.reshape(rows, segments, 3)
    n[pole] = n[pole].mean(axis=1, keepdims=True)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    # the seam column: a copy of column 0, used by the triangles of the last column
    p = np.concatenate([p, p[:, :1]], 1)
    n = np.concatenate([n, n[:, :1]], 1)
    tris = triangles(segments + 1, j + 1)
    return {"positions": p.reshape(-1, 3), "normals": n.reshape(-1, 3), "shape": (rows, segments + 1),
            "indices": tris.astype(np.int64)}


def lathe_uv(shape: tuple[int, int], v: np.ndarray, u_repeat: float = 1.0) -> np.ndarray:
    """TEXCOORD_0 of a :func:`lathe` grid: u = u_repeat * j / segments, v given per row."""
    u = np.linspace(0.0, u_repeat, shape[1])
    return np.stack([np.broadcast_to(u[None], shape), np.broadcast_to(np.asarray(v, float)[:, None], shape)],
                    -1).reshape(-1, 2)


def arc(cr: float, cy: float, radius: float, a0: float, a1: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """n profile points on a circular arc (degrees a0 -> a1, the first point left out)."""
    a = np.radians(np.linspace(a0, a1, n + 1)[1:])
    return cr + radius * np.cos(a), cy + radius * np.sin(a)


def join(*parts: tuple) -> tuple[np.ndarray, np.ndarray]:
    return np.concatenate([np.atleast_1d(p[0]) for p in parts]), np.concatenate([np.atleast_1d(p[1]) for p in parts])


# -- arm.glb ---------------------------------------------------------------------------------------
#: joint name -> bind height (metres); the bind pose is the straight arm standing up +Y
ARM_JOINTS = {"Root": 0.0, "Shoulder": 0.15, "Elbow": 0.5, "Wrist": 0.8}
ARM_BLEND = 0.04        # half-width of the skin weight blend around each joint (metres)


def arm_profile() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(r, y, sx, sz) rows: a pedestal (flat base, rounded edge), a shoulder bulge, an upper arm,
    an elbow knob, a forearm, a narrow wrist and a flattened paddle hand rounded off at y = 1."""
    side_y = np.linspace(0.02, 0.96, 95)
    ctrl_y = [0.02, 0.05, 0.10, 0.15, 0.22, 0.42, 0.50, 0.58, 0.74, 0.80, 0.86, 0.92, 0.96]
    ctrl_r = [0.14, 0.13, 0.08, 0.085, 0.07, 0.062, 0.064, 0.055, 0.046, 0.036, 0.05, 0.052, 0.046]
    fine = np.linspace(-0.1, 1.1, 1201)
    r_fine = np.interp(fine, ctrl_y, ctrl_r)
    k = np.exp(-0.5 * (np.arange(-40, 41) / 13.0) ** 2)       # Gaussian blur, sigma 13 mm
    r_fine = np.convolve(np.pad(r_fine, 40, mode="edge"), k / k.sum(), mode="valid")
    side_r = np.interp(side_y, fine, r_fine)
    side_r[0] = 0.14                                            # meet the base fillet exactly
    top_r, top_y = arc(0.0, 0.96, 1.0, 0.0, 90.0, 8)
    top_r, top_y = side_r[-1] * top_r, 0.96 + (1.0 - 0.96) * (top_y - 0.96)   # a quarter ellipse to the tip
    top_r[-1] = 0.0
    r, y = join((np.linspace(0.0, 0.12, 6), np.zeros(6)), arc(0.12, 0.02, 0.02, -90.0, 0.0, 8),
                (side_r[1:], side_y[1:]), (top_r, top_y))
    hand = smoothstep((y - 0.80) / 0.07)
    return r, y, 1.0 + 0.4 * hand, 1.0 - 0.35 * hand


def arm_weights(y: np.ndarray) -> np.ndarray:
    """(N, 4) weights of Root, Shoulder, Elbow, Wrist by bind height: each joint's segment, blended
    with smoothstep over +-ARM_BLEND around each joint; multiples of 2^-16 summing to exactly 1."""
    b = list(ARM_JOINTS.values())[1:]
    s = [smoothstep((y - bk + ARM_BLEND) / (2 * ARM_BLEND)) for bk in b]
    w = np.stack([1 - s[0], s[0] - s[1], s[1] - s[2], s[2]], -1)
    w = np.round(np.clip(w, 0, 1) * 65536) / 65536
    big = np.argmax(w, axis=1)
    rows = np.arange(len(w))
    w[rows, big] = 0.0
    w[rows, big] = 1.0 - w.sum(axis=1)
    return w


def quat(axis, angle_rad) -> np.ndarray:
    """(K, 4) xyzw quaternions about a unit axis, snapped to 1e-6."""
    half = np.asarray(angle_rad, float)[:, None] / 2
    return snap(np.concatenate([np.asarray(axis, float)[None] * np.sin(half), np.cos(half)], 1), 1e6)


def quat_rate(axis, angle_rad, rate_rad) -> np.ndarray:
    """d/dt of :func:`quat` for the angle moving at ``rate_rad`` per second (a CUBICSPLINE tangent)."""
    half = np.asarray(angle_rad, float)[:, None] / 2
    rate = np.asarray(rate_rad, float)[:, None] / 2
    return snap(rate * np.concatenate([np.asarray(axis, float)[None] * np.cos(half), -np.sin(half)], 1), 1e6)


def arm_glb() -> bytes:
    g = Gltf()
    r, y, sx, sz = arm_profile()
    mesh = lathe(r, y, 24, sx, sz)
    py = mesh["positions"][:, 1]
    w = arm_weights(py)
    order = np.argsort(-w, axis=1, kind="stable")            # the heaviest influence first
    mesh["weights"] = np.take_along_axis(w, order, 1)
    mesh["joints"] = np.where(mesh["weights"] > 0, order, 0)  # unused slots: joint 0, weight 0
    # "Squeeze": the hand narrows in x and thickens a little in z, faded in over the wrist
    m = smoothstep((py - 0.80) / 0.07)[:, None]
    squeeze = mesh["positions"] * np.array([-0.45, 0.0, 0.3]) * m
    squeeze[:, 1] = -0.015 * m[:, 0] * np.clip((py - 0.8) / 0.2, 0, 1)
    material = g.add("materials", {"name": "ArmPaint", "pbrMetallicRoughness": {
        "baseColorFactor": [0.8, 0.36, 0.1, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.5}})
    g.add("meshes", {"name": "ArmMesh", "primitives": [g.primitive(mesh, material, [{"POSITION": squeeze}])],
                     "weights": [0.0], "extras": {"targetNames": ["Squeeze"]}})
    names = list(ARM_JOINTS)
    heights = list(ARM_JOINTS.values())
    g.add("nodes", {"name": "Arm", "mesh": 0, "skin": 0})
    for k, name in enumerate(names):
        node: dict = {"name": name}
        if k:
            node["translation"] = [0.0, round(heights[k] - heights[k - 1], 6), 0.0]
        if k + 1 < len(names):
            node["children"] = [k + 2]
        g.add("nodes", node)
    joints = list(range(1, 1 + len(names)))
    ibm = np.tile(np.eye(4), (len(names), 1, 1))
    ibm[:, 3, 1] = [-h for h in heights]               # column-major: translation in elements 12..14
    g.add("skins", {"name": "ArmSkin", "joints": joints, "skeleton": 1,
                    "inverseBindMatrices": g.accessor(f32(ibm.reshape(-1, 16)), mat4=True)})
    g.add("scenes", {"name": "ArmScene", "nodes": [0, 1]})

    def times(t) -> int:
        return g.accessor(f32(t), bounds=True)

    # Wave: side to side about Z, 2 s, 17 LINEAR keys, the last key a copy of the first (a clean loop)
    t = np.linspace(0.0, 2.0, 17)
    wave_in = times(t)
    channels, samplers = [], []
    for node, amp, base, phase in ((2, 8.0, -6.0, 0.0), (3, 32.0, 10.0, 0.5), (4, 28.0, 0.0, 1.3)):
        q = quat((0, 0, 1), np.radians(base + amp * np.sin(np.pi * t - phase)))
        q[-1] = q[0]
        samplers.append({"input": wave_in, "output": g.accessor(q.astype("<f4")), "interpolation": "LINEAR"})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": "rotation"}})
    # the hand squeezes twice per wave: STEP weights on the mesh node
    samplers.append({"input": times([0.0, 0.5, 1.0, 1.5, 2.0]),
                     "output": g.accessor(f32([0.0, 1.0, 0.0, 1.0, 0.0])), "interpolation": "STEP"})
    channels.append({"sampler": len(samplers) - 1, "target": {"node": 0, "path": "weights"}})
    g.add("animations", {"name": "Wave", "channels": channels, "samplers": samplers})

    # Bend: forward about X, 1.5 s, CUBICSPLINE: rise, ease over the top, drop back; the in and out
    # tangents differ at the top (a kink in speed) to exercise both
    t = np.array([0.0, 0.5, 1.0, 1.5])
    shape = np.array([0.0, 0.8, 1.0, 0.0])            # of each joint's peak angle
    rate_in = np.array([0.0, 1.4, 0.3, -1.6])         # peak angles per second
    rate_out = np.array([1.6, 1.0, -1.2, 0.0])
    bend_in = times(t)
    channels, samplers = [], []
    for node, peak in ((2, 25.0), (3, 95.0), (4, 45.0)):
        p = np.radians(peak)
        a = quat_rate((1, 0, 0), shape * p, rate_in * p)
        v = quat((1, 0, 0), shape * p)
        b = quat_rate((1, 0, 0), shape * p, rate_out * p)
        out = np.stack([a, v, b], 1).reshape(-1, 4)
        samplers.append({"input": bend_in, "output": g.accessor(out.astype("<f4")), "interpolation": "CUBICSPLINE"})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": "rotation"}})
    g.add("animations", {"name": "Bend", "channels": channels, "samplers": samplers})
    return g.glb()


# -- bottle.glb ------------------------------------------------------------------------------------
BOTTLE_R, LABEL_Y = 0.045, (0.07, 0.16)
CAP_UV_REPEAT = 6            # knurl tiles around the cap (8 ridges each)


def bitmap_text(text: str, scale: int) -> np.ndarray:
    """A boolean mask of ``text`` in Pillow's built-in bitmap font, scaled up (nearest)."""
    font = ImageFont.load_default_imagefont() if hasattr(ImageFont, "load_default_imagefont") else None
    probe = ImageDraw.Draw(Image.new("L", (1, 1)))
    box = probe.textbbox((0, 0), text, font=font)
    layer = Image.new("L", (box[2] - box[0] + 2, box[3] - box[1] + 2), 0)
    ImageDraw.Draw(layer).text((1 - box[0], 1 - box[1]), text, fill=255, font=font)
    mask = np.asarray(layer) >= 128
    return np.repeat(np.repeat(mask, scale, 0), scale, 1)


LABEL_PALETTE = np.array([(244, 236, 214), (172, 38, 44), (222, 172, 62), (28, 44, 92), (255, 255, 255),
                          (30, 30, 38)], np.uint8)


def label_indices(w: int = 512, h: int = 128) -> np.ndarray:
    """The label (palette indices into LABEL_PALETTE): cream with red and gold bands at the top
    and bottom, a round navy logo with a gold ring and a white wave, "GGL" and "DEMO WATER" at
    u = 0.75 (the front, +Z), a barcode and "PROCEDURAL 0.3 M" at u = 0.25 (the back)."""
    img = np.zeros((h, w), np.uint8)
    yy, xx = np.mgrid[0:h, 0:w]
    img[(yy < 14) | (yy >= h - 14)] = 1
    img[((yy >= 14) & (yy < 18)) | ((yy >= h - 18) & (yy < h - 14))] = 2
    diamonds = (np.abs((xx % 16) - 7.5) + np.abs((yy % 14) - 6.5) < 4) & ((yy < 14) | (yy >= h - 14))
    img[diamonds] = 2
    cx, cy = int(0.75 * w) - 72, h // 2
    rr = np.hypot(xx - cx, yy - cy)
    img[rr < 34] = 3
    img[(rr >= 28) & (rr < 32)] = 2
    wave = (np.abs(yy - cy - 6 * np.sin((xx - cx) / 5.0)) < 2.5) & (rr < 24)
    img[wave] = 4

    def paste(mask: np.ndarray, x0: int, y0: int, index: int) -> None:
        img[y0:y0 + mask.shape[0], x0:x0 + mask.shape[1]][mask] = index

    big = bitmap_text("GGL", 4)
    paste(big, int(0.75 * w) - 30, cy - big.shape[0] + 6, 3)
    small = bitmap_text("DEMO WATER", 2)
    paste(small, int(0.75 * w) - 30, cy + 14, 5)
    bits = np.unpackbits(np.frombuffer(b"ggl-0.3m", np.uint8))
    x0 = int(0.25 * w) - len(bits)
    for k, bit in enumerate(bits):                       # a barcode: 2 px bars, wide for 1 bits
        img[34:86, x0 + 2 * k:x0 + 2 * k + (2 if bit else 1)] = 5
    note = bitmap_text("PROCEDURAL 0.3 M", 1)
    paste(note, int(0.25 * w) - note.shape[1] // 2, 90, 5)
    return img


def knurl_normal(size: int = 64, ridges: int = 8) -> np.ndarray:
    """A tangent-space normal map (OpenGL / Y+ convention) of straight knurl ridges along v
    (``ridges`` across u), flat in the top and bottom 10 % of rows, where the cap's top and
    bottom discs sample it (wrapT CLAMP_TO_EDGE)."""
    y, x = (np.mgrid[0:size, 0:size] + 0.5) / size
    band = smoothstep((y - 0.1) / 0.06) * smoothstep((0.9 - y) / 0.06)
    phase = np.mod(x * ridges, 1.0)
    height = (0.5 - np.abs(phase - 0.5)) * 2.0                     # a triangle wave: 0 in the grooves
    height = smoothstep(height * 1.4) * band * 2.5                 # in pixels of relief
    gy, gx = np.gradient(height)
    n = np.stack([-gx, gy, np.ones_like(height)], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return np.round(snap(n * 0.5 + 0.5, 1e6) * 255).astype(np.uint8)


def bottle_body() -> dict:
    """A flat base with a rounded edge, a straight side, an S-curved shoulder, a neck closed at
    y = 0.265 (inside the cap)."""
    side_y = np.linspace(0.008, 0.19, 13)
    s = np.linspace(0.0, 1.0, 21)[1:]
    neck_r = 0.0145
    top_r, top_y = arc(0.0, 0.262, 1.0, 0.0, 90.0, 5)
    r, y = join((np.linspace(0.0, 0.037, 5), np.zeros(5)), arc(0.037, 0.008, 0.008, -90.0, 0.0, 8),
                (np.full(12, BOTTLE_R), side_y[1:]),
                (neck_r + (BOTTLE_R - neck_r) * (1 - smoothstep(s)), 0.19 + 0.055 * s),
                (np.full(3, neck_r), np.linspace(0.245, 0.262, 4)[1:]),
                (neck_r * top_r, 0.262 + 0.003 * (top_y - 0.262)))
    r[-1] = 0.0
    return lathe(r, y, 64)


def bottle_label() -> dict:
    y = np.linspace(LABEL_Y[0], LABEL_Y[1], 5)
    mesh = lathe(np.full(5, BOTTLE_R + 0.0005), y, 96)
    mesh["uv"] = lathe_uv(mesh["shape"], (LABEL_Y[1] - y) / (LABEL_Y[1] - LABEL_Y[0]))
    return mesh


def bottle_cap() -> dict:
    """A cylinder (r 16.5 mm, y 0.25 .. 0.3) with a closed bottom, a small fillet at the bottom and
    a rounder one at the top; v: 1 at the bottom pole, 0.9 .. 0.1 up the side, 0 at the top pole."""
    rc, y0, y1 = 0.0165, 0.25, 0.3
    bottom = (np.linspace(0.0, rc - 0.001, 5), np.full(5, y0))
    low = arc(rc - 0.001, y0 + 0.001, 0.001, -90.0, 0.0, 3)
    side = (np.full(9, rc), np.linspace(y0 + 0.001, y1 - 0.003, 10)[1:])
    high = arc(rc - 0.003, y1 - 0.003, 0.003, 0.0, 90.0, 6)
    top = (np.linspace(rc - 0.003, 0.0, 6)[1:], np.full(5, y1))
    r, y = join(bottom, low, side, high, top)
    nb, nl, ns, nh = 5, 3, 9, 6
    v = np.concatenate([np.linspace(1.0, 0.92, nb), np.linspace(0.92, 0.9, nl + 1)[1:],
                        np.linspace(0.9, 0.1, ns + 1)[1:], np.linspace(0.1, 0.05, nh + 1)[1:],
                        np.linspace(0.05, 0.0, 6)[1:]])
    mesh = lathe(r, y, 96)
    mesh["uv"] = lathe_uv(mesh["shape"], v, CAP_UV_REPEAT)
    return mesh


def bottle_glb() -> bytes:
    g = Gltf()
    sampler = {"magFilter": LINEAR_FILTER, "minFilter": LINEAR_MIPMAP_LINEAR, "wrapS": REPEAT, "wrapT": CLAMP_TO_EDGE}
    g.add("samplers", sampler)
    label_tex = g.add("textures", {"name": "LabelArt", "sampler": 0,
                                   "source": g.image_png("label", png_bytes(label_indices(), LABEL_PALETTE))})
    knurl_tex = g.add("textures", {"name": "CapKnurl", "sampler": 0,
                                   "source": g.image_png("cap_knurl_normal", png_bytes(knurl_normal()))})
    glass = g.add("materials", {"name": "GreenGlass", "pbrMetallicRoughness": {
        "baseColorFactor": [0.05, 0.3, 0.12, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.2}})
    label = g.add("materials", {"name": "LabelPaper", "pbrMetallicRoughness": {
        "baseColorTexture": {"index": label_tex}, "metallicFactor": 0.0, "roughnessFactor": 0.6}})
    metal = g.add("materials", {"name": "CapMetal", "pbrMetallicRoughness": {
        "baseColorFactor": [0.9, 0.88, 0.84, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.3},
        "normalTexture": {"index": knurl_tex, "scale": 1.0}})
    root = g.add("nodes", {"name": "Bottle", "children": [1, 2, 3]})
    for name, mesh, material in (("Body", bottle_body(), glass), ("Label", bottle_label(), label),
                                 ("Cap", bottle_cap(), metal)):
        m = g.add("meshes", {"name": name, "primitives": [g.primitive(mesh, material)]})
        g.add("nodes", {"name": name, "mesh": m})
    g.add("scenes", {"name": "BottleScene", "nodes": [root]})
    return g.glb()


# -- scan.ply --------------------------------------------------------------------------------------
SCAN_SIZE = 1.0          # the patch: x, z in -0.5 .. 0.5 m


def terrain(x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Height (> 0, about 0.02 .. 0.21 m) and its x / z derivatives of the rocky patch: ridged waves
    in 18 random directions and octaves (fixed seed), two boulders and a gentle slope."""
    rng = np.random.default_rng(2024)
    h = 0.04 * (x + 0.5)
    hx = np.full_like(x, 0.04)
    hz = np.zeros_like(x)
    for k in range(18):
        f = 2 * np.pi * 1.2 * 2 ** (k / 3)
        a = 0.05 * (1.2 * 2 ** (k / 3) / 1.2) ** -1.15
        ang, phase = rng.uniform(0, 2 * np.pi, 2)
        dx, dz = f * np.cos(ang), f * np.sin(ang)
        u = dx * x + dz * z + phase
        s, c = np.sin(u), np.cos(u)
        h = h + a * (1 - np.abs(s))                               # ridged: sharp crests, round troughs
        g = -a * np.sign(s) * c
        hx, hz = hx + g * dx, hz + g * dz
    for (bx, bz), amp, sigma in (((-0.18, 0.12), 0.11, 0.09), ((0.22, -0.16), 0.07, 0.06)):
        e = amp * np.exp(-((x - bx) ** 2 + (z - bz) ** 2) / (2 * sigma ** 2))
        h = h + e
        hx, hz = hx - e * (x - bx) / sigma ** 2, hz - e * (z - bz) / sigma ** 2
    return h, hx, hz


def scan_points(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n scanned points of the patch: positions (snapped to 10 um), unit normals (snapped to 1e-5),
    colours (uint8) from height and slope: soil, grass, rock on steep faces, snow on the tops."""
    rng = np.random.default_rng(seed)
    x, z = (rng.uniform(-0.5, 0.5, (2, n)) * SCAN_SIZE)
    h, hx, hz = terrain(x, z)
    nrm = np.stack([-hx, np.ones_like(h), -hz], -1)
    nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
    pos = np.stack([x, h, z], -1) + nrm * rng.normal(0.0, 0.0004, (n, 1))     # scanner noise
    t = np.clip((h - 0.02) / 0.19, 0, 1)[:, None]
    stops = np.array([0.0, 0.3, 0.6, 0.85, 1.0])
    cols = np.array([(88, 70, 52), (84, 118, 56), (120, 128, 80), (150, 146, 140), (236, 238, 242)], float)
    col = np.stack([np.interp(t[:, 0], stops, cols[:, c]) for c in range(3)], -1)
    steep = smoothstep((0.85 - nrm[:, 1]) / 0.25)[:, None]
    col = col * (1 - steep) + np.array([118, 112, 106]) * steep
    col = col * rng.normal(1.0, 0.05, (n, 1))
    return snap(pos), snap(nrm), np.clip(np.round(snap(col, 1e3)), 0, 255).astype(np.uint8)


PLY_PROPS = ("x", "y", "z", "nx", "ny", "nz")


def scan_ply(n: int = 160_000, seed: int = 1, binary: bool = True) -> bytes:
    pos, nrm, col = scan_points(n, seed)
    fmt = "binary_little_endian" if binary else "ascii"
    header = [f"format {fmt} 1.0", "comment generated by assets/make_models.py: a procedural rocky terrain patch",
              "comment metres, +Y up, x z in -0.5 .. 0.5", f"element vertex {n}"]
    header += [f"property float {p}" for p in PLY_PROPS] + [f"property uchar {c}" for c in ("red", "green", "blue")]
    head = ("ply\n" + "\n".join(header) + "\nend_header\n").encode("ascii")
    if binary:
        rec = np.zeros(n, dtype=[(p, "<f4") for p in PLY_PROPS] + [(c, "u1") for c in ("red", "green", "blue")])
        for k, p in enumerate(PLY_PROPS):
            rec[p] = (pos if k < 3 else nrm)[:, k % 3]
        for k, c in enumerate(("red", "green", "blue")):
            rec[c] = col[:, k]
        return head + rec.tobytes()
    lines = [" ".join(f"{v:.5f}" for v in (*p, *q)) + " " + " ".join(str(int(c)) for c in cc)
             for p, q, cc in zip(pos, nrm, col)]
    return head + ("\n".join(lines) + "\n").encode("ascii")


# --------------------------------------------------------------------------------------------------
def model_files() -> dict[str, bytes]:
    """File name -> bytes of every demo model."""
    return {"arm.glb": arm_glb(), "bottle.glb": bottle_glb(), "scan.ply": scan_ply(),
            "scan_small.ply": scan_ply(2_000, seed=2, binary=False)}


def write_models(folder: Path) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name, data in model_files().items():
        (folder / name).write_bytes(data)
        out.append(folder / name)
    return out


if __name__ == "__main__":
    for p in write_models(Path(__file__).resolve().parent / "models"):
        print(p, p.stat().st_size)
