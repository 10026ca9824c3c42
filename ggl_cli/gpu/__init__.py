"""The only package that imports moderngl: context, program/mesh/texture caches, render state,
render targets and the executor that runs a RenderList and reads back a frame."""
