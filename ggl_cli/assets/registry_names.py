"""File extensions the asset loaders accept (kept import-light for validation without loaders)."""

MESH_EXTENSIONS = (".obj", ".ply", ".stl")
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tga")
HDR_EXTENSIONS = (".hdr", ".exr")
#: Images an environment or a skybox may be: the textures' formats and linear HDR radiance.
ENVIRONMENT_EXTENSIONS = IMAGE_EXTENSIONS + HDR_EXTENSIONS
#: What ``mesh:`` takes: the mesh formats and the glTF 2.0 model files (``assets/models.py``).
MODEL_EXTENSIONS = MESH_EXTENSIONS + (".gltf", ".glb")
