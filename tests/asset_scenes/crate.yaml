# yaml-language-server: $schema=../../schemas/scene.schema.json
# The moderngl-window crate (MIT): RGBA texture through its MTL.
ggl: 1
output: {width: 240, height: 240}
camera: {position: [1.6, 1.3, 2.0], target: [0, 0, 0], fov: 40}
lights:
  - {type: ambient, color: [0.2, 0.2, 0.2]}
  - {type: directional, direction: [-0.7, -1, -0.4]}
objects:
  - {name: crate, mesh: ../../../shared/assets/mglw-crate/crate.obj, rotation: [0, 20, 0]}
