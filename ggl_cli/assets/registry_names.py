"""File extensions the asset loaders accept (kept import-light for validation without loaders)."""

MESH_EXTENSIONS = (".obj",)
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tga")
