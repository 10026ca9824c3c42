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
7. build     targets and passes: main colour pass, output pass   (``output.build``)

A new feature is a producer module with a ``produce(builder)`` function listed in
:data:`PRODUCERS`. Time enters only through ``frame`` (and the scene's fps), never a clock.
"""

from __future__ import annotations

from ..assets.library import AssetLibrary
from ..renderlist import RenderList
from ..schema.validate import ParsedScene
from . import batching, ground, objects, output, particles, shadows, skybox
from .builder import FrameBuilder
from .camera import camera_data
from .evaluate import evaluate, frame_time
from .materials import Materials

#: Features that add rows or passes, in order (rows keep this order when batched).
PRODUCERS = (objects.produce, ground.produce, skybox.produce, particles.produce)


def compile_frame(parsed: ParsedScene, library: AssetLibrary, frame: int = 0) -> RenderList:
    inst = evaluate(parsed, frame_time(parsed.scene, frame), frame)
    if inst.camera.frame is not None:
        from ..motion.framing import frame_instant
        inst = frame_instant(inst, parsed, library)
    b = FrameBuilder(parsed=parsed, library=library, instant=inst,
                     camera=camera_data(inst.camera, inst.output.width, inst.output.height),
                     materials=Materials(parsed, library, inst.materials))
    for produce in PRODUCERS:
        produce(b)
    shown, culled = batching.cull(b)
    items = batching.batch(b, shown)
    items = shadows.produce(b, items)
    return output.build(b, items, culled)
