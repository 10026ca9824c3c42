"""Property test: whatever a scene file holds, loading, validating and compiling it either
works or raises a SceneError/AssetError with file:line diagnostics; never anything else."""

from __future__ import annotations

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ggl_cli.assets.library import AssetLibrary
from ggl_cli.compile import compile_frame
from ggl_cli.errors import AssetError, SceneError
from ggl_cli.io.yamlmarks import load_yaml_text
from ggl_cli.schema.validate import validate_scene

KEYS = ["ggl", "output", "camera", "lights", "materials", "ground", "objects", "width", "height", "samples",
        "background", "color_space", "type", "position", "target", "up", "fov", "near", "far", "ortho_height",
        "direction", "color", "intensity", "ambient", "attenuation", "constant", "linear", "quadratic",
        "inner_cone", "outer_cone", "exponent", "diffuse", "specular", "shininess", "emissive", "mesh",
        "material", "shading", "rotation", "scale", "children", "name", "size", "texture_repeat", "test",
        "positon", "colour"]
ENUMS = ["perspective", "orthographic", "ambient", "directional", "point", "spot", "blinn", "phong",
         "blinn_vertex", "phong_vertex", "unlit", "srgb", "linear", "cube", "sphere", "plane", "torus", "#ff8800",
         "m", "x.obj"]

scalars = st.one_of(st.none(), st.booleans(), st.integers(-5, 5000), st.integers(),
                    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(ENUMS), st.text(max_size=8))
vec3 = st.lists(st.floats(-100, 100, allow_nan=False), min_size=0, max_size=4)
values = st.recursive(st.one_of(scalars, vec3),
                      lambda inner: st.one_of(st.lists(inner, max_size=4),
                                              st.dictionaries(st.sampled_from(KEYS), inner, max_size=6)),
                      max_leaves=30)

BASE = {"ggl": 1, "camera": {"position": [0, 1, 5]},
        "materials": {"m": {"diffuse": [0.5, 0.5, 0.5]}},
        "objects": [{"mesh": "cube", "material": "m"}]}


@st.composite
def scenes(draw):
    scene = {k: (dict(v) if isinstance(v, dict) else list(v) if isinstance(v, list) else v) for k, v in BASE.items()}
    for _ in range(draw(st.integers(0, 4))):
        path = draw(st.lists(st.sampled_from(KEYS), min_size=1, max_size=3))
        node = scene
        for key in path[:-1]:
            nxt = node.get(key)
            if not isinstance(nxt, dict):
                nxt = {}
                node[key] = nxt
            node = nxt
        node[path[-1]] = draw(values)
    if draw(st.booleans()):
        scene["lights"] = draw(st.lists(st.dictionaries(st.sampled_from(KEYS), values, max_size=5), max_size=3))
    return scene


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
@pytest.mark.slow
def test_any_scene_is_valid_or_a_located_error(tmp_path_factory, scene):
    path = tmp_path_factory.mktemp("fuzz") / "scene.yaml"
    text = yaml.safe_dump(scene, sort_keys=False)
    path.write_text(text)
    try:
        data, marks = load_yaml_text(text, str(path))
        parsed = validate_scene(data, marks, path, text)
        compile_frame(parsed, AssetLibrary())
    except (SceneError, AssetError) as exc:
        assert exc.diagnostics
        for d in exc.diagnostics:
            line = d.format()
            assert line.startswith(str(path)) and "\n" not in line
            assert d.message


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=200))
def test_any_text_is_yaml_or_a_located_error(text):
    try:
        data, marks = load_yaml_text(text, "x.yaml")
        validate_scene(data, marks, "x.yaml", text)
    except SceneError as exc:
        assert all(d.format().startswith("x.yaml") for d in exc.diagnostics)
