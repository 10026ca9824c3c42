"""Validate scene data against the models; collect every error with its ``file:line:col``.

All errors are collected (pydantic's, mapped to their YAML position by :mod:`.error_map`,
and the cross-reference checks: material names, unique object and particle-system names, light,
shadow and particle limits, meshes
and textures on disk, features not supported yet) and raised together as one
:class:`SceneError`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from ..errors import Diagnostic, SceneError
from ..io.paths import resolve_relative
from ..io.scene_files import is_mesh_path
from ..io.yamlmarks import Loc, Marks, dotted_path, load_yaml_with_marks
from . import models as m


@dataclass(frozen=True)
class ParsedScene:
    """A validated scene with where it came from."""

    scene: m.Scene
    path: Path          # the scene file
    marks: Marks
    text: str
    #: Values derived from the scene once and reused by every frame compiled from it (the
    #: compile stages' time-independent work, see ``compile/evaluate.py``); never compared.
    memo: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def base_dir(self) -> Path:
        return self.path.parent

    def resolve(self, rel: str) -> Path:
        return resolve_relative(self.base_dir, rel)


def _written_face(loc: Loc, marks: Marks) -> Loc:
    """A skybox face's location as the file writes it: the validated scene names faces px ..
    nz, the file may use an alias (front, right...)."""
    if loc[:2] != ("skybox", "faces") or len(loc) != 3:
        return loc
    faces = marks.find(loc[:2])
    if marks.find(loc) != faces:
        return loc
    for alias, face in m.SKYBOX_ALIASES.items():
        if face == loc[2] and marks.find(loc[:2] + (alias,)) != faces:
            return loc[:2] + (alias,)
    return loc


def _semantic_diagnostics(scene: m.Scene, marks: Marks, path: Path) -> list[Diagnostic]:
    file = str(path)
    diags: list[Diagnostic] = []

    def add(loc: Loc, msg: str, prefer_key: bool = False) -> None:
        line, col = marks.find(loc, prefer_key=prefer_key)
        diags.append(Diagnostic(file, line, col, dotted_path(loc), msg))

    for key in m.NOT_SUPPORTED_YET:
        if getattr(scene, key) is not None:
            add((key,), f"'{key}' is not supported yet in this version of ggl", prefer_key=True)

    lights = [lt for lt in scene.lights if lt.type != "ambient"]
    if len(lights) > m.MAX_LIGHTS:
        add(("lights",), f"too many lights: {len(lights)} (at most {m.MAX_LIGHTS} non-ambient lights)",
            prefer_key=True)

    shadowed = [i for i, lt in enumerate(scene.lights) if getattr(lt, "shadow", False)]
    for i in shadowed[m.MAX_SHADOWS:]:
        add(("lights", i, "shadow"), f"too many lights with shadows: {len(shadowed)} (at most {m.MAX_SHADOWS})",
            prefer_key=True)

    mats = scene.materials

    def check_material(name: str | None, loc: Loc) -> None:
        if name is not None and name not in mats:
            known = ", ".join(sorted(mats)) or "none defined"
            from .error_map import suggest
            add(loc, f"unknown material '{name}'{suggest(name, mats)} (materials: {known})")

    from ..io.scene_files import declared_files
    for f in declared_files(scene, path.parent):
        if f.kind == "mesh":
            from ..assets.registry_names import MODEL_EXTENSIONS
            suffix = f.path.suffix.lower()
            if suffix not in MODEL_EXTENSIONS:
                add(f.loc, f"unsupported mesh file type '{suffix or f.written}': supported are "
                    + ", ".join(MODEL_EXTENSIONS))
                continue
        if f.kind in ("skybox", "environment"):
            from ..assets.registry_names import ENVIRONMENT_EXTENSIONS
            suffix = f.path.suffix.lower()
            if suffix not in ENVIRONMENT_EXTENSIONS:
                add(_written_face(f.loc, marks), f"unsupported {f.kind} image type '{suffix or f.written}': "
                    "supported are " + ", ".join(ENVIRONMENT_EXTENSIONS))
                continue
        from ..assets.files import asset_path_problem
        problem = asset_path_problem(f.path, f.kind)
        if problem:
            add(_written_face(f.loc, marks), problem)

    if scene.ground is not None:
        check_material(scene.ground.material, ("ground", "material"))
    env = scene.environment
    if env is not None and env.from_skybox and scene.skybox is None:
        add(("environment", "source"), "environment source 'skybox' needs a skybox: add a 'skybox:' section "
            "or give an image path (.hdr, .exr, .png, .jpg)")

    names: dict[str, Loc] = {}
    for obj, loc in m.iter_objects(scene.objects):
        check_material(obj.material, loc + ("material",))
        if obj.name is not None:
            if obj.name in names:
                add(loc + ("name",),
                    f"duplicate object name '{obj.name}' (first used at {dotted_path(names[obj.name])})")
            else:
                names[obj.name] = loc
        gltf = obj.mesh.lower().endswith((".gltf", ".glb"))
        for key in ("gltf_scene", "clip"):
            if getattr(obj, key) is not None and not gltf:
                add(loc + (key,), f"'{key}' needs a glTF model (a .gltf or .glb mesh), not '{obj.mesh}'",
                    prefer_key=True)
        if not is_mesh_path(obj.mesh) and obj.mesh not in m.BUILTIN_MESHES:
            from .error_map import suggest
            add(loc + ("mesh",), f"unknown built-in mesh '{obj.mesh}'{suggest(obj.mesh, m.BUILTIN_MESHES)}: "
                f"use one of {', '.join(m.BUILTIN_MESHES)} or a path to an .obj file")
    systems = scene.particles or []
    total = 0
    for i, p in enumerate(systems):
        total += p.count
        if p.name is not None:
            if p.name in names:
                add(("particles", i, "name"),
                    f"duplicate name '{p.name}' (first used at {dotted_path(names[p.name])})")
            else:
                names[p.name] = ("particles", i)
    if total > m.MAX_PARTICLES:
        add(("particles",), f"too many particles: the systems' counts add up to {total:,} "
            f"(at most {m.MAX_PARTICLES:,} in one scene)", prefer_key=True)

    light_names: dict[str, int] = {}
    for i, lt in enumerate(scene.lights):
        if lt.name is not None:
            if lt.name in light_names:
                add(("lights", i, "name"),
                    f"duplicate light name '{lt.name}' (first used at lights[{light_names[lt.name]}])")
            else:
                light_names[lt.name] = i

    object_names = [n for n, loc in names.items() if loc[0] == "objects"]
    cam = scene.camera

    gltf_names = {o.name for o, _ in m.iter_objects(scene.objects)
                  if o.name is not None and o.mesh.lower().endswith((".gltf", ".glb"))}

    def check_object(name: str, loc: Loc, what: str) -> None:
        parts = name.split(".")
        if name not in object_names and any(".".join(parts[:k]) in gltf_names for k in range(1, len(parts))):
            return                     # <glTF object>.<node>: the node is looked up when compiled
        if name not in object_names:
            from .error_map import suggest
            add(loc, f"{what}: unknown object '{name}'{suggest(name, object_names)} "
                f"(named objects: {', '.join(sorted(object_names)) or 'none'})")

    if cam.rig is not None and cam.rig.type == "follow":
        check_object(cam.rig.object, ("camera", "rig", "object"), "follow rig")
    if cam.use is not None and cam.use not in scene.cameras:
        owner = cam.use.rsplit("/", 1)[0] if "/" in cam.use else None
        model = next((o for o, _ in m.iter_objects(scene.objects) if o.name == owner), None)
        if model is None or not model.mesh.lower().endswith((".gltf", ".glb")):
            from .error_map import suggest
            add(("camera", "use"), f"unknown camera '{cam.use}'{suggest(cam.use, scene.cameras)}: use a name "
                "from cameras: or <object>/<camera> of a glTF object "
                f"(cameras: {', '.join(sorted(scene.cameras)) or 'none defined'})")
    if scene.cameras or scene.targets or scene.insets or any(
            (mt.texture or "").startswith(m.TARGET_PREFIX) for mt in scene.materials.values()):
        from .views import problems as view_problems
        view_problems(scene, add, check_object)
    if isinstance(cam.frame, list):
        for i, name in enumerate(cam.frame):
            check_object(name, ("camera", "frame", i), "frame")

    anim = scene.animation
    if anim is not None and anim.tracks:
        from ..motion.tracks import problems as track_problems
        for loc, msg in track_problems(scene):
            add(loc, msg)
    if scene.shots is not None:
        from ..composition.shot_checks import problems as shot_problems
        diags.extend(shot_problems(scene, marks, path, validate_scene))
    if scene.test is not None and scene.test.frames is not None:
        count = anim.frame_count if anim is not None else 1
        if scene.shots:
            from ..composition.shot_clip import total_frames
            count = total_frames(scene)
        for i, k in enumerate(scene.test.frames):
            if k >= count:
                add(("test", "frames", i), f"frame {k} is outside the clip (frames 0 to {count - 1})")
    return diags


def validate_scene(data: Any, marks: Marks, path: Path | str, text: str = "") -> ParsedScene:
    """Validate ``data`` (the loaded YAML, or a :class:`~.models.Scene` already built: then only
    the cross-reference checks run) and return the parsed scene."""
    path = Path(path)
    file = str(path)
    if isinstance(data, m.Scene):
        scene = data
    elif not isinstance(data, dict):
        raise SceneError(Diagnostic(file, 1, 1, "", "a scene file must be a YAML mapping with 'ggl' and 'camera' keys"))
    else:
        try:
            scene = m.Scene.model_validate(data)
        except ValidationError as exc:
            from .error_map import pydantic_diagnostics  # only on errors: keeps start-up light
            diags = pydantic_diagnostics(exc, data, marks, file)
            diags.sort(key=lambda d: (d.line, d.col))
            raise SceneError(diags) from None
    diags = _semantic_diagnostics(scene, marks, path)
    if diags:
        diags.sort(key=lambda d: (d.line, d.col))
        raise SceneError(diags)
    return ParsedScene(scene=scene, path=path, marks=marks, text=text)


#: The file name of a scene given as data (a mapping with the scene file's keys, or a Scene
#: built in code): it stands as ``base_dir / DATA_SCENE``, so relative paths resolve against
#: ``base_dir``. Its diagnostics carry no line; ``ggl_cli.api`` drops this name from them.
DATA_SCENE = "<scene>"


def parse_scene_data(data: Any, base_dir: Path | str) -> ParsedScene:
    """Validate a scene given as data: a mapping with the keys of a scene file (plain Python
    values: dicts, lists, strings, numbers, booleans, None) or an already built
    :class:`~.models.Scene`. The same checks as a file's, with the problems at their paths and
    no lines; relative paths resolve against ``base_dir``."""
    parsed = validate_scene(data, Marks(), Path(base_dir) / DATA_SCENE)
    return replace(parsed, text=_data_text(parsed.scene))


def _data_text(scene: m.Scene) -> str:
    """The stand-in for a data scene's file text (``ParsedScene.text``: what tells two scenes
    with shots apart, ``composition/shots.py``); empty for a scene without shots."""
    if not scene.shots:
        return ""
    import json
    return json.dumps(scene.model_dump(mode="json"), sort_keys=True)


def parse_scene_file(path: Path | str, size: tuple[int, int] | None = None, animate: bool = False) -> ParsedScene:
    """Load and validate a scene file; raises :class:`SceneError` listing every problem.

    A model file (``.glb``, ``.gltf``, ``.obj``, ``.ply``, ``.stl``) is its default scene
    (``io/model_scene.py``: ``size`` and ``animate`` shape it), named after the model file."""
    from ..io.model_scene import is_model_file
    if is_model_file(path):
        from ..io.model_scene import model_scene_text
        from ..io.yamlmarks import load_yaml_text
        text = model_scene_text(path, size, animate)
        data, marks = load_yaml_text(text, str(path))
        return validate_scene(data, marks, path, text)
    data, marks, text = load_yaml_with_marks(path)
    return validate_scene(data, marks, path, text)
