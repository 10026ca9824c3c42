"""The JSON Schema file is what `ggl schema` prints; every shipped scene names it and validates."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "scenes").glob("*.yaml"))


def test_schema_file_is_current():
    from ggl_cli.schema.jsonschema import schema_text
    committed = (ROOT / "schemas" / "scene.schema.json").read_text(encoding="utf-8")
    assert committed == schema_text(), \
        "schemas/scene.schema.json is stale: run `ggl schema > schemas/scene.schema.json`"


def test_ggl_schema_command_prints_it():
    out = subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "schema"], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0
    schema = json.loads(out.stdout)
    assert schema["additionalProperties"] is False
    assert {"ggl", "camera"} <= set(schema["required"])
    assert out.stdout == (ROOT / "schemas" / "scene.schema.json").read_text(encoding="utf-8")


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.name)
def test_scene_names_schema_and_checks(scene):
    first = scene.read_text(encoding="utf-8").splitlines()[0]
    assert first == "# yaml-language-server: $schema=../schemas/scene.schema.json"
    from ggl_cli.pipeline import check_scene
    check_scene(scene)


def test_hex_and_list_colours_agree():
    from ggl_cli.schema.models import Material
    m = Material(diffuse="#ffffff", specular="#000000", emissive="#808080")
    assert m.diffuse == (1.0, 1.0, 1.0) and m.specular == (0.0, 0.0, 0.0)
    assert abs(m.emissive[0] - ((128 / 255 + 0.055) / 1.055) ** 2.4) < 1e-12


def test_defaults_follow_the_contract():
    from ggl_cli.schema.models import Scene
    s = Scene.model_validate({"ggl": 1, "camera": {"position": [0, 2, 6]},
                              "lights": [{"type": "spot", "position": [0, 5, 0]}],
                              "materials": {"w": {}}, "objects": [{"mesh": "cube"}]})
    assert (s.output.width, s.output.height, s.output.samples, s.output.color_space) == (640, 480, 4, "srgb")
    c = s.camera
    assert (c.type, c.target, c.up, c.fov, c.ortho_height, c.near, c.far) == \
        ("perspective", (0, 0, 0), (0, 1, 0), 50, 10, 0.1, 1000)
    lt = s.lights[0]
    assert (lt.color, lt.intensity, lt.ambient, lt.inner_cone, lt.outer_cone, lt.exponent) == \
        ((1, 1, 1), 1, (0, 0, 0), 30, 45, 1)
    assert (lt.attenuation.constant, lt.attenuation.linear, lt.attenuation.quadratic) == (1, 0, 0)
    w = s.materials["w"]
    assert (w.diffuse, w.ambient_color, w.specular, w.shininess, w.emissive) == \
        ((0.8, 0.8, 0.8), (0.8, 0.8, 0.8), (0, 0, 0), 32, (0, 0, 0))
    o = s.objects[0]
    assert (o.shading, o.position, o.rotation, o.scale) == ("blinn", (0, 0, 0), (0, 0, 0), 1)


def test_readme_example_scene_is_valid(tmp_path):
    """The scene shown in the README validates (written where a scene in scenes/ would be)."""
    import re

    from ggl_cli.pipeline import check_scene
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = next(b for b in re.findall(r"```yaml\n(.*?)```", text, re.S)
                 if b.lstrip().startswith("# yaml-language-server"))
    (tmp_path / "scenes").mkdir()
    (tmp_path / "assets").symlink_to(ROOT / "assets")
    scene = tmp_path / "scenes" / "example.yaml"
    scene.write_text(block, encoding="utf-8")
    parsed, warnings = check_scene(scene)
    assert not warnings
    assert {"ball", "pedestal", "tip", "knot"} <= {o.name for o in parsed.scene.objects} | {
        c.name for o in parsed.scene.objects for c in o.children}
