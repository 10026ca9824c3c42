# yaml-language-server: $schema=../../schemas/scene.schema.json
# The assimp spider (BSD-3): 5 materials, backslash texture paths, progressive JPEGs.
ggl: 1
output: {width: 320, height: 240}
camera: {position: [90, 85, 140], target: [-15, -5, -10], fov: 45, far: 2000}
lights:
  - {type: ambient, color: [0.25, 0.25, 0.25]}
  - {type: directional, direction: [-0.4, -1, -0.5]}
objects:
  - {name: spider, mesh: ../../../shared/assets/assimp-spider/spider.obj}
