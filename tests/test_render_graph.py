"""The render graph: RenderLists built by hand with several passes and targets, checked
against numpy references; the graph checks; the target pool; the per-pass uniform block;
strict uniform checks."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from ggl_cli.compile.output import encode_program
from ggl_cli.errors import RenderFailure
from ggl_cli.renderlist import (
    MESH_LAYOUT,
    CameraData,
    DrawItem,
    MeshRef,
    Pass,
    PassData,
    ProgramKey,
    RenderList,
    RenderState,
    Target,
    TargetDesc,
    TargetRef,
    TextureBinding,
    TextureRef,
    fullscreen_item,
    graph_problems,
)

ROOT = Path(__file__).resolve().parents[1]
W, H = 48, 32


def srgb8(linear: np.ndarray) -> np.ndarray:
    c = np.clip(linear, 0.0, 1.0)
    s = np.where(c <= 0.0031308, c * 12.92, 1.055 * np.power(c, 1 / 2.4) - 0.055)
    return np.round(s * 255.0)


def composite(source: str, tint=(1.0, 1.0, 1.0), origin=None) -> DrawItem:
    """Draw ``source`` across the pass's viewport; ``origin`` given: texel for pixel from there."""
    exact = origin is not None
    return fullscreen_item("composite", ProgramKey("composite", (("EXACT", "1"),) if exact else ()),
                           textures=(TextureBinding(0, "u_source", TargetRef(source)),),
                           uniforms=(("u_tint", tuple(tint)),) + ((("u_origin", tuple(origin)),) if exact else ()))


def encode(source: str, samples: int = 1) -> Pass:
    return Pass("output", "output", items=(fullscreen_item(
        "output", encode_program(samples, "srgb"), textures=(TextureBinding(0, "u_source", TargetRef(source)),)),),
        reads=(source,))


def render_list(passes, targets, width=W, height=H) -> RenderList:
    return RenderList(width=width, height=height, samples=1, color_space="srgb", passes=tuple(passes),
                      targets=tuple(targets), output="output")


OFF = Target("off", TargetDesc(W // 2, H // 2, color="rgba32f", depth=None))
MAIN = Target("main", TargetDesc(W, H, color="rgba32f", depth="depth24"))
OUT = Target("output", TargetDesc(W, H, color="rgba8", depth=None))


def test_a_pass_samples_another_pass_offscreen_target(renderer):
    """Pass 1 fills an offscreen target; pass 2 draws it, tinted, into a rectangle of the main
    target; the output pass encodes. The pixels equal the numpy reference."""
    c1 = (0.2, 0.5, 0.05)
    bg = (0.01, 0.02, 0.4)
    tint = (2.0, 0.5, 1.0)
    rect = (8, 4, W // 2, H // 2)                     # x, y from the bottom-left (GL), same size as OFF
    passes = [Pass("offscreen", "off", items=(), clear_color=c1, clear_depth=1.0),
              Pass("background", "main", items=(), clear_color=bg, clear_depth=1.0),
              Pass("inset", "main", items=(composite("off", tint),), reads=("off",), viewport=rect),
              encode("main")]
    frame = renderer.executor.execute(render_list(passes, [OFF, MAIN, OUT]))
    expected = np.empty((H, W, 3))
    expected[:] = srgb8(np.array(bg))
    x, y, w, h = rect
    top = H - (y + h)                                # image rows run top-down
    expected[top:top + h, x:x + w] = srgb8(np.array(c1) * np.array(tint))
    assert np.array_equal(frame.pixels.astype(np.float64), expected)


def test_an_offscreen_scene_render_is_sampled_pixel_for_pixel(renderer, tmp_path):
    """The scene's own main pass, redirected into an offscreen target of the same size, then
    composited 1:1 into the main target, gives exactly the direct render."""
    from ggl_cli.compile import compile_frame
    from ggl_cli.pipeline import load_scene
    parsed = load_scene(ROOT / "scenes" / "fig_shading_modes.yaml")
    rl = compile_frame(parsed, renderer.library)
    direct = renderer.executor.execute(rl).pixels
    scene_pass = rl.pass_named("main")
    d = rl.target("main")
    off = Target("scene", TargetDesc(d.width, d.height, color="rgba32f", depth="depth24", samples=1))
    main = Target("main", TargetDesc(d.width, d.height, color="rgba32f", depth=None))
    out = Target("output", TargetDesc(d.width, d.height, color="rgba8", depth=None))
    import dataclasses
    one_sample = dataclasses.replace(rl, samples=1)
    direct1 = renderer.executor.execute(dataclasses.replace(
        one_sample, targets=(dataclasses.replace(rl.targets[0], desc=off.desc), *rl.targets[1:]),
        passes=(scene_pass, encode("main")))).pixels
    graph = dataclasses.replace(one_sample, targets=(off, main, out), passes=(
        dataclasses.replace(scene_pass, target="scene"),
        Pass("copy", "main", items=(composite("scene", origin=(0, 0)),), reads=("scene",)),
        encode("main")))
    via_offscreen = renderer.executor.execute(graph).pixels
    assert np.array_equal(via_offscreen, direct1)
    assert direct.shape == direct1.shape and not np.array_equal(direct, np.zeros_like(direct))


def test_the_pool_allocates_each_target_once_and_reuses_it(renderer):
    ex = renderer.executor
    twin = Target("off2", OFF.desc)                   # same description: a second object
    passes = [Pass("a", "off", items=(), clear_color=(1, 0, 0)), Pass("b", "off2", items=(), clear_color=(0, 1, 0)),
              Pass("c", "main", items=(), clear_color=(0, 0, 0)),
              Pass("d", "main", items=(composite("off"),), reads=("off",), viewport=(0, 0, W // 2, H // 2)),
              Pass("e", "main", items=(composite("off2"),), reads=("off2",), viewport=(W // 2, 0, W // 2, H // 2)),
              encode("main")]
    rl = render_list(passes, [OFF, twin, MAIN, OUT])
    ex.execute(render_list([Pass("x", "output", items=(), clear_color=(0, 0, 0))], [OUT]))   # a known start
    ex.trim()                                         # no idle targets left from earlier tests
    first = ex.execute(rl)
    assert first.stats.targets["created"] == 3 and first.stats.targets["reused"] == 1   # the output is kept
    px = first.pixels
    assert (px[-1, 0] == (255, 0, 0)).all() and (px[-1, -1] == (0, 255, 0)).all()       # two distinct objects
    for _ in range(3):
        again = ex.execute(rl)
        assert again.stats.targets["created"] == 0 and again.stats.targets["reused"] == 4
        assert again.stats.targets["resident"] == 4 and again.stats.passes == 6
        assert np.array_equal(again.pixels, px)
    smaller = ex.execute(render_list([Pass("x", "output", items=(), clear_color=(0, 0, 0))], [OUT]))
    assert smaller.stats.targets == {"created": 0, "reused": 1, "released": 0, "resident": 4}
    assert smaller.stats.idle["targets"] == 3             # unused targets stay idle-resident
    assert ex.targets.trim() == 3 and len(ex.targets) == 1   # until trimmed (or over the budget)


def test_scene_renders_reuse_their_targets_across_frames(renderer):
    scene = ROOT / "scenes" / "showcase.yaml"
    renderer.render(scene)
    again = renderer.render(scene)
    stats, targets = again.stats, again.renderlist.targets
    assert [t.name for t in targets] == ["shadow0", "shadow1", "main", "output"]   # its two shadow maps
    assert stats.targets["created"] == 0 and stats.targets["reused"] == len(targets)


def test_cube_target_faces_are_drawn_in_order():
    """Six face passes into a cube target land in the GL faces +X -X +Y -Y +Z -Z."""
    from ggl_cli.assets.library import AssetLibrary
    from ggl_cli.gpu.executor import Executor
    colors = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (0, 1, 1), (1, 0, 1)]
    cube = Target("env", TargetDesc(8, 8, color="rgba8", depth=None, kind="cube"))
    passes = [Pass(f"face{i}", "env", items=(), clear_color=c, face=i) for i, c in enumerate(colors)]
    passes.append(Pass("x", "output", items=(), clear_color=(0, 0, 0)))
    with Executor(AssetLibrary()) as ex:
        ex.execute(render_list(passes, [cube, OUT]))
        [target] = ex.targets.free[cube.desc]
        for i, c in enumerate(colors):
            face = np.frombuffer(target.color.read(i), np.uint8).reshape(8, 8, 4)
            assert (face[..., :3] == np.array(c) * 255).all(), i


def test_graph_problems_are_found_without_a_gpu():
    ok = render_list([Pass("a", "off", items=()), Pass("b", "output", items=(composite("off"),), reads=("off",))],
                     [OFF, OUT])
    assert graph_problems(ok) == []
    bad = render_list([Pass("b", "output", items=(composite("off"),), reads=("off",)),
                       Pass("c", "off", items=(composite("off"),), reads=("off",)),
                       Pass("d", "nowhere", items=()), Pass("e", "output", items=(composite("off"),)),
                       Pass("f", "output", items=(), face=2)], [OFF, OUT, Target("off", OFF.desc)])
    problems = graph_problems(bad)
    assert problems == [
        "target 'off' declared twice",
        "pass 'b' reads target 'off' before any pass writes it",
        "pass 'c' reads the target it writes ('off')",
        "pass 'd' writes undeclared target 'nowhere'",
        "pass 'e' samples target 'off' without listing it in reads",
        "pass 'f' names a face of 2D target 'output'",
    ]
    cube = Target("env", TargetDesc(8, 8, kind="cube", depth=None))
    assert graph_problems(render_list([Pass("a", "env", items=())], [cube, OUT])) == [
        "pass 'a' writes cube target 'env' without a face 0..5", "no pass writes the output target 'output'"]


def test_the_executor_refuses_a_bad_graph(renderer):
    rl = render_list([Pass("b", "output", items=(composite("off"),), reads=("off",))], [OFF, OUT])
    with pytest.raises(RenderFailure, match="before any pass writes it"):
        renderer.executor.execute(rl)


def _cube_item(uniforms, textures=()) -> DrawItem:
    from ggl_cli.compile.materials import surface_program
    m = np.eye(4, dtype=np.float32)[None]
    program = surface_program("blinn", bool(textures), False)
    return DrawItem(names=("box",), mesh=MeshRef("builtin:cube"), program=program,
                    state=RenderState(), transforms=m, bounds=np.zeros((1, 4), np.float32), layout=MESH_LAYOUT,
                    uniforms=uniforms, textures=textures)


def _scene_pass(item: DrawItem) -> RenderList:
    from ggl_cli.compile.camera import camera_data
    from ggl_cli.schema import models as m
    cam: CameraData = camera_data(m.Camera(position=(0, 1, 3)), W, H)
    from ggl_cli.renderlist import LightSet
    data = PassData(cam, LightSet((1.0, 1.0, 1.0)))
    return render_list([Pass("main", "main", items=(item,), data=data, clear_color=(0, 0, 0), clear_depth=1),
                        encode("main")], [MAIN, OUT])


def test_a_misspelt_uniform_fails_in_strict_mode(renderer):
    from ggl_cli.gpu.executor import Executor
    ambient = ("u_mat_ambient", (0.5, 0.5, 0.5))     # lit by the pass's ambient light alone
    good = _cube_item((ambient, ("u_mat_diffuse", (0.5, 0.5, 0.5))))
    typo = _cube_item((ambient, ("u_mat_difuse", (0.5, 0.5, 0.5))))
    ex: Executor = renderer.executor
    assert ex.strict                                  # the suite runs with GGL_STRICT_GPU=1 (conftest)
    assert ex.execute(_scene_pass(good)).pixels.max() > 0
    with pytest.raises(RenderFailure, match=r"draw item 'box' sets u_mat_difuse, which the program does not declare"):
        ex.execute(_scene_pass(typo))
    slot = _cube_item((), textures=(TextureBinding(0, "u_textur", TextureRef(str(ROOT / "missing.png"))),))
    with pytest.raises(RenderFailure, match="u_textur"):
        ex.execute(_scene_pass(slot))
    ex.strict = False                                 # outside strict mode a misspelt uniform is skipped
    try:
        assert np.array_equal(ex.execute(_scene_pass(typo)).pixels,
                              ex.execute(_scene_pass(_cube_item((ambient,)))).pixels)
    finally:
        ex.strict = True


def test_pass_block_layout_matches_the_shader_declaration():
    from ggl_cli.gpu import passdata
    text = (ROOT / "shaders" / "include" / "pass.glsl").read_text()
    body = re.search(r"uniform\s+PassData\s*\{(.*?)\};", text, re.S).group(1)
    members = [(name, typ, 1 if arr else 0)
               for typ, name, arr in re.findall(r"^\s*(\w+)\s+(\w+)\s*(\[[^\]]+\])?\s*;", body, re.M)]
    assert members == [(n, t, 1 if c else 0) for n, t, c in passdata.MEMBERS]


def test_pass_block_packs_the_values_at_std140_offsets():
    from ggl_cli.gpu import passdata
    from ggl_cli.renderlist import Light, LightSet
    view = np.arange(16, dtype=np.float32).reshape(4, 4)
    proj = np.eye(4, dtype=np.float32) * 2
    lights = LightSet((0.1, 0.2, 0.3), (Light("point", (1, 2, 3), position=(4, 5, 6)),
                                        Light("spot", (0.5, 0.5, 0.5), cos_inner=0.9, cos_outer=0.8, exponent=2)))
    raw = passdata.pack(PassData(CameraData(view, proj, (7, 8, 9)), lights, time=1.5))
    assert len(raw) == passdata.SIZE
    f = np.frombuffer(raw, np.float32)
    i = np.frombuffer(raw, np.int32)
    assert np.array_equal(f[16:32].reshape(4, 4), view.T)           # u_view, column-major
    assert list(f[48:52]) == [7, 8, 9, 1.5]                         # u_eye, u_time
    assert np.allclose(f[52:55], (0.1, 0.2, 0.3)) and i[55] == 2    # u_ambient, u_light_count
    assert list(i[56:64:4]) == [2, 3]                               # types at a 16-byte stride
    pos = 736 // 4
    assert list(f[pos:pos + 3]) == [4, 5, 6]
    cone = 3296 // 4 + 4
    assert np.allclose(f[cone:cone + 3], (0.8, 0.9, 2))
