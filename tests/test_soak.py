"""Soak: a warm process stays bounded. 1,000 frames of mixed small scenes in one Renderer
(switching scenes, textures and OBJ meshes from tmp, a texture edited every cycle) and 200
saves under ``ggl watch``: the GPU objects return to the same count, nothing is dropped
without being released, the idle cache stays within its budget and the process's resident
memory stops growing after warm-up."""

from __future__ import annotations

import gc
import os
import time
from pathlib import Path

import moderngl
import numpy as np
import pytest
from conftest import watch_scene_text
from PIL import Image

from ggl_cli.pipeline import Renderer

pytestmark = [pytest.mark.slow, pytest.mark.gpu]

PAGE = os.sysconf("SC_PAGE_SIZE")
RSS_GROWTH_MB = 30
GL_TYPES = (moderngl.Buffer, moderngl.Texture, moderngl.TextureCube, moderngl.Renderbuffer,
            moderngl.Framebuffer, moderngl.Program, moderngl.VertexArray)


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * PAGE / 2 ** 20


def gl_objects(ctx) -> int:
    """moderngl objects of ``ctx`` that are alive (not released), found by the garbage collector."""
    return sum(1 for o in gc.get_objects() if isinstance(o, GL_TYPES) and getattr(o, "ctx", None) is ctx
               and not isinstance(o.mglo, moderngl.InvalidObject))


def dropped_unreleased(ctx) -> int:
    """With ``gc_mode = "context_gc"`` every moderngl object that Python deletes lands in
    ``ctx.objects``: one that was never released is a leaked GL object."""
    n = sum(1 for m in ctx.objects if not isinstance(m, moderngl.InvalidObject))
    ctx.objects.clear()
    return n


def scene_yaml(width: int, height: int, samples: int, objects: list[str], materials: str = "") -> str:
    return (f"ggl: 1\noutput: {{width: {width}, height: {height}, samples: {samples}}}\n"
            "camera: {position: [0, 1.5, 5]}\n"
            "lights:\n  - {type: point, position: [1, 3, 3]}\n  - {type: directional, direction: [-1, -1, -1]}\n"
            "materials:\n  plain: {diffuse: [0.7, 0.3, 0.2], specular: [0.5, 0.5, 0.5]}\n"
            "  tex: {diffuse: [1, 1, 1], texture: tex.png}\n  tex2: {diffuse: [1, 1, 1], texture: tex2.jpg}\n"
            + materials + "objects:\n" + "".join(f"  - {o}\n" for o in objects))


def write_assets(d: Path) -> None:
    Image.new("RGB", (16, 16), (200, 60, 30)).save(d / "tex.png")
    rng = np.random.default_rng(1)
    Image.fromarray(rng.integers(0, 255, (32, 24, 3), np.uint8)).save(d / "tex2.jpg")
    Image.new("RGBA", (8, 8), (30, 200, 90, 255)).save(d / "quad.png")
    (d / "quad.mtl").write_text("newmtl q\nKd 1 1 1\nmap_Kd quad.png\n")
    (d / "quad.obj").write_text("mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
                                "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl q\nf 1/1 2/2 3/3 4/4\n")
    (d / "colors.obj").write_text("v -1 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1.5 0 0 0 1\nv 0 0.5 1 1 1 0\n"
                                  "f 1 2 3\nf 1 4 2\nf 2 4 3\nf 3 4 1\n")


SCENES = [
    (64, 48, 1, ["{mesh: cube, material: plain}"]),
    (64, 48, 4, ["{mesh: sphere, material: tex, shading: phong}"]),
    (48, 32, 1, ["{mesh: quad.obj, shading: unlit}"]),
    (64, 48, 1, ["{mesh: torus, material: plain, shading: blinn_vertex}",
                 "{mesh: sphere, material: plain, shading: phong_vertex, position: [1.5, 0, 0], scale: 0.5}"]),
    (48, 32, 4, ["{mesh: colors.obj}"]),
    (64, 48, 1, ["{mesh: cone, material: plain}", "{mesh: cylinder, material: tex2, position: [-1.5, 0, 0]}"]),
    (64, 48, 1, ["{mesh: lowpoly_sphere, material: tex2, shading: unlit}"]),
    (32, 32, 1, ["{mesh: plane, material: tex, rotation: [60, 0, 0]}", "{mesh: quad, material: tex2}"]),
]


@pytest.mark.parametrize("budget_mb", [1.0, 512.0], ids=["evicting", "default-budget"])
def test_thousand_frames_stay_bounded(tmp_path, budget_mb):
    """``evicting``: 1 MB, so objects are evicted and reused every cycle; the default budget
    (512 MB) keeps everything: after warm-up only the edited texture is uploaded."""
    write_assets(tmp_path)
    paths = []
    for i, (w, h, s, objs) in enumerate(SCENES):
        p = tmp_path / f"s{i}.yaml"
        p.write_text(scene_yaml(w, h, s, objs))
        paths.append(p)
    frames, warm, n = 1000, 200, len(paths)
    with Renderer(use_cache=False, gpu_cache_mb=budget_mb, asset_cache_mb=budget_mb) as r:
        r.render(paths[0])
        ex = r.executor
        ctx = ex.ctx
        baseline = gl_objects(ctx) - ex.live_objects()    # the context's own (default framebuffer)
        ctx.gc_mode = "context_gc"
        live_at_cycle_end: list[tuple[int, int]] = []
        rss: dict[int, float] = {}
        evictions = reuses = 0
        late_uploads = {"programs": 0, "meshes": 0, "textures": 0}
        first_pixels: dict[int, bytes] = {}
        t0 = time.perf_counter()
        for frame in range(frames):
            i = frame % n
            if i == 0:                   # an edited texture every cycle: reloaded, the old one freed
                Image.new("RGB", (16, 16), (frame % 256, 60, 30)).save(tmp_path / "tex.png")
                st = os.stat(tmp_path / "tex.png")
                os.utime(tmp_path / "tex.png", ns=(st.st_atime_ns, st.st_mtime_ns + frame * 1_000_000))
            res = r.render(paths[i])
            assert res.pixels.shape[:2] == (SCENES[i][1], SCENES[i][0])
            if not any("material: tex," in o or "material: tex}" in o for o in SCENES[i][3]):
                # reused (or evicted and re-uploaded) objects draw the same image every time
                assert first_pixels.setdefault(i, res.pixels.tobytes()) == res.pixels.tobytes(), (frame, i)
            stats = res.stats
            assert ex.lru.bytes <= ex.budget and sum(stats.idle_bytes.values()) <= ex.budget
            assert r.library.idle_bytes(set(res.renderlist.meshes), set(res.renderlist.textures)) \
                <= r.library.budget
            evictions += sum(stats.evictions.values())
            reuses += sum(stats.reuses.values())
            if frame >= 2 * n:
                for k in late_uploads:
                    late_uploads[k] += stats.uploads[k]
            if i == n - 1:
                live_at_cycle_end.append((ex.live_objects(), len(ex.lru)))
            if frame + 1 in (warm, frames):
                gc.collect()
                rss[frame + 1] = rss_mb()
            if frame + 1 in (warm, 600, frames):
                assert gl_objects(ctx) == baseline + ex.live_objects()
            assert dropped_unreleased(ctx) == 0
        seconds = time.perf_counter() - t0
        textures = r.executor.resources.textures.cache
        assert sum(1 for ref in textures if ref.key.startswith(str(tmp_path / "tex.png"))) <= 1
        assert r.library.stats.image_loads >= frames // n        # the edited texture, every cycle
        ctx.gc_mode = None
    assert ex.live_objects() == 0 and len(ex.lru) == 0
    # after the first cycles the same objects are alive at the same point of every cycle
    steady = live_at_cycle_end[3:]
    assert len(set(steady)) == 1, live_at_cycle_end
    if budget_mb < 2:
        assert evictions > 0 and reuses > 0
    else:
        assert evictions == 0
        cycles = (frames - 2 * n + n - 1) // n
        assert late_uploads == {"programs": 0, "meshes": 0, "textures": cycles}, late_uploads
    growth = rss[frames] - rss[warm]
    print(f"\n1000 frames ({budget_mb} MB budget) in {seconds:.1f} s; live objects, idle {steady[0]}; "
          f"rss {rss[warm]:.1f} -> {rss[frames]:.1f} MB; evictions {evictions}; uploads after warm-up {late_uploads}")
    assert growth < RSS_GROWTH_MB, f"resident memory grew {growth:.1f} MB between frame {warm} and {frames}"


class _Recording:
    """The watch worker's renderer, recording the executor's state right after each render
    (on the render thread, so nothing changes while it is read)."""

    def __init__(self):
        self.inner = Renderer(use_cache=False)
        self.records: list[dict] = []

    def render(self, scene: Path):
        result = self.inner.render(scene)
        ex = self.inner.executor
        if ex.ctx.gc_mode is None:
            ex.ctx.gc_mode = "context_gc"
        n = len(self.records)
        self.records.append({"uploads": dict(result.stats.uploads), "live": ex.live_objects(),
                             "idle_bytes": ex.lru.bytes, "budget": ex.budget,
                             "dropped": dropped_unreleased(ex.ctx),
                             "gl": gl_objects(ex.ctx) - ex.live_objects() if n % 50 == 49 else None,
                             "rss": rss_mb()})
        return result

    def release(self) -> None:
        self.inner.executor.ctx.gc_mode = None
        self.inner.release()


def test_two_hundred_watch_saves_stay_bounded(tmp_path):
    from ggl_cli.watch.session import WatchSession
    write_assets(tmp_path)
    scene = tmp_path / "scene.yaml"
    scene.write_text(watch_scene_text(width=64, height=48), encoding="utf-8")
    made: list[_Recording] = []

    def factory():
        made.append(_Recording())
        return made[0]
    meshes = ["cube", "sphere", "tri.obj", "torus"]
    saves = 200
    t0 = time.perf_counter()
    with WatchSession(scene, port=0, debounce_ms=10, renderer_factory=factory) as s:
        assert s.wait_idle(30)
        for k in range(saves):
            slot = s.state.slot(0)
            assert slot is not None
            before = slot.version
            mesh = meshes[k % len(meshes)]
            if mesh == "tri.obj":        # an edited OBJ each time it is used again
                (tmp_path / "tri.obj").write_text(f"v -1 0 0\nv 1 0 0\nv 0 {1 + k / 100} 0\nf 1 2 3\n")
            color = (round(0.1 + 0.8 * (k % 7) / 6, 3), 0.3, round(0.9 - 0.8 * (k % 5) / 4, 3))
            scene.write_text(watch_scene_text(color=color, mesh=mesh, width=64, height=48), encoding="utf-8")
            deadline = time.monotonic() + 20
            seq = s.state.seq
            while slot.version <= before:
                assert time.monotonic() < deadline, f"save {k}: no new frame; errors {slot.errors}"
                seq = s.state.wait(seq, 0.5)
            assert slot.errors is None
        assert s.wait_idle(30)
    seconds = time.perf_counter() - t0
    records = made[0].records
    assert len(records) >= saves + 1
    assert all(r["dropped"] == 0 for r in records)
    assert all(r["idle_bytes"] <= r["budget"] for r in records)
    own = [r["gl"] for r in records if r["gl"] is not None]     # the context's own objects
    assert len(own) >= 4 and len(set(own)) == 1, own
    steady = {r["live"] for r in records[len(meshes) * 2:]}
    assert len(steady) == 1, steady                # every variant resident once: the count stays
    late = records[len(meshes) * 2:]
    assert sum(r["uploads"]["programs"] for r in late) == 0       # no program compiled again
    assert sum(r["uploads"]["meshes"] for r in late) <= saves // len(meshes)   # only the edited OBJ
    warm = records[50]["rss"]
    growth = records[-1]["rss"] - warm
    print(f"\n{saves} watch saves in {seconds:.1f} s; live objects {steady}; rss {warm:.1f} -> "
          f"{records[-1]['rss']:.1f} MB")
    assert growth < RSS_GROWTH_MB, f"resident memory grew {growth:.1f} MB over {saves - 50} saves"
