"""The scene file's pydantic models and validation with errors mapped back to file:line."""

from .models import Scene, SCENE_FORMAT_VERSION  # noqa: F401
from .validate import validate_scene, parse_scene_file  # noqa: F401
