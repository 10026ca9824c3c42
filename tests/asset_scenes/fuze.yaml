# yaml-language-server: $schema=../../schemas/scene.schema.json
# The fuze bottle (MIT): Z-up OBJ with its MTL (mtllib ./..., Tr) and JPEG texture.
ggl: 1
output: {width: 240, height: 320}
camera: {position: [0.25, 0.18, 0.3], target: [0, 0.1, 0], fov: 35}
lights:
  - {type: ambient, color: [0.2, 0.2, 0.2]}
  - {type: directional, direction: [-1, -0.6, -0.8]}
objects:
  - {name: fuze, mesh: ../../../shared/assets/fuze/fuze.obj, rotation: [-90, 0, 0]}
