"""Scene + assets -> RenderList: transforms, camera, lights, materials, culling, batching."""

from .frame import compile_frame  # noqa: F401
