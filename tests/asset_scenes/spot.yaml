# yaml-language-server: $schema=../../schemas/scene.schema.json
# Spot the cow (Keenan Crane, public domain): no normals, no MTL; the texture is bound here.
ggl: 1
output: {width: 320, height: 240}
camera: {position: [1.8, 1.0, 2.4], target: [0, 0.1, 0], fov: 40}
lights:
  - {type: ambient, color: [0.15, 0.15, 0.15]}
  - {type: directional, direction: [-0.5, -1, -0.7]}
materials:
  spot: {diffuse: [1, 1, 1], specular: [0.2, 0.2, 0.2], shininess: 24, texture: ../../../shared/assets/spot/spot_texture.png}
objects:
  - {name: spot, mesh: ../../../shared/assets/spot/spot_triangulated.obj, material: spot, rotation: [0, 200, 0]}
