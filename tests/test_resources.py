"""GPU resources: one copy per mesh/program however many objects use it, counted references,
release when a frame no longer uses them, nothing alive after release()."""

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


def test_one_gpu_copy_per_mesh_and_release_on_switch(tmp_path):
    mats = {f"m{i}": {"diffuse": [0.1 * i, 0.5, 0.5]} for i in range(5)}
    many = write(tmp_path, "a.yaml", [{"mesh": "sphere", "material": f"m{i}", "position": [i - 2, 0, 0],
                                       "scale": 0.5} for i in range(5)], mats)
    other = write(tmp_path, "b.yaml", [{"mesh": "cube"}])
    with Renderer() as r:
        res = r.render(many)
        s = res.stats
        assert s.draws == 5                       # five materials: five draws
        assert s.uploads["meshes"] == 1 and s.reuses["meshes"] == 4
        meshes = r.executor.resources.meshes.cache
        assert meshes.refcount("builtin:sphere") == 5
        res2 = r.render(many)                     # warm: nothing uploaded again
        assert res2.stats.uploads == {"programs": 0, "meshes": 0, "textures": 0}
        res3 = r.render(other)                    # switch: the sphere is released, the cube uploaded
        assert res3.stats.uploads["meshes"] == 1 and res3.stats.releases["meshes"] == 1
        assert meshes.keys() == ["builtin:cube"]
        executor = r.executor
    assert executor.resources.live_count() == 0
    assert len(executor.targets) == 0              # render targets released too
    executor.release()                            # idempotent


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
        third = r.render(scene)
        assert third.stats.uploads["textures"] == 1 and third.stats.releases["textures"] == 1
        assert third.stats.uploads["meshes"] == 0
        assert not np.array_equal(third.pixels, second.pixels)
