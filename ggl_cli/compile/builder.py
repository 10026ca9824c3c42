"""What producers add to while a frame compiles: candidate rows to cull and batch, and passes.

A producer (``objects.py``, ``ground.py``, ``skybox.py``, ``particles.py``; later insets)
receives the :class:`FrameBuilder` and either adds rows (instances in world space:
name, model matrix, bounding sphere, and the :class:`DrawKind` values that draw them: one
per material group) before culling, or adds finished draw items, passes and targets after
batching (``transparent`` items are drawn with the transparent rows, all sorted far to near).
``batching.py`` culls and batches the rows; ``output.py`` builds the main and
output passes around them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..assets.library import AssetLibrary
from ..renderlist import (
    CameraData,
    CulledObject,
    DrawItem,
    MaterialParams,
    MeshRef,
    Pass,
    ProgramKey,
    RenderState,
    ShadowMap,
    Target,
    UniformValue,
    VertexLayout,
)
from ..schema.validate import ParsedScene
from .evaluate import Instant
from .materials import EnvironmentParams, Materials


@dataclass(frozen=True)
class DrawKind:
    """How one material group of a row is drawn; rows with equal kinds batch into one instanced item."""

    mesh: MeshRef
    program: ProgramKey
    material: MaterialParams
    state: RenderState
    layout: VertexLayout
    #: what the vertex stage needs beyond the material, also in shadow passes: defines
    #: (SKINNED, JOINT_COUNT, POINTS) and uniforms (the joint matrices, the point size)
    vertex_defines: tuple[tuple[str, str], ...] = ()
    uniforms: tuple[tuple[str, UniformValue], ...] = ()


@dataclass(eq=False)
class FrameBuilder:
    parsed: ParsedScene
    library: AssetLibrary
    instant: Instant
    camera: CameraData
    materials: Materials
    names: list[str] = field(default_factory=list)
    worlds: list[np.ndarray] = field(default_factory=list)        # (k, 4, 4) float64 per add_rows
    spheres: list[np.ndarray] = field(default_factory=list)       # (k, 4) float64
    kind_ids: list[np.ndarray] = field(default_factory=list)      # (k,) int64
    kinds: list[tuple[DrawKind, ...]] = field(default_factory=list)
    items: list[DrawItem] = field(default_factory=list)           # extra items for the main pass, drawn last
    passes_before: list[Pass] = field(default_factory=list)       # passes run before the main pass
    targets: list[Target] = field(default_factory=list)
    meshes: set[str] = field(default_factory=set)                 # mesh keys used outside the rows
    casts: list[np.ndarray] = field(default_factory=list)         # (k,) bool per add_rows: casts shadows
    boxes: list[np.ndarray] = field(default_factory=list)         # (k, 2, 3) world AABBs (min, max)
    shadows: list[ShadowMap] = field(default_factory=list)        # the shadow maps the main pass samples
    main_reads: list[str] = field(default_factory=list)           # targets the main pass samples
    transparent: list[DrawItem] = field(default_factory=list)     # blended items sorted with the
                                                                  # transparent rows (particles)
    culled: list[CulledObject] = field(default_factory=list)      # what producers culled themselves
    passes_after: list[Pass] = field(default_factory=list)        # passes run after the output pass (insets)
    prefix: str = ""                                              # names of this view's own targets and
                                                                  # passes start with it (offscreen views)
    environment: EnvironmentParams | None = None                  # the scene's environment light (environment.py)

    def add_kind(self, kinds: tuple[DrawKind, ...]) -> int:
        """Register the draw kinds of one kind of row; returns its id for :meth:`add_rows`."""
        self.kinds.append(kinds)
        return len(self.kinds) - 1

    def add_rows(self, names, world: np.ndarray, spheres: np.ndarray, kind_ids: np.ndarray,
                 casts: np.ndarray | None = None, boxes: np.ndarray | None = None) -> None:
        """Instances to cull and batch: names, (k, 4, 4) model matrices, (k, 4) world bounding
        spheres (x, y, z, radius) and kind ids from :meth:`add_kind`; for shadows, whether
        each casts (default all) and tighter world boxes (default: the spheres' boxes)."""
        self.names.extend(names)
        self.worlds.append(world)
        self.spheres.append(spheres)
        self.kind_ids.append(np.asarray(kind_ids, np.int64))
        k = len(spheres)
        self.casts.append(np.ones(k, bool) if casts is None else np.asarray(casts, bool))
        if boxes is None:
            sp = np.asarray(spheres, np.float64).reshape(-1, 4)
            boxes = np.stack([sp[:, :3] - sp[:, 3:], sp[:, :3] + sp[:, 3:]], axis=1)
        self.boxes.append(np.asarray(boxes, np.float64).reshape(k, 2, 3))

    def shadow_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """All rows' cast flags (n,) and world boxes (n, 2, 3)."""
        if not self.casts:
            return np.zeros(0, bool), np.zeros((0, 2, 3))
        return np.concatenate(self.casts), np.concatenate(self.boxes, axis=0)

    def rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All rows added so far: model matrices, spheres, kind ids."""
        if not self.worlds:
            return np.zeros((0, 4, 4)), np.zeros((0, 4)), np.zeros(0, np.int64)
        if len(self.worlds) == 1:
            return self.worlds[0], self.spheres[0], self.kind_ids[0]
        return (np.concatenate(self.worlds, axis=0), np.concatenate(self.spheres, axis=0),
                np.concatenate(self.kind_ids))
