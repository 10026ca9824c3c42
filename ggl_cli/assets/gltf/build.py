"""glTF JSON -> :class:`~.document.Document`, every field checked.

:class:`Builder` walks the document in a fixed order (extensions, buffers, samplers, images,
textures, materials, meshes, cameras, lights, nodes and their hierarchy, scenes, skins,
animations) and fills the pure-data dataclasses of :mod:`.document`. Each value is read
through the typed getters of :mod:`.reader`, so the first problem found is an AssetError
naming its JSON path (``meshes[0].primitives[1].attributes.NORMAL``); every index is checked
against the array it indexes, with the referring field's path.

Decisions where the spec leaves room (following the Khronos Sample Viewer):

* a node with both ``matrix`` and TRS keeps the matrix; unnamed nodes, animations (and
  meshes, materials, ...) are named by their index; duplicate names are kept;
* animation key times may repeat (non-decreasing), must be >= 0; channels whose target
  is an extension's (``KHR_animation_pointer``'s ``pointer``, or no ``node``) are skipped;
* unsupported extensions that are only used are warned about once each; a required one is
  an error at ``extensionsRequired``;
* KHR_draco_mesh_compression / EXT_meshopt_compression without their decoder installed use
  the uncompressed fallback data when the file has it and does not require the extension.

The node hierarchy is checked without recursion (each node has at most one parent, so
following parents finds any cycle in linear time, also on a 100,000-deep chain).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import Warnings
from . import accessors as A
from . import compression
from .accessors import Accessors
from .document import (
    Animation,
    AnimationSampler,
    Camera,
    Channel,
    Document,
    Image,
    Light,
    Material,
    Mesh,
    Node,
    Primitive,
    Sampler,
    Skin,
    Texture,
    TextureInfo,
    TextureTransform,
)
from .reader import (
    Budget,
    Buffers,
    Container,
    Src,
    as_index,
    as_int,
    as_list,
    as_obj,
    as_str,
    bool_field,
    decode_data_uri,
    enum_field,
    index_field,
    is_data_uri,
    join,
    list_field,
    num_field,
    nums,
    nums_field,
    obj_field,
    printable,
    resolve_uri,
    stat_regular,
    str_field,
)

SUPPORTED_EXTENSIONS = frozenset({
    "KHR_texture_transform", "KHR_materials_emissive_strength", "KHR_materials_unlit", "KHR_lights_punctual",
    "KHR_mesh_quantization", "EXT_mesh_gpu_instancing", "KHR_draco_mesh_compression", "EXT_meshopt_compression",
    "EXT_texture_webp",
})
WEBP = "EXT_texture_webp"

DRACO = compression.DRACO
LIGHTS = "KHR_lights_punctual"
INSTANCING = "EXT_mesh_gpu_instancing"
TEXTURE_TRANSFORM = "KHR_texture_transform"

MAG_FILTERS = (9728, 9729)
MIN_FILTERS = (9728, 9729, 9984, 9985, 9986, 9987)
WRAPS = (33071, 33648, 10497)
ALPHA_MODES = ("OPAQUE", "MASK", "BLEND")
INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")
ANIM_PATHS = ("translation", "rotation", "scale", "weights")
ANIM_ANY = A.Usage("animation output", tuple(A.TYPE_COMPONENTS), A.F | A.ANY_SMALL_INT, finite=True)


def attribute_usage(name: str) -> A.Usage | None:
    """How a primitive attribute is decoded; None: not one this loader uses."""
    fixed = {"POSITION": A.POSITION, "NORMAL": A.NORMAL, "TANGENT": A.TANGENT, "COLOR_0": A.COLOR}
    if name in fixed:
        return fixed[name]
    for prefix, usage in (("TEXCOORD_", A.TEXCOORD), ("JOINTS_", A.JOINTS), ("WEIGHTS_", A.WEIGHTS)):
        if name.startswith(prefix) and name[len(prefix):].isdigit():
            return usage
    return None


def _sniff_mime(data: bytes) -> str | None:
    if data.startswith(b"\x89PNG\r\n\x1a\n"):
        return "image/png"
    if data.startswith(b"\xff\xd8\xff"):
        return "image/jpeg"
    if data[:4] == b"RIFF" and data[8:12] == b"WEBP":
        return "image/webp"
    return None


class Builder:
    """One load: the container's JSON turned into a :class:`Document`."""

    def __init__(self, src: Src, path: Path, container: Container, budget: Budget, warnings: Warnings):
        self.src = src
        self.path = path
        self.base = Path(path).absolute().parent
        self.doc = container.json
        self.container = container
        self.budget = budget
        self.warnings = warnings
        self.deps: list[str] = []
        self.unsupported: dict[str, None] = {}          # an ordered set
        self.required: frozenset[str] = frozenset()
        self._draco_cache: dict[int, compression.DracoData] = {}
        self._joint_max: dict[tuple[int, int], int] = {}

    # ------------------------------------------------------------------ helpers

    def warn(self, message: str) -> None:
        self.warnings.warn(self.src.file, printable(message))

    def exts(self, d: dict[str, Any], path: str) -> dict[str, Any]:
        """``d``'s extensions object (noting unsupported extension names for a warning)."""
        e = d.get("extensions")
        if e is None:
            return {}
        e = as_obj(self.src, e, join(path, "extensions"))
        for key in e:
            if key not in SUPPORTED_EXTENSIONS and key not in self.unsupported:
                self.unsupported[key] = None
        return e

    def req_index(self, d: dict[str, Any], key: str, path: str, n: int, what: str) -> int:
        i = index_field(self.src, d, key, path, n, what, required=True)
        assert i is not None
        return i

    def name(self, d: dict[str, Any], path: str, k: int) -> str:
        v = d.get("name")
        if v is None:
            return str(k)
        return as_str(self.src, v, join(path, "name"))

    def items(self, key: str) -> list[Any]:
        return list_field(self.src, self.doc, key, "")

    # ------------------------------------------------------------------ the document

    def build(self) -> Document:
        src, doc = self.src, self.doc
        used = tuple(as_str(src, v, f"extensionsUsed[{k}]")
                     for k, v in enumerate(list_field(src, doc, "extensionsUsed", "")))
        required = [as_str(src, v, f"extensionsRequired[{k}]")
                    for k, v in enumerate(list_field(src, doc, "extensionsRequired", ""))]
        for name in required:
            if name not in SUPPORTED_EXTENSIONS:
                raise src.error("extensionsRequired", f"extension {name[:100]!r} is required but not supported "
                                                      f"(supported: {', '.join(sorted(SUPPORTED_EXTENSIONS))})")
        self.required = frozenset(required)
        for name in used:
            if name not in SUPPORTED_EXTENSIONS:
                self.unsupported.setdefault(name, None)
        root_ext = self.exts(doc, "")

        buffers = Buffers(src, doc, self.base, self.container.bin, self.container.is_glb, self.budget, self.deps)
        self.acc = Accessors(src, doc, buffers, self.budget, self.required, self.warn)

        self.n_nodes = len(self.items("nodes"))
        self.n_skins = len(self.items("skins"))
        self.n_cameras = len(self.items("cameras"))

        samplers = tuple(self.sampler(k, s) for k, s in enumerate(self.items("samplers")))
        images = tuple(self.image(k, im) for k, im in enumerate(self.items("images")))
        textures = tuple(self.texture(k, t, len(images), samplers) for k, t in enumerate(self.items("textures")))
        self.n_textures = len(textures)
        self.n_materials = len(self.items("materials"))
        materials = tuple(self.material(k, m) for k, m in enumerate(self.items("materials")))
        meshes = tuple(self.mesh(k, m) for k, m in enumerate(self.items("meshes")))
        cameras = tuple(self.camera(k, c) for k, c in enumerate(self.items("cameras")))
        lights = self.lights(root_ext)
        self.meshes = meshes
        nodes = tuple(self.node(k, nd, len(lights)) for k, nd in enumerate(self.items("nodes")))
        parents = self.hierarchy(nodes)
        scenes, scene = self.scenes(parents)
        skins = tuple(self.skin(k, s) for k, s in enumerate(self.items("skins")))
        self.check_skinned(nodes, skins)
        self.nodes = nodes
        animations = tuple(self.animation(k, a) for k, a in enumerate(self.items("animations")))

        for name in self.unsupported:
            self.warn(f"extension {name[:100]} is not supported; ignored")
        return Document(
            path=str(Path(self.path).absolute()), nodes=nodes, scenes=scenes, scene=scene, meshes=meshes,
            materials=materials, textures=textures, images=images, cameras=cameras, lights=lights, skins=skins,
            animations=animations, extensions_used=used, dependencies=tuple(self.deps), parents=parents,
        )

    # ------------------------------------------------------------------ textures and materials

    def sampler(self, k: int, s: Any) -> Sampler:
        src, path = self.src, f"samplers[{k}]"
        s = as_obj(src, s, path)
        self.exts(s, path)
        return Sampler(
            mag_filter=enum_field(src, s, "magFilter", path, MAG_FILTERS, None),
            min_filter=enum_field(src, s, "minFilter", path, MIN_FILTERS, None),
            wrap_s=enum_field(src, s, "wrapS", path, WRAPS, 10497),
            wrap_t=enum_field(src, s, "wrapT", path, WRAPS, 10497),
        )

    def image(self, k: int, im: Any) -> Image:
        src, path = self.src, f"images[{k}]"
        im = as_obj(src, im, path)
        self.exts(im, path)
        name = self.name(im, path, k)
        uri = str_field(src, im, "uri", path, None)
        mime = str_field(src, im, "mimeType", path, None)
        bv = im.get("bufferView")
        if uri is not None and bv is not None:
            raise src.error(path, "an image has either a uri or a bufferView, not both")
        if uri is not None:
            up = join(path, "uri")
            if is_data_uri(uri):
                du = decode_data_uri(src, uri, up)
                self.budget.charge_read(len(du.data), up)
                return Image(name, data=du.data, mime_type=mime or du.mime_type or _sniff_mime(du.data))
            fp = resolve_uri(src, uri, self.base, up)
            stat_regular(src, fp, up, "image")
            if str(fp) not in self.deps:
                self.deps.append(str(fp))
            return Image(name, path=str(fp), mime_type=mime)
        if bv is not None:
            j = self.acc.view_index(bv, join(path, "bufferView"))
            view = self.acc.view(j)
            self.budget.charge_decoded(len(view.data), join(path, "bufferView"))
            data = bytes(view.data)
            return Image(name, data=data, mime_type=mime or _sniff_mime(data))
        raise src.error(path, "an image needs a uri or a bufferView")

    def texture(self, k: int, t: Any, n_images: int, samplers: tuple[Sampler, ...]) -> Texture:
        src, path = self.src, f"textures[{k}]"
        t = as_obj(src, t, path)
        ext = self.exts(t, path)
        image = index_field(src, t, "source", path, n_images, "images")
        if WEBP in ext:                    # EXT_texture_webp: its WebP source wins (Pillow decodes it)
            q = join(path, f"extensions.{WEBP}")
            webp = index_field(src, as_obj(src, ext[WEBP], q), "source", q, n_images, "images")
            if webp is not None:
                image = webp
        smp = index_field(src, t, "sampler", path, len(samplers), "samplers")
        return Texture(image=image, sampler=Sampler() if smp is None else samplers[smp])

    def texture_info(self, d: dict[str, Any], key: str, path: str, scale_key: str | None = None) -> TextureInfo | None:
        src = self.src
        ti = obj_field(src, d, key, path)
        if ti is None:
            return None
        p = join(path, key)
        index = self.req_index(ti, "index", p, self.n_textures, "textures")
        texcoord = int_field_(src, ti, "texCoord", p, 0)
        scale = 1.0 if scale_key is None else num_field(src, ti, scale_key, p, 1.0)
        ext = self.exts(ti, p)
        transform = None
        if TEXTURE_TRANSFORM in ext:
            q = join(p, f"extensions.{TEXTURE_TRANSFORM}")
            x = as_obj(src, ext[TEXTURE_TRANSFORM], q)
            off = nums_field(src, x, "offset", q, 2, (0.0, 0.0))
            scl = nums_field(src, x, "scale", q, 2, (1.0, 1.0))
            transform = TextureTransform(offset=(off[0], off[1]), rotation=num_field(src, x, "rotation", q, 0.0),
                                         scale=(scl[0], scl[1]))
            texcoord = int_field_(src, x, "texCoord", q, texcoord)
        return TextureInfo(texture=index, texcoord=texcoord, transform=transform, scale=scale)

    def material(self, k: int, m: Any) -> Material:
        src, path = self.src, f"materials[{k}]"
        m = as_obj(src, m, path)
        pbr = obj_field(src, m, "pbrMetallicRoughness", path) or {}
        pp = join(path, "pbrMetallicRoughness")
        self.exts(pbr, pp)
        base = nums_field(src, pbr, "baseColorFactor", pp, 4, (1.0, 1.0, 1.0, 1.0))
        emissive = nums_field(src, m, "emissiveFactor", path, 3, (0.0, 0.0, 0.0))
        ext = self.exts(m, path)
        strength = 1.0
        if "KHR_materials_emissive_strength" in ext:
            q = join(path, "extensions.KHR_materials_emissive_strength")
            strength = num_field(src, as_obj(src, ext["KHR_materials_emissive_strength"], q), "emissiveStrength",
                                 q, 1.0, lo=0.0)
        unlit = False
        if "KHR_materials_unlit" in ext:
            as_obj(src, ext["KHR_materials_unlit"], join(path, "extensions.KHR_materials_unlit"))
            unlit = True
        return Material(
            name=self.name(m, path, k),
            base_color=(base[0], base[1], base[2], base[3]),
            base_color_texture=self.texture_info(pbr, "baseColorTexture", pp),
            metallic=num_field(src, pbr, "metallicFactor", pp, 1.0),
            roughness=num_field(src, pbr, "roughnessFactor", pp, 1.0),
            metallic_roughness_texture=self.texture_info(pbr, "metallicRoughnessTexture", pp),
            normal_texture=self.texture_info(m, "normalTexture", path, "scale"),
            occlusion_texture=self.texture_info(m, "occlusionTexture", path, "strength"),
            emissive=(emissive[0], emissive[1], emissive[2]),
            emissive_texture=self.texture_info(m, "emissiveTexture", path),
            emissive_strength=strength,
            alpha_mode=enum_field(src, m, "alphaMode", path, ALPHA_MODES, "OPAQUE"),
            alpha_cutoff=num_field(src, m, "alphaCutoff", path, 0.5, lo=0.0),
            double_sided=bool_field(src, m, "doubleSided", path, False),
            unlit=unlit,
        )

    # ------------------------------------------------------------------ meshes

    def mesh(self, k: int, m: Any) -> Mesh:
        src, path = self.src, f"meshes[{k}]"
        m = as_obj(src, m, path)
        self.exts(m, path)
        plist = list_field(src, m, "primitives", path, required=True)
        if not plist:
            raise src.error(join(path, "primitives"), "a mesh needs at least one primitive")
        prims = tuple(self.primitive(k, j, p) for j, p in enumerate(plist))
        ntargets = len(prims[0].targets)
        for j, p in enumerate(prims):
            if len(p.targets) != ntargets:
                raise src.error(f"{path}.primitives[{j}].targets", f"{len(p.targets)} morph targets; primitive 0 "
                                                                   f"has {ntargets} (all must have as many)")
        weights: tuple[float, ...] = ()
        if "weights" in m:
            weights = nums(src, m["weights"], join(path, "weights"), ntargets)
        return Mesh(name=self.name(m, path, k), primitives=prims, weights=weights)

    def primitive(self, mi: int, pi: int, p: Any) -> Primitive:
        src, acc = self.src, self.acc
        path = f"meshes[{mi}].primitives[{pi}]"
        p = as_obj(src, p, path)
        mode = enum_field(src, p, "mode", path, (0, 1, 2, 3, 4, 5, 6), 4)
        attrs = obj_field(src, p, "attributes", path, required=True)
        assert attrs is not None
        ap = join(path, "attributes")
        ids = {key: acc.index(v, join(ap, key)) for key, v in attrs.items()}
        material = index_field(src, p, "material", path, self.n_materials, "materials")
        ext = self.exts(p, path)
        draco: dict[str, np.ndarray] = {}
        draco_indices: np.ndarray | None = None
        use_draco = False
        if DRACO in ext:
            ii = acc.index(p["indices"], join(path, "indices")) if "indices" in p else None
            got = self.draco(path, ext[DRACO], ids, ii)
            if got is not None:
                draco, draco_indices = got
                use_draco = True

        decoded: dict[str, np.ndarray] = {}

        def attr(name: str, usage: A.Usage) -> np.ndarray | None:
            if name in draco:
                a = draco[name]
            elif name in ids:
                a = acc.get(ids[name], join(ap, name), usage)
            else:
                return None
            decoded[name] = a
            return a

        positions = attr("POSITION", A.POSITION)
        if positions is None:
            raise src.error(ap, "POSITION is required")
        n = len(positions)
        normals = attr("NORMAL", A.NORMAL)
        tangents = attr("TANGENT", A.TANGENT)
        uv0 = attr("TEXCOORD_0", A.TEXCOORD)
        uv1 = attr("TEXCOORD_1", A.TEXCOORD)
        colors = attr("COLOR_0", A.COLOR)
        joint_sets: list[np.ndarray] = []
        weight_sets: list[np.ndarray] = []
        while True:
            s = len(joint_sets)
            j = attr(f"JOINTS_{s}", A.JOINTS)
            if j is None:
                break
            joint_sets.append(j)
        while True:
            s = len(weight_sets)
            w = attr(f"WEIGHTS_{s}", A.WEIGHTS)
            if w is None:
                break
            weight_sets.append(w)
        if len(joint_sets) != len(weight_sets):
            raise src.error(ap, f"{len(joint_sets)} JOINTS_n sets but {len(weight_sets)} WEIGHTS_n sets "
                                f"(each JOINTS_n needs its WEIGHTS_n)")
        # every attribute, decoded or not, has as many elements as POSITION
        for name in sorted(set(ids) | set(draco)):
            cnt = len(decoded[name]) if name in decoded else (
                len(draco[name]) if name in draco else acc.count(ids[name]))
            if cnt != n:
                raise src.error(join(ap, name), f"{cnt} elements; POSITION has {n} (all attributes of a primitive "
                                                f"must have as many)")

        indices: np.ndarray | None = None
        if use_draco and draco_indices is not None:
            indices = draco_indices
        elif "indices" in p:
            ii = acc.index(p["indices"], join(path, "indices"))
            indices = acc.get(ii, join(path, "indices"), A.INDICES).reshape(-1)
        if indices is not None and indices.size and int(indices.max()) >= n:
            bad = int(indices.max())
            raise src.error(join(path, "indices"), f"index {bad} is out of range: the primitive has {n} vertices")

        if colors is not None and colors.shape[1] == 3:
            rgba = np.ones((n, 4), np.float32)
            rgba[:, :3] = colors
            colors = rgba
        joints = None
        weights = None
        if joint_sets:
            joints = joint_sets[0] if len(joint_sets) == 1 else np.hstack(joint_sets)
            weights = weight_sets[0] if len(weight_sets) == 1 else np.hstack(weight_sets)

        targets = []
        for t, tj in enumerate(list_field(src, p, "targets", path)):
            tp = f"{path}.targets[{t}]"
            tj = as_obj(src, tj, tp)
            out: dict[str, np.ndarray] = {}
            for key, v in tj.items():
                ti = acc.index(v, join(tp, key))
                usage = {"POSITION": A.TARGET_POSITION, "NORMAL": A.TARGET_NORMAL,
                         "TANGENT": A.TARGET_TANGENT}.get(key)
                cnt = acc.count(ti)
                if cnt != n:
                    raise src.error(join(tp, key), f"{cnt} elements; the primitive has {n} vertices")
                if usage is not None:
                    out[key] = acc.get(ti, join(tp, key), usage)
            targets.append(out)

        return Primitive(mode=mode, positions=positions, normals=normals, tangents=tangents, uv0=uv0, uv1=uv1,
                         colors=colors, joints=joints, weights=weights, indices=indices, material=material,
                         targets=tuple(targets))

    def draco(self, path: str, ext: Any, ids: dict[str, int],
              indices: int | None) -> tuple[dict[str, np.ndarray], np.ndarray | None] | None:
        """The primitive's Draco-decoded attributes and indices; None: use the uncompressed fallback."""
        src, acc = self.src, self.acc
        q = join(path, f"extensions.{DRACO}")
        d = as_obj(src, ext, q)
        bvi = self.req_index(d, "bufferView", q, len(acc.views), "bufferViews")
        amap = obj_field(src, d, "attributes", q, required=True)
        assert amap is not None
        uids = {name: as_int(src, v, join(q, f"attributes.{name}"), lo=0) for name, v in amap.items()}
        fallback = list(ids.values()) + ([] if indices is None else [indices])
        if (not compression.have_draco() and DRACO not in self.required and "POSITION" in ids
                and all(acc.header(i).buffer_view is not None for i in fallback)):
                self.warn(f"{DRACO}: DracoPy is not installed; {path} uses its uncompressed fallback "
                          f"({compression.INSTALL_HINT})")
                return None
        dd = self._draco_cache.get(bvi)
        if dd is None:
            view = acc.view(bvi)
            dd = compression.decode_draco(src, view.data, q)
            self.budget.charge_decoded(sum(a.data.nbytes for a in dd.attributes.values())
                                       + (0 if dd.faces is None else dd.faces.nbytes), q)
            self._draco_cache[bvi] = dd
        out: dict[str, np.ndarray] = {}
        for name, uid in uids.items():
            np_ = join(q, f"attributes.{name}")
            da = dd.attributes.get(uid)
            if da is None:
                raise src.error(np_, f"the Draco data has no attribute with unique id {uid}")
            usage = attribute_usage(name)
            if usage is None:
                continue
            if name in ids:
                h = acc.check(ids[name], join(path, f"attributes.{name}"), usage)
                normalized, ncomp = h.normalized, {h.ncomp}
            else:
                normalized = da.data_type not in (9, 10) and name.startswith(("COLOR_", "WEIGHTS_"))
                ncomp = {A.TYPE_COMPONENTS[t] for t in usage.types}
            if da.data.ndim != 2 or da.data.shape[1] not in ncomp:
                raise src.error(np_, f"the Draco attribute has {da.data.shape[-1]} components, "
                                     f"expected {' or '.join(map(str, sorted(ncomp)))}")
            arr = compression.draco_to(src, da, normalized, usage.out, np_)
            if usage.finite and arr.dtype.kind == "f" and not bool(np.isfinite(arr).all()):
                raise src.error(np_, f"{name} contains NaN or infinite values")
            out[name] = arr
        if "POSITION" not in out and "POSITION" not in ids:
            raise src.error(join(path, "attributes"), "POSITION is required")
        return out, dd.faces

    # ------------------------------------------------------------------ cameras and lights

    def camera(self, k: int, c: Any) -> Camera:
        src, path = self.src, f"cameras[{k}]"
        c = as_obj(src, c, path)
        self.exts(c, path)
        if "type" not in c:
            raise src.error(path, "type is required")
        type_ = enum_field(src, c, "type", path, ("perspective", "orthographic"), None)
        name = self.name(c, path, k)
        o = obj_field(src, c, type_, path, required=True)
        assert o is not None
        p = join(path, type_)
        if type_ == "perspective":
            znear = num_field(src, o, "znear", p, above=0.0)
            zfar = num_field(src, o, "zfar", p, None)
            if zfar is not None and not zfar > znear:
                raise src.error(join(p, "zfar"), f"zfar {zfar:g} must be greater than znear {znear:g}")
            return Camera(name, "perspective", yfov=num_field(src, o, "yfov", p, above=0.0),
                          aspect_ratio=num_field(src, o, "aspectRatio", p, None, above=0.0), znear=znear, zfar=zfar)
        xmag = num_field(src, o, "xmag", p)
        ymag = num_field(src, o, "ymag", p)
        for key, v in (("xmag", xmag), ("ymag", ymag)):
            if v == 0.0:
                raise src.error(join(p, key), f"{key} must not be zero")
        znear = num_field(src, o, "znear", p, lo=0.0)
        zfar = num_field(src, o, "zfar", p)
        if not zfar > znear:
            raise src.error(join(p, "zfar"), f"zfar {zfar:g} must be greater than znear {znear:g}")
        return Camera(name, "orthographic", znear=znear, zfar=zfar, xmag=xmag, ymag=ymag)

    def lights(self, root_ext: dict[str, Any]) -> tuple[Light, ...]:
        src = self.src
        if LIGHTS not in root_ext:
            return ()
        q = f"extensions.{LIGHTS}"
        lp = as_obj(src, root_ext[LIGHTS], q)
        out = []
        for k, li in enumerate(list_field(src, lp, "lights", q)):
            path = f"{q}.lights[{k}]"
            li = as_obj(src, li, path)
            if "type" not in li:
                raise src.error(path, "type is required")
            type_ = enum_field(src, li, "type", path, ("directional", "point", "spot"), None)
            color = nums_field(src, li, "color", path, 3, (1.0, 1.0, 1.0))
            inner, outer = 0.0, math.pi / 4.0
            if type_ == "spot":
                sp = obj_field(src, li, "spot", path, required=True)
                assert sp is not None
                spp = join(path, "spot")
                inner = num_field(src, sp, "innerConeAngle", spp, 0.0, lo=0.0)
                outer = num_field(src, sp, "outerConeAngle", spp, math.pi / 4.0, hi=math.pi / 2.0)
                if not inner < outer:
                    raise src.error(join(spp, "innerConeAngle"), f"innerConeAngle {inner:g} must be less than "
                                                                 f"outerConeAngle {outer:g}")
            out.append(Light(
                name=self.name(li, path, k), type=type_, color=(color[0], color[1], color[2]),
                intensity=num_field(src, li, "intensity", path, 1.0, lo=0.0),
                range=num_field(src, li, "range", path, None, above=0.0), inner_cone=inner, outer_cone=outer,
            ))
        return tuple(out)

    # ------------------------------------------------------------------ nodes and scenes

    def node(self, k: int, nd: Any, n_lights: int) -> Node:
        src, path = self.src, f"nodes[{k}]"
        if type(nd) is not dict:
            nd = as_obj(src, nd, path)
        name = nd.get("name")
        if type(name) is not str:
            name = self.name(nd, path, k)
        children: tuple[int, ...] = ()
        ch = nd.get("children")
        if ch is not None:
            n = self.n_nodes
            if type(ch) is list and all(type(c) is int and 0 <= c < n for c in ch):    # the common case, fast
                children = tuple(ch)
            else:
                cp = join(path, "children")
                children = tuple(as_index(src, c, f"{cp}[{j}]", n, "nodes")
                                 for j, c in enumerate(as_list(src, ch, cp)))
        matrix = None
        if "matrix" in nd:
            m = nums(src, nd["matrix"], join(path, "matrix"), 16)
            matrix = np.array(m, np.float64).reshape(4, 4).T.copy()
        t: Any = (0.0, 0.0, 0.0)
        r: Any = (0.0, 0.0, 0.0, 1.0)
        s: Any = (1.0, 1.0, 1.0)
        if "translation" in nd:
            t = nums(src, nd["translation"], join(path, "translation"), 3)
        if "rotation" in nd:
            r = nums(src, nd["rotation"], join(path, "rotation"), 4)
        if "scale" in nd:
            s = nums(src, nd["scale"], join(path, "scale"), 3)
        mesh = index_field(src, nd, "mesh", path, len(self.meshes), "meshes") if "mesh" in nd else None
        skin = index_field(src, nd, "skin", path, self.n_skins, "skins") if "skin" in nd else None
        camera = index_field(src, nd, "camera", path, self.n_cameras, "cameras") if "camera" in nd else None
        weights = None
        if "weights" in nd:
            wl = as_list(src, nd["weights"], join(path, "weights"))
            weights = nums(src, wl, join(path, "weights"), len(wl))
            if mesh is not None:
                nt = len(self.meshes[mesh].primitives[0].targets)
                if len(weights) != nt:
                    raise src.error(join(path, "weights"), f"{len(weights)} weights; meshes[{mesh}] has "
                                                           f"{nt} morph targets")
        light = None
        instancing = None
        if "extensions" in nd:
            ext = self.exts(nd, path)
            if LIGHTS in ext:
                q = join(path, f"extensions.{LIGHTS}")
                light = self.req_index(as_obj(src, ext[LIGHTS], q), "light", q, n_lights, "lights")
            if INSTANCING in ext:
                instancing = self.instancing(join(path, f"extensions.{INSTANCING}"), ext[INSTANCING])
        return Node(name=name, children=children, matrix=matrix, translation=t, rotation=r, scale=s, mesh=mesh,
                    skin=skin, camera=camera, light=light, weights=weights, instancing=instancing)

    def instancing(self, q: str, ext: Any) -> dict[str, np.ndarray] | None:
        src, acc = self.src, self.acc
        x = as_obj(src, ext, q)
        attrs = obj_field(src, x, "attributes", q, required=True)
        assert attrs is not None
        ap = join(q, "attributes")
        usages = {"TRANSLATION": A.INSTANCE_TRANSLATION, "ROTATION": A.INSTANCE_ROTATION, "SCALE": A.INSTANCE_SCALE}
        out: dict[str, np.ndarray] = {}
        count = None
        for key, v in attrs.items():
            i = acc.index(v, join(ap, key))
            c = acc.count(i)
            if count is not None and c != count:
                raise src.error(join(ap, key), f"{c} instances; the other attributes have {count}")
            count = c
            if key in usages:
                out[key] = acc.get(i, join(ap, key), usages[key])
        return out or None

    def hierarchy(self, nodes: tuple[Node, ...]) -> tuple[int, ...]:
        """Each node's parent (-1: a root); one parent each, no cycles (checked without recursion)."""
        src = self.src
        n = len(nodes)
        parents = [-1] * n
        for i, nd in enumerate(nodes):
            for j, c in enumerate(nd.children):
                if c == i:
                    raise src.error(f"nodes[{i}].children[{j}]", f"node {i} is its own child")
                if parents[c] != -1:
                    what = "listed twice" if parents[c] == i else f"already a child of node {parents[c]}"
                    raise src.error(f"nodes[{i}].children[{j}]", f"node {c} is {what} (a node has at most one parent)")
                parents[c] = i
        state = bytearray(n)            # 0 unseen, 1 on the current walk, 2 done
        for s in range(n):
            if state[s]:
                continue
            walk = []
            x = s
            while x != -1 and state[x] == 0:
                state[x] = 1
                walk.append(x)
                x = parents[x]
            if x != -1 and state[x] == 1:
                p = parents[x]
                j = nodes[p].children.index(x)
                raise src.error(f"nodes[{p}].children[{j}]", f"node {x} is its own ancestor (a cycle in the node "
                                                             f"hierarchy)")
            for y in walk:
                state[y] = 2
        return tuple(parents)

    def scenes(self, parents: tuple[int, ...]) -> tuple[tuple[tuple[int, ...], ...], int]:
        src = self.src
        out = []
        for k, sc in enumerate(self.items("scenes")):
            path = f"scenes[{k}]"
            sc = as_obj(src, sc, path)
            self.exts(sc, path)
            np_ = join(path, "nodes")
            roots = tuple(as_index(src, v, f"{np_}[{j}]", self.n_nodes, "nodes")
                          for j, v in enumerate(list_field(src, sc, "nodes", path)))
            seen: set[int] = set()
            for j, r in enumerate(roots):
                if parents[r] != -1:
                    raise src.error(f"{np_}[{j}]", f"node {r} is not a root: it is a child of node {parents[r]}")
                if r in seen:
                    raise src.error(f"{np_}[{j}]", f"node {r} is listed twice")
                seen.add(r)
            out.append(roots)
        scene = index_field(src, self.doc, "scene", "", len(out), "scenes")
        if scene is None:
            scene = 0 if out else -1
        return tuple(out), scene

    # ------------------------------------------------------------------ skins

    def skin(self, k: int, s: Any) -> Skin:
        src, path = self.src, f"skins[{k}]"
        s = as_obj(src, s, path)
        self.exts(s, path)
        jp = join(path, "joints")
        jl = list_field(src, s, "joints", path, required=True)
        if not jl:
            raise src.error(jp, "a skin needs at least one joint")
        joints = tuple(as_index(src, v, f"{jp}[{j}]", self.n_nodes, "nodes") for j, v in enumerate(jl))
        if len(set(joints)) != len(joints):
            seen: set[int] = set()
            for j, v in enumerate(joints):
                if v in seen:
                    raise src.error(f"{jp}[{j}]", f"node {v} is listed twice")
                seen.add(v)
        nj = len(joints)
        ibm = index_field(src, s, "inverseBindMatrices", path, len(self.acc), "accessors")
        if ibm is None:
            inverse = np.broadcast_to(np.eye(4), (nj, 4, 4)).copy()
        else:
            ip = join(path, "inverseBindMatrices")
            arr = self.acc.get(ibm, ip, A.INVERSE_BIND)
            if len(arr) < nj:
                raise src.error(ip, f"accessors[{ibm}] has {len(arr)} matrices; the skin has {nj} joints")
            inverse = np.ascontiguousarray(arr[:nj].astype(np.float64).reshape(nj, 4, 4).transpose(0, 2, 1))
        skeleton = index_field(src, s, "skeleton", path, self.n_nodes, "nodes")
        return Skin(name=self.name(s, path, k), joints=joints, inverse_bind=inverse, skeleton=skeleton)

    def check_skinned(self, nodes: tuple[Node, ...], skins: tuple[Skin, ...]) -> None:
        """JOINTS_n of a skinned node's mesh index its skin's joints."""
        for k, nd in enumerate(nodes):
            if nd.mesh is None or nd.skin is None:
                continue
            nj = len(skins[nd.skin].joints)
            for j, p in enumerate(self.meshes[nd.mesh].primitives):
                if p.joints is None or not p.joints.size:
                    continue
                key = (nd.mesh, j)
                mx = self._joint_max.get(key)
                if mx is None:
                    mx = self._joint_max[key] = int(p.joints.max())
                if mx >= nj:
                    raise self.src.error(f"nodes[{k}].skin", f"meshes[{nd.mesh}].primitives[{j}] uses joint {mx} "
                                                             f"but skins[{nd.skin}] has {nj} joints")

    # ------------------------------------------------------------------ animations

    def animation(self, k: int, an: Any) -> Animation:
        src, acc = self.src, self.acc
        path = f"animations[{k}]"
        an = as_obj(src, an, path)
        self.exts(an, path)
        sjson = list_field(src, an, "samplers", path, required=True)
        cjson = list_field(src, an, "channels", path, required=True)
        channels = []
        need: dict[int, tuple[int, str, int]] = {}          # sampler -> (components, path, channel)
        for c, ch in enumerate(cjson):
            cp = f"{path}.channels[{c}]"
            ch = as_obj(src, ch, cp)
            si = self.req_index(ch, "sampler", cp, len(sjson), "samplers in this animation")
            tgt = obj_field(src, ch, "target", cp, required=True)
            assert tgt is not None
            tp = join(cp, "target")
            self.exts(tgt, tp)
            target_path = str_field(src, tgt, "path", tp)
            if target_path == "pointer":                      # KHR_animation_pointer
                continue
            if target_path not in ANIM_PATHS:
                raise src.error(join(tp, "path"), f"unknown value {target_path[:60]!r}; expected one of "
                                                  f"{', '.join(ANIM_PATHS)}")
            node = index_field(src, tgt, "node", tp, self.n_nodes, "nodes")
            if node is None:                                  # targeted by an extension
                continue
            if target_path == "weights":
                mesh = self.nodes[node].mesh
                ncomp = 0 if mesh is None else len(self.meshes[mesh].primitives[0].targets)
                if ncomp == 0:
                    raise src.error(join(tp, "node"), f"animates the morph weights of node {node}, whose mesh has no "
                                                      f"morph targets")
            else:
                ncomp = 4 if target_path == "rotation" else 3
            prev = need.get(si)
            if prev is not None and (prev[0], prev[1] == "rotation") != (ncomp, target_path == "rotation"):
                raise src.error(join(cp, "sampler"), f"sampler {si} also drives channel {prev[2]} ({prev[1]}) with "
                                                     f"outputs of another shape")
            need[si] = (ncomp, target_path, c)
            channels.append(Channel(sampler=si, node=node, path=target_path))
        samplers = []
        for s, sm in enumerate(sjson):
            sp = f"{path}.samplers[{s}]"
            sm = as_obj(src, sm, sp)
            ii = self.req_index(sm, "input", sp, len(acc), "accessors")
            oi = self.req_index(sm, "output", sp, len(acc), "accessors")
            interp = enum_field(src, sm, "interpolation", sp, INTERPOLATIONS, "LINEAR")
            times = acc.get(ii, join(sp, "input"), A.ANIM_INPUT).reshape(-1)
            if float(times[0]) < 0.0:
                raise src.error(join(sp, "input"), f"key time {float(times[0]):g} is negative")
            if times.size > 1:
                dec = times[1:] < times[:-1]
                if bool(dec.any()):
                    q = int(np.argmax(dec)) + 1
                    raise src.error(join(sp, "input"), f"key times decrease at key {q} "
                                                       f"({float(times[q - 1]):g} -> {float(times[q]):g})")
            rows = times.size * (3 if interp == "CUBICSPLINE" else 1)
            want = need.get(s)
            op = join(sp, "output")
            if want is None:
                out = acc.get(oi, op, ANIM_ANY)
            else:
                ncomp, target_path, _ = want
                usage = {"rotation": A.ANIM_ROTATION, "weights": A.ANIM_WEIGHTS}.get(target_path, A.ANIM_TRS)
                out = acc.get(oi, op, usage)
                if out.size != rows * ncomp:
                    raise src.error(op, f"accessors[{oi}] has {out.size} values; {times.size} keys ({interp}) "
                                        f"of {ncomp} components need {rows * ncomp}")
                out = out.reshape(rows, ncomp)
            samplers.append(AnimationSampler(input=times, output=out, interpolation=interp))
        return Animation(name=self.name(an, path, k), channels=tuple(channels), samplers=tuple(samplers))


def int_field_(src: Src, d: dict[str, Any], key: str, path: str, default: int) -> int:
    """A non-negative integer field (texCoord)."""
    v = d.get(key)
    if v is None:
        return default
    return as_int(src, v, join(path, key), lo=0)

