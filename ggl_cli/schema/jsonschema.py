"""The scene JSON Schema, generated from the pydantic models (``schemas/scene.schema.json``)."""

from __future__ import annotations

import json


def scene_schema() -> dict:
    from .models import Scene
    schema = Scene.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    return schema


def schema_text() -> str:
    return json.dumps(scene_schema(), indent=2, sort_keys=True) + "\n"
