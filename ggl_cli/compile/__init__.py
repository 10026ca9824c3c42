"""Scene + assets -> RenderList, in stages (``frame.py``): collect, evaluate at time t, produce
(objects, ground), cull, batch, build passes."""

from .evaluate import evaluate  # noqa: F401
from .frame import compile_frame  # noqa: F401
