"""GPU resources: one copy per mesh/program however many objects use it, counted references;
what no frame uses stays idle-resident up to the cache budget (least recently used evicted
first, budget 0 frees at once, trim() frees it now); nothing alive after release()."""

from __future__ import annotations

import yaml

from ggl_cli.pipeline import Renderer


def write(tmp_path, name, objects, materials=None):
    data = {"ggl": 1, "output": {"width": 32, "height": 24, "samples": 1},
            "camera": {"position": [0, 1, 6]}, "lights": [{"type": "point", "position": [0, 3, 3]}],
            "materials": materials or {}, "objects": objects}
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def test_one_gpu_copy_per_mesh_and_idle_on_switch(tmp_path):
    mats = {f"m{i}": {"diffuse": [0.1 * i, 0.5, 0.5]} for i in range(5)}
    many = write(tmp_path, "a.yaml", [{"mesh": "sphere", "material": f"m{i}", "position": [i - 2, 0, 0],
                                       "scale": 0.5} for i in range(5)], mats)
    other = write(tmp_path, "b.yaml", [{"mesh": "cube"}])
    with Renderer(gpu_cache_mb=64) as r:
        res = r.render(many)
        s = res.stats
        assert s.draws == 5                       # five materials: five draws
        assert s.uploads["meshes"] == 1 and s.reuses["meshes"] == 4
        meshes = r.executor.resources.meshes.cache
        assert meshes.refcount("builtin:sphere") == 5
        sphere = meshes.peek("builtin:sphere")
        res2 = r.render(many)                     # warm: nothing uploaded again
        assert res2.stats.uploads == {"programs": 0, "meshes": 0, "textures": 0}
        res3 = r.render(other)                    # switch: the cube uploaded, the sphere stays idle
        assert res3.stats.uploads["meshes"] == 1 and res3.stats.releases["meshes"] == 0
        assert sorted(meshes.keys()) == ["builtin:cube", "builtin:sphere"]
        assert meshes.is_idle("builtin:sphere") and not meshes.is_idle("builtin:cube")
        assert res3.stats.idle["meshes"] == 1 and res3.stats.resident["meshes"] == 2
        assert res3.stats.idle_bytes["meshes"] == meshes.nbytes("builtin:sphere") > 0
        res4 = r.render(many)                     # back: the idle sphere is reused, not uploaded
        assert res4.stats.uploads == {"programs": 0, "meshes": 0, "textures": 0}
        assert meshes.peek("builtin:sphere") is sphere and meshes.refcount("builtin:sphere") == 5
        assert meshes.is_idle("builtin:cube")
        executor = r.executor
    assert executor.resources.live_count() == 0
    assert len(executor.targets) == 0              # render targets released too
    assert len(executor.lru) == 0 and executor.lru.bytes == 0
    executor.release()                            # idempotent


def test_budget_zero_frees_at_once(tmp_path, monkeypatch):
    """GGL_GPU_CACHE_MB=0: what the current frame does not use is freed at once (and its
    render targets with it)."""
    a = write(tmp_path, "a.yaml", [{"mesh": "sphere"}])
    b = write(tmp_path, "b.yaml", [{"mesh": "cube"}])
    big = b.read_text().replace("width: 32", "width: 40")
    (tmp_path / "c.yaml").write_text(big)
    monkeypatch.setenv("GGL_GPU_CACHE_MB", "0")
    with Renderer() as r:
        r.render(a)
        assert r.executor.budget == 0
        res = r.render(b)
        assert res.stats.releases["meshes"] == 1 and res.stats.evictions["meshes"] == 1
        assert r.executor.resources.meshes.cache.keys() == ["builtin:cube"]
        res = r.render(tmp_path / "c.yaml")       # other size: the old targets go at once
        assert res.stats.targets["released"] == res.stats.targets["created"] == 2
        assert res.stats.idle == {"programs": 0, "meshes": 0, "textures": 0, "targets": 0}
        assert r.render(a).stats.uploads["meshes"] == 1   # freed, so uploaded again


def test_bad_budget_is_an_option_error(monkeypatch):
    import pytest

    from ggl_cli.errors import OptionError
    monkeypatch.setenv("GGL_GPU_CACHE_MB", "lots")
    with pytest.raises(OptionError, match="GGL_GPU_CACHE_MB"):
        Renderer()
    monkeypatch.delenv("GGL_GPU_CACHE_MB")
    with pytest.raises(OptionError, match="must be 0 or more"):
        Renderer(gpu_cache_mb=-1)
    monkeypatch.setenv("GGL_ASSET_CACHE_MB", "-")
    with pytest.raises(OptionError, match="GGL_ASSET_CACHE_MB"):
        Renderer()


def test_small_budget_evicts_least_recently_used_first(tmp_path):
    names = ["cone", "cylinder", "lowpoly_sphere", "cube"]
    scenes = {n: write(tmp_path, f"{n}.yaml", [{"mesh": n}]) for n in names}
    with Renderer(gpu_cache_mb=64) as probe:       # the meshes' sizes as the cache estimates them
        for n in names:
            probe.render(scenes[n])
        size = {n: probe.executor.resources.meshes.cache.nbytes(f"builtin:{n}") for n in names}
    # room for the cylinder and the low-poly sphere: after cone, cylinder, low-poly sphere, cube
    # the cone (least recently used) is evicted, the other two stay idle
    budget = size["cylinder"] + size["lowpoly_sphere"]
    assert size["cone"] + size["cylinder"] <= budget < size["cone"] + budget
    with Renderer(gpu_cache_mb=budget / 2 ** 20) as r:
        meshes = r.executor.resources.meshes.cache
        for n in names:
            res = r.render(scenes[n])
            assert r.executor.lru.bytes <= budget
            assert res.stats.evictions["meshes"] == (n == "cube")
        assert res.stats.releases["meshes"] == 1
        assert sorted(meshes.idle_keys()) == ["builtin:cylinder", "builtin:lowpoly_sphere"]
        res = r.render(scenes["cylinder"])         # idle: reused, not uploaded
        assert res.stats.uploads["meshes"] == 0 and res.stats.reuses["meshes"] == 1
        res = r.render(scenes["cone"])             # evicted: uploaded again; the low-poly sphere
        assert res.stats.uploads["meshes"] == 1    # is now the least recently used: evicted
        assert res.stats.evictions["meshes"] == 1
        assert sorted(meshes.idle_keys()) == ["builtin:cube", "builtin:cylinder"]
        assert r.executor.lru.bytes <= budget


def test_trim_frees_what_the_last_frame_did_not_use(tmp_path):
    a = write(tmp_path, "a.yaml", [{"mesh": "sphere", "shading": "phong"}])
    b = write(tmp_path, "b.yaml", [{"mesh": "cube"}])
    (tmp_path / "c.yaml").write_text(b.read_text().replace("width: 32", "width: 40"))
    with Renderer(gpu_cache_mb=64) as r:
        r.render(a)
        r.render(tmp_path / "c.yaml")
        ex = r.executor
        mem = ex.memory()
        assert mem["meshes"]["idle"] == 1 and mem["programs"]["idle"] == 1 and mem["targets"]["idle"] == 2
        freed = r.trim()
        assert freed == 4
        mem = ex.memory()
        assert all(m["idle"] == 0 and m["idle_bytes"] == 0 for m in mem.values())
        assert ex.resources.meshes.cache.keys() == ["builtin:cube"] and len(ex.targets) == 2
        assert ex.trim() == 0
        assert r.render(tmp_path / "c.yaml").stats.uploads == {"programs": 0, "meshes": 0, "textures": 0}


def test_twenty_scenes_compile_each_program_once(tmp_path):
    """A batch of 20 different scenes in one process (shading modes, textures, OBJ meshes,
    sample counts) compiles each distinct program once and uploads each mesh and texture once."""
    from PIL import Image
    shadings = ["blinn", "phong", "blinn_vertex", "phong_vertex", "unlit"]
    meshes = ["cube", "sphere", "torus", "cone", "cylinder", "plane", "quad", "lowpoly_sphere"]
    Image.new("RGB", (8, 8), (200, 100, 50)).save(tmp_path / "t.png")
    (tmp_path / "m.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
                                    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n")
    scenes = []
    for i in range(20):
        objs = [{"mesh": meshes[i % 8] if i % 5 else "m.obj", "material": "a" if i % 3 else "t",
                 "shading": shadings[i % 5]},
                {"mesh": meshes[(i + 3) % 8], "material": "a", "shading": shadings[(i + 2) % 5],
                 "position": [1.5, 0, 0]}]
        p = write(tmp_path, f"s{i}.yaml", objs, {"a": {"diffuse": [0.1 * (i % 10), 0.5, 0.5]},
                                                 "t": {"diffuse": [1, 1, 1], "texture": "t.png"}})
        p.write_text(p.read_text().replace("samples: 1", f"samples: {1 + 3 * (i % 2)}"))
        scenes.append(p)
    with Renderer(gpu_cache_mb=64, use_cache=False) as r:
        uploads = {"programs": 0, "meshes": 0, "textures": 0}
        programs: set = set()
        for _ in range(2):
            for p in scenes:
                res = r.render(p)
                programs |= {item.program for ps in res.renderlist.passes for item in ps.items}
                for k in uploads:
                    uploads[k] += res.stats.uploads[k]
        assert uploads["programs"] == len(programs) > 5
        assert uploads["meshes"] == 9 and uploads["textures"] == 1
        assert r.library.stats.mesh_loads == 9 and r.library.stats.image_loads == 1   # CPU side too


def test_asset_library_keeps_idle_copies_within_its_budget(tmp_path):
    """The CPU side: decoded images and meshes the current scene does not use stay (no
    decoding again on a switch) up to GGL_ASSET_CACHE_MB; an edited file's old version goes."""
    import os

    import numpy as np
    from PIL import Image

    from ggl_cli.assets.library import AssetLibrary
    lib = AssetLibrary(use_disk_cache=False, budget_mb=1)
    for name in ("a", "b", "c"):
        Image.fromarray(np.full((256, 256, 3), 10, np.uint8)).save(tmp_path / f"{name}.png")   # 256 KB each
    keys = {n: lib.image_key(tmp_path / f"{n}.png") for n in "abc"}
    for n in "abc":
        lib.image(keys[n])
        lib.retain_only(set(), {keys[n]})
    assert lib.stats.image_loads == 3 and lib.stats.evictions == 0
    lib.image(keys["a"])                                   # a hit: nothing decoded again
    assert lib.stats.image_loads == 3 and lib.stats.image_hits == 1
    small = AssetLibrary(use_disk_cache=False, budget_mb=0.3)   # room for one idle image
    for n in "abc":
        small.image(keys[n])
        small.retain_only(set(), {keys[n]})
    assert small.stats.evictions == 1 and sorted(small._images) == sorted([keys["b"], keys["c"]])
    assert small.idle_bytes(image_keys={keys["c"]}) == 256 * 256 * 4
    Image.fromarray(np.full((256, 256, 3), 99, np.uint8)).save(tmp_path / "c.png")
    st = os.stat(tmp_path / "c.png")
    os.utime(tmp_path / "c.png", ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
    new = small.image_key(tmp_path / "c.png")
    assert new != keys["c"] and small.image(new).pixels[0, 0, 0] == 99     # the edit reloads
    small.retain_only(set(), {new})
    assert keys["c"] not in small._images and keys["b"] in small._images   # the old version is dropped
    zero = AssetLibrary(use_disk_cache=False, budget_mb=0)       # 0: only what the scene uses
    zero.image(keys["a"])
    zero.retain_only(set(), set())
    assert not zero._images


def test_release_is_idempotent_and_context_manager(tmp_path):
    scene = write(tmp_path, "a.yaml", [{"mesh": "cube"}])
    r = Renderer()
    r.render(scene)
    r.release()
    r.release()
    with Renderer() as r2:
        assert r2.render(scene).pixels.max() > 0


def test_renders_are_deterministic(tmp_path):
    scene = write(tmp_path, "a.yaml", [{"mesh": "torus", "rotation": [30, 20, 10]}])
    with Renderer() as r1:
        a = r1.render(scene).pixels
        b = r1.render(scene).pixels
    with Renderer() as r2:
        c = r2.render(scene).pixels
    assert a.tobytes() == b.tobytes() == c.tobytes()


def test_several_renderers_in_one_process(tmp_path):
    """Each executor makes its own context current while it draws: creating or releasing
    another renderer in between does not disturb it."""
    scene = write(tmp_path, "a.yaml", [{"mesh": "sphere"}, {"mesh": "cube", "position": [1, 0, 0]}])
    a = Renderer()
    first = a.render(scene).pixels
    b = Renderer()
    assert b.render(scene).pixels.tobytes() == first.tobytes()
    assert a.render(scene).pixels.tobytes() == first.tobytes()
    b.release()
    assert a.render(scene).pixels.tobytes() == first.tobytes()
    with Renderer() as c:
        c.render(scene)
    assert a.render(scene).pixels.tobytes() == first.tobytes()
    a.release()


def test_edited_assets_reload_alone(tmp_path):
    """A warm renderer (as in ggl watch) reloads exactly what changed on disk: an edited MTL
    changes the colour without re-uploading the mesh; an edited texture is uploaded again."""
    import os

    import numpy as np
    from PIL import Image
    (tmp_path / "m.obj").write_text("mtllib m.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
                                    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl red\nf 1/1 2/2 3/3 4/4\n")
    (tmp_path / "m.mtl").write_text("newmtl red\nKd 1 0 0\n")
    Image.new("RGB", (4, 4), (255, 255, 255)).save(tmp_path / "t.png")
    scene = write(tmp_path, "s.yaml", [{"mesh": "m.obj"}, {"mesh": "quad", "material": "tex", "position": [2.2, 0, 0]}],
                  {"tex": {"diffuse": [1, 1, 1], "texture": "t.png"}})
    with Renderer(use_cache=False) as r:
        first = r.render(scene)
        assert first.stats.uploads["meshes"] == 2 and first.stats.uploads["textures"] == 1
        assert str((tmp_path / "m.mtl").resolve()) in {str(p) for p in first.asset_files}
        px = first.pixels[12, 16]
        assert px[0] > 0 and px[1] == 0                      # red quad in the middle
        (tmp_path / "m.mtl").write_text("newmtl red\nKd 0 1 0\n")
        st = os.stat(tmp_path / "m.mtl")
        os.utime(tmp_path / "m.mtl", ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
        second = r.render(scene)
        assert second.pixels[12, 16][1] > 0 and second.pixels[12, 16][0] == 0   # now green
        assert second.stats.uploads == {"programs": 0, "meshes": 0, "textures": 0}
        Image.new("RGB", (4, 4), (0, 0, 255)).save(tmp_path / "t.png")
        st = os.stat(tmp_path / "t.png")
        os.utime(tmp_path / "t.png", ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
        third = r.render(scene)                  # the old version is freed, not kept idle
        assert third.stats.uploads["textures"] == 1 and third.stats.releases["textures"] == 1
        assert third.stats.idle["textures"] == 0 and len(r.executor.resources.textures.cache) == 1
        assert third.stats.uploads["meshes"] == 0
        assert not np.array_equal(third.pixels, second.pixels)


def test_renderer_trim_keeps_what_the_last_render_used(tmp_path):
    from PIL import Image
    Image.new("RGB", (4, 4), (255, 0, 0)).save(tmp_path / "a.png")
    Image.new("RGB", (4, 4), (0, 255, 0)).save(tmp_path / "b.png")
    a = write(tmp_path, "a.yaml", [{"mesh": "quad", "material": "t"}], {"t": {"texture": "a.png"}})
    b = write(tmp_path, "b.yaml", [{"mesh": "quad", "material": "t"}], {"t": {"texture": "b.png"}})
    with Renderer(gpu_cache_mb=64) as r:
        r.render(a)
        res = r.render(b)
        assert res.stats.idle["textures"] == 1 and len(r.library._images) == 2
        r.trim()
        assert list(r.library._images) == list(res.renderlist.textures)
        assert [ref.key for ref in r.executor.resources.textures.cache] == list(res.renderlist.textures)
        assert r.render(b).stats.uploads["textures"] == 0 and r.library.stats.image_loads == 2
