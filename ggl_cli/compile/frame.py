"""Compile one frame of a validated scene into a :class:`RenderList`, in stages:

1. collect   the object tree as columns, once per parsed scene   (``evaluate.collect``)
2. evaluate  the scene at time t: plain values for one instant   (``evaluate.evaluate``)
             (tracks, the camera rig), then auto-framing          (``motion.framing``)
3. produce   features add rows or items: objects, ground, sky,   (``objects``, ``ground``, ``skybox``,
             particles (their state at t, one numpy step)      ``particles``)
4. cull      rows outside the camera frustum                     (``batching.cull``)
5. batch     visible rows into sorted instanced draw items       (``batching.batch``)
6. shadows   a depth pass per shadowed light (its casters culled  (``shadows.produce``)
             against the light's frustum); maps bound to receivers
7. views     offscreen targets and insets: stages 3 to 6 again   (``views.produce``)
             with their cameras, passes before / after the main one
8. build     targets and passes: main colour pass, output pass   (``output.build``)

A new feature is a producer module with a ``produce(builder)`` function listed in
:data:`PRODUCERS`. Time enters only through ``frame`` (and the scene's fps), never a clock.
"""

from __future__ import annotations

from ..assets.library import AssetLibrary
from ..renderlist import DrawItem, RenderList
from ..schema.validate import ParsedScene
from . import batching, gltf_objects, ground, objects, output, particles, shadows, skybox
from .builder import FrameBuilder
from .camera import camera_data
from .evaluate import Instant, evaluate, frame_time
from .materials import Materials

#: Features that add rows or passes, in order (rows keep this order when batched).
PRODUCERS = (objects.produce, gltf_objects.produce, ground.produce, skybox.produce, particles.produce)


def compile_frame(parsed: ParsedScene, library: AssetLibrary, frame: int = 0,
                  aovs: tuple[str, ...] = ()) -> RenderList:
    """Frame ``frame`` of the scene; ``aovs`` (``writers.aov.AOV_NAMES``) adds their passes (``aov.py``)."""
    inst = evaluate(parsed, frame_time(parsed.scene, frame), frame)
    gltf_objects.check_node_names(parsed, library, inst)      # named glTF nodes exist (file:line if not)
    rig = inst.camera.rig
    if rig is not None and rig.type == "follow" and rig.object not in inst.objects.names:
        from dataclasses import replace as _swap

        from ..motion.rigs import camera_at
        from .nodes import frame_reader  # following a glTF node: the model places it
        inst = _swap(inst, camera=camera_at(inst.camera, inst.time, parsed.scene.animation, inst.objects,
                                            frame_reader(parsed, library, inst)))
    if inst.camera.use is not None:    # a named camera, or a glTF file's
        from dataclasses import replace as _replace

        from .gltf_cameras import resolve
        cam = resolve(inst.camera, parsed, library, inst.time)
        if cam.rig is not None:
            from ..motion.rigs import camera_at
            cam = camera_at(cam, inst.time, parsed.scene.animation, inst.objects)
        inst = _replace(inst, camera=cam)
    extra = gltf_objects.file_lights(parsed, library, inst)
    if extra:                          # KHR_lights_punctual: the files' lights join the scene's
        from dataclasses import replace
        inst = replace(inst, lights=tuple(inst.lights) + extra)
        from ..renderlist import MAX_LIGHTS
        if sum(lt.type != "ambient" for lt in inst.lights) > MAX_LIGHTS:
            from ..errors import SceneError
            raise SceneError(f"{parsed.path}: the scene's lights and its glTF files' lights (KHR_lights_punctual) "
                             f"are more than {MAX_LIGHTS}")
    if inst.camera.frame is not None:
        from ..motion.framing import frame_instant
        inst = frame_instant(inst, parsed, library)
    b, items, culled = compile_view(parsed, library, inst)
    if parsed.scene.targets or parsed.scene.insets:
        from . import views
        views.produce(b, items, compile_view)
    rl = output.build(b, items, culled)
    if aovs:
        from . import aov
        rl = aov.add(rl, b, items, aovs)
    return rl


def compile_view(parsed: ParsedScene, library: AssetLibrary, inst: Instant,
                 prefix: str = "") -> tuple[FrameBuilder, list[DrawItem], tuple]:
    """Stages 3 to 6 for one view of the scene at ``inst`` (its camera and output size): the
    main view, or an offscreen target's or inset's (``views.py``; ``prefix`` names its passes)."""
    b = FrameBuilder(parsed=parsed, library=library, instant=inst,
                     camera=camera_data(inst.camera, inst.output.width, inst.output.height),
                     materials=Materials(parsed, library, inst.materials), prefix=prefix)
    if parsed.scene.environment is not None:
        from . import environment
        b.environment = environment.params(b)
    for produce in PRODUCERS:
        produce(b)
    shown, culled = batching.cull(b)
    items = batching.batch(b, shown)
    items = shadows.produce(b, items)
    return b, items, culled
