"""The scene file's pydantic models and validation with errors mapped back to file:line."""

from .models import SCENE_FORMAT_VERSION, Scene  # noqa: F401
from .validate import parse_scene_file, validate_scene  # noqa: F401
