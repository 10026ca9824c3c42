"""The mapping of pydantic errors to ``file:line:col: path: message`` follows the models.

Test-only models add the unions that upcoming features bring (a ``Vec3 | Track`` field, a
discriminated union of camera rigs, particle emitters with a ``type:``) and go through the same
mapping as the scene, read with the real YAML loader so every position is a real one.
"""

from __future__ import annotations

from typing import Annotated, Literal

import pytest
from pydantic import BaseModel, Field, ValidationError

from ggl_cli.io.yamlmarks import load_yaml_text
from ggl_cli.schema import models as m
from ggl_cli.schema.error_map import error_path, pydantic_diagnostics
from ggl_cli.schema.models import PosFloat, Strict, Tagged, UnionHint, Vec3


class Track(Strict):
    """Keyframes: ``[[time, [x, y, z]], ...]``."""

    keys: list[tuple[float, Vec3]]


class OrbitRig(Strict):
    type: Literal["orbit"]
    radius: PosFloat = 5.0
    height: float = 1.0


class PathRig(Strict):
    type: Literal["path"]
    points: list[Vec3]


Rig = Annotated[OrbitRig | PathRig, Field(discriminator="type"), Tagged("rig")]


class BurstEmitter(Strict):
    type: Literal["burst"]
    burst: int = 10             # a field spelt like its own tag


class StreamEmitter(Strict):
    type: Literal["stream"]
    rate: PosFloat | Track = 1.0


Emitter = Annotated[BurstEmitter | StreamEmitter, Field(discriminator="type"), Tagged("emitter")]


class Shot(Strict):
    position: Vec3 | Track = (0.0, 0.0, 0.0)
    size: Annotated[PosFloat | Track, UnionHint("a positive number or a keyframe track")] = 1.0
    rig: Rig | None = None
    emitters: list[Emitter] = Field(default_factory=list)


def diagnose(text: str, root: type[BaseModel] = Shot) -> list[str]:
    """``line:col: path: message`` for every problem, in file order."""
    data, marks = load_yaml_text(text, "shot.yaml")
    with pytest.raises(ValidationError) as info:
        root.model_validate(data)
    diags = pydantic_diagnostics(info.value, data, marks, "shot.yaml", root)
    return [f"{d.line}:{d.col}: {d.path}: {d.message}" for d in sorted(diags, key=lambda d: (d.line, d.col))]


# -- discriminated unions ---------------------------------------------------------------------

def test_misspelt_key_is_matched_against_the_tagged_members_fields():
    assert diagnose("rig: {type: orbit, radus: 2}\n") == [
        "1:20: rig.radus: unknown key 'radus' (did you mean 'radius'?)"]
    # the same key in a path rig: nothing close among *its* fields
    assert diagnose("rig:\n  type: path\n  radus: 2\n") == [
        "2:3: rig.points: required key 'points' is missing",
        "3:3: rig.radus: unknown key 'radus'"]


def test_unknown_tag_names_the_noun_and_the_expected_tags():
    assert diagnose("rig:\n  type: orbt\n") == [
        "2:9: rig.type: unknown rig type 'orbt': expected one of orbit, path (did you mean 'orbit'?)"]


def test_missing_tag_lists_the_tags_from_the_model():
    assert diagnose("rig: {radius: 2}\nemitters:\n  - {burst: 3}\n") == [
        "1:6: rig: a rig needs a 'type': one of orbit, path",
        "3:5: emitters[0]: an emitter needs a 'type': one of burst, stream"]


def test_a_field_spelt_like_its_tag_is_a_field():
    assert diagnose("emitters:\n  - {type: burst, burst: many}\n") == [
        "2:26: emitters[0].burst: Input should be a valid integer (got 'many')"]


# -- smart unions -------------------------------------------------------------------------------

TRACK = """\
position:
  keys:
    - [0, [0, 0, 0]]
    - [1, [0, 2, oops]]
"""


def test_bad_value_deep_in_a_track_member():
    assert diagnose(TRACK) == ["4:18: position.keys[1][1][2]: Input should be a valid number (got 'oops')"]


def test_short_vector_and_misspelt_key_in_a_track_member():
    assert diagnose("position:\n  keys:\n    - [1, [0, 2]]\n") == [
        "3:11: position.keys[0][1]: expected a list of 3 numbers, got 2"]
    assert diagnose("position:\n  keys: []\n  kyes: 1\n") == [
        "3:3: position.kyes: unknown key 'kyes' (did you mean 'keys'?)"]


def test_a_list_is_checked_as_the_vector_member():
    assert diagnose("position: [1, 2, x]\n") == ["1:18: position[2]: Input should be a valid number (got 'x')"]


def test_value_of_no_members_shape_gets_one_derived_message():
    assert diagnose("position: 5\n") == [
        "1:11: position: should be one of: a list of 3 numbers, a mapping (Track) (got 5)"]
    assert diagnose("emitters:\n  - {type: stream, rate: -1}\n") == [
        "2:26: emitters[0].rate: should be one of: a positive number, a mapping (Track) (got -1)"]


def test_union_hint_gives_one_message_for_any_error_in_the_value():
    assert diagnose("size: [1, 2, 3]\n") == ["1:7: size: should be a positive number or a keyframe track"]
    assert diagnose("size: {keys: [[0, [1, 2, x]]]}\n") == [
        "1:7: size: should be a positive number or a keyframe track"]
    assert diagnose("size: fast\n") == ["1:7: size: should be a positive number or a keyframe track (got 'fast')"]


def test_smart_union_inside_a_discriminated_member_inside_a_list():
    text = "emitters:\n  - type: stream\n    rate: {keys: [[x, [1, 2, 3]]]}\n"
    assert diagnose(text) == ["3:20: emitters[0].rate.keys[0][0]: Input should be a valid number (got 'x')"]


# -- the walk itself ------------------------------------------------------------------------------

def test_error_path_drops_union_tags_because_the_types_have_unions_there():
    path = error_path(("rig", "orbit", "radus"), Shot)
    assert path.loc == ("rig", "radus") and path.parent_model is OrbitRig
    path = error_path(("position", "Track", "keys", 1, 1, 2), Shot)
    assert path.loc == ("position", "keys", 1, 1, 2) and path.steps[1].tp is Track
    path = error_path(("emitters", 0, "burst", "burst"), Shot)
    assert path.loc == ("emitters", 0, "burst") and path.parent_model is BurstEmitter
    # a label that names no member and is followed by nothing: the union's value as a whole
    path = error_path(("position", "tuple[float, float, float]"), Shot)
    assert path.loc == ("position",) and [u.member for u in path.unions] == [None]


# -- the scene's own unions keep their messages -----------------------------------------------------

SCENE = """\
ggl: 1
camera: {position: [0, 2, 5]}
lights:
  - {type: directonal}
  - {intensity: 2}
  - {type: point, positon: [1, 2, 3]}
objects:
  - {mesh: cube, scale: -2}
  - {mesh: cube, scale: [1, -2, 3]}
"""


def test_scene_lights_and_scale_messages():
    assert diagnose(SCENE, m.Scene) == [
        "4:12: lights[0].type: unknown light type 'directonal': expected one of ambient, directional, point, "
        "spot (did you mean 'directional'?)",
        "5:5: lights[1]: a light needs a 'type': one of ambient, directional, point, spot",
        "6:5: lights[2].position: required key 'position' is missing",
        "6:19: lights[2].positon: unknown key 'positon' (did you mean 'position'?)",
        "8:25: objects[0].scale: should be a positive number or a list [x, y, z] of positive numbers (got -2)",
        "9:25: objects[1].scale: should be a positive number or a list [x, y, z] of positive numbers"]


def test_scene_is_the_default_root():
    data, marks = load_yaml_text(SCENE, "s.yaml")
    with pytest.raises(ValidationError) as info:
        m.Scene.model_validate(data)
    assert pydantic_diagnostics(info.value, data, marks, "s.yaml") == \
        pydantic_diagnostics(info.value, data, marks, "s.yaml", m.Scene)


def test_markers_stay_out_of_the_json_schema():
    assert m.UnionHint in {type(x) for x in m.SceneObject.model_fields["scale"].metadata}
    schema = str(m.Scene.model_json_schema())
    assert "UnionHint" not in schema and "Tagged" not in schema and "positive number or a list" not in schema
