"""A plain moderngl baseline: the same shader files and target formats as ggl's executor
with every object created once and only the draw, resolve, encode and read in the loop."""

from __future__ import annotations

import numpy as np


class PlainTargets:
    """ggl's main target (linear RGBA32F with MSAA and depth), output target (RGBA8) and
    encode pass, made once: :meth:`encode_and_read` resolves, encodes and reads back."""

    def __init__(self, ctx, width: int, height: int, samples: int):
        from ggl_cli.gpu import shader_source
        self.ctx = ctx
        enc_defines = (("SAMPLES", str(samples)), ("SRGB", "1"))
        self.enc = ctx.program(vertex_shader=shader_source.source("encode.vert", enc_defines),
                               fragment_shader=shader_source.source("encode.frag", enc_defines))
        self.enc_vao = ctx.vertex_array(self.enc, [])
        size = (width, height)
        self.color = ctx.texture(size, 4, samples=samples, dtype="f4")
        self.depth = ctx.depth_renderbuffer(size, samples=samples)
        self.fbo = ctx.framebuffer([self.color], self.depth)
        self.out = ctx.renderbuffer(size, 4)
        self.out_fbo = ctx.framebuffer([self.out])
        self.size = size

    def encode_and_read(self) -> np.ndarray:
        import moderngl
        ctx = self.ctx
        self.out_fbo.use()
        ctx.enable_only(moderngl.NOTHING)
        self.color.use(0)
        self.enc["u_source"].value = 0
        self.enc_vao.render(moderngl.TRIANGLES, vertices=3)
        data = self.out_fbo.read(components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(self.size[1], self.size[0], 3)[::-1]

    def release_targets(self) -> None:
        for obj in (self.enc_vao, self.fbo, self.out_fbo, self.color, self.depth, self.out, self.enc):
            obj.release()


class PlainLoop(PlainTargets):
    def __init__(self, ctx, mesh, models: np.ndarray, pass_block: bytes,
                 material: dict, defines, width: int, height: int, samples: int):
        from ggl_cli.gpu import shader_source
        super().__init__(ctx, width, height, samples)
        self.prog = ctx.program(vertex_shader=shader_source.source("lit.vert", defines),
                                fragment_shader=shader_source.source("lit.frag", defines))
        data = np.concatenate([mesh.positions, mesh.normals, mesh.uvs], axis=1).astype(np.float32)
        self.vbo = ctx.buffer(data.tobytes())
        self.ibo = ctx.buffer(mesh.indices.astype(np.uint32).tobytes())
        m = models.astype(np.float64)
        nm = np.linalg.inv(m[:, :3, :3]).swapaxes(1, 2)
        inst = np.concatenate([m.transpose(0, 2, 1).reshape(-1, 16), nm.transpose(0, 2, 1).reshape(-1, 9)], 1)
        self.inst = ctx.buffer(inst.astype(np.float32).tobytes())
        self.instances = len(models)
        from ggl_cli.gpu.executor import _format
        vfmt, vnames = _format(self.prog, [("in_position", 3), ("in_normal", 3), ("in_uv", 2)])
        self.vao = ctx.vertex_array(self.prog, [(self.vbo, vfmt, *vnames),
                                                (self.inst, "16f 9f /i", "in_model", "in_normal_matrix")],
                                    index_buffer=self.ibo, index_element_size=4)
        self.block = ctx.buffer(pass_block)       # the shaders' PassData block: camera and lights
        self.prog["PassData"].binding = 0
        uniforms = {"u_uv_scale": (1.0, 1.0), "u_uv_offset": (0.0, 0.0), **material}
        for k, v in uniforms.items():
            if k in self.prog:
                if isinstance(v, bytes):
                    self.prog[k].write(v)
                else:
                    self.prog[k].value = v
        self.triangles = len(mesh.indices)

    def frame(self) -> np.ndarray:
        import moderngl
        ctx = self.ctx
        self.fbo.use()
        ctx.viewport = (0, 0, *self.size)
        ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
        self.block.bind_to_uniform_block(0)
        self.vao.render(vertices=self.triangles * 3, instances=self.instances)
        return self.encode_and_read()
