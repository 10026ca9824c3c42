"""One list of the files a scene reads (io/scene_files.py), the same for validation, a
render's asset files (``--stats``, the watcher after a good render) and the watcher's list
for a scene that failed to validate."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from ggl_cli.errors import SceneError
from ggl_cli.io.scene_files import declared_files, scene_files
from ggl_cli.pipeline import check_scene, load_scene
from ggl_cli.watch.worker import referenced_files


def write_assets(tmp: Path) -> dict:
    (tmp / "models").mkdir()
    (tmp / "tex").mkdir()
    Image.fromarray(np.full((4, 4, 3), 200, np.uint8)).save(tmp / "tex" / "wood.png")
    Image.fromarray(np.full((4, 4, 3), 90, np.uint8)).save(tmp / "models" / "skin.png")
    (tmp / "models" / "box.mtl").write_text("newmtl skin\nKd 1 1 1\nmap_Kd skin.png\n")
    (tmp / "models" / "box.obj").write_text(
        "mtllib box.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl skin\nf 1/1 2/2 3/3\n")
    return {"ggl": 1, "camera": {"position": [0, 0.5, 3]},
            "lights": [{"type": "ambient", "color": [1, 1, 1]}],
            "materials": {"wood": {"texture": "tex/wood.png"}},
            "objects": [{"name": "a", "mesh": "models/box.obj"},
                        {"name": "b", "mesh": "cube", "material": "wood",
                         "children": [{"name": "c", "mesh": "models/box.obj", "position": [1, 0, 0]}]}]}


def test_declared_files_name_their_place(tmp_path):
    data = write_assets(tmp_path)
    files = declared_files(data, tmp_path)
    assert [(f.kind, f.loc, f.written) for f in files] == [
        ("texture", ("materials", "wood", "texture"), "tex/wood.png"),
        ("mesh", ("objects", 0, "mesh"), "models/box.obj"),
        ("mesh", ("objects", 1, "children", 0, "mesh"), "models/box.obj")]
    parsed_path = tmp_path / "s.yaml"
    parsed_path.write_text(yaml.safe_dump(data))
    from_model = declared_files(load_scene(parsed_path).scene, tmp_path)
    assert from_model == files                # a validated scene and its raw YAML agree


def test_check_render_and_watcher_list_the_same_files(tmp_path, renderer):
    data = write_assets(tmp_path)
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    want = sorted((tmp_path / p).resolve() for p in ("tex/wood.png", "models/box.obj", "models/box.mtl",
                                                      "models/skin.png"))
    parsed, _ = check_scene(path)
    result = renderer.render(path)
    assert [p.resolve() for p in result.asset_files] == want
    assert [p.resolve() for p in scene_files(parsed.scene, parsed.base_dir, renderer.library)] == want
    # the watcher, for a scene that fails validation, still watches what it names
    data["objects"][0]["positon"] = [0, 0, 0]
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SceneError):
        load_scene(path)
    watched = {p.resolve() for p in referenced_files(path)}
    assert {(tmp_path / p).resolve() for p in ("tex/wood.png", "models/box.obj", "models/box.mtl")} <= watched


def test_validation_reports_each_missing_file_at_its_line(tmp_path):
    data = write_assets(tmp_path)
    (tmp_path / "tex" / "wood.png").unlink()
    (tmp_path / "models" / "box.obj").rename(tmp_path / "models" / "gone.obj")
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(SceneError) as err:
        load_scene(path)
    got = [(d.path, d.message.split(":")[0]) for d in err.value.diagnostics]
    assert got == [("materials.wood.texture", "texture file not found"), ("objects[0].mesh", "mesh file not found"),
                   ("objects[1].children[0].mesh", "mesh file not found")]
