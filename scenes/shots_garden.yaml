# yaml-language-server: $schema=../schemas/scene.schema.json
# The second shot of shots.yaml (a scene of its own too): the same torus knot among brick
# blocks on a lawn, the camera dollying in over one second.
#   ggl render shots_garden.yaml -o garden.gif
ggl: 1
output: {width: 320, height: 180, samples: 4, background: [0.45, 0.6, 0.8]}
camera: {position: [3.5, 2.4, 6.5], target: [0, 1.0, 0], fov: 42}
animation:
  fps: 24
  frames: 24
  tracks:
    - {target: camera.position, keys: [[0, [3.5, 2.4, 6.5]], [1.0, [2.2, 1.8, 4.4]]], interpolation: smooth}
    - {target: objects.knot.rotation, keys: [[0, [0, 0, 30]], [1.0, [0, 90, 30]]]}
lights:
  - {type: ambient, color: [0.12, 0.13, 0.16]}
  - {type: directional, direction: [-0.4, -1, -0.7], color: [1.0, 0.97, 0.9], intensity: 0.95, shadow: true}
fog: {color: [0.45, 0.6, 0.8], mode: linear, start: 8, end: 30}
materials:
  lawn: {diffuse: [0.35, 0.6, 0.3], specular: [0, 0, 0], texture: ../assets/textures/checker.png}
  brick: {diffuse: [0.9, 0.9, 0.9], specular: [0.05, 0.05, 0.05], shininess: 8, texture: ../assets/textures/bricks.png}
  silver: {diffuse: [0.7, 0.72, 0.75], specular: [0.9, 0.9, 0.9], shininess: 64}
ground: {size: 30, material: lawn, texture_repeat: 10}
objects:
  - {name: knot, mesh: ../assets/meshes/torus_knot.obj, material: silver, position: [0, 1.1, 0], rotation: [0, 0, 30], scale: 1.1}
  - {name: block_a, mesh: cube, material: brick, position: [-2.2, 0.5, -1.0], rotation: [0, 20, 0]}
  - {name: block_b, mesh: cube, material: brick, position: [2.0, 0.4, -2.2], rotation: [0, -35, 0], scale: 0.8}
  - {name: block_c, mesh: cube, material: brick, position: [-0.8, 0.3, 2.2], rotation: [0, 50, 0], scale: 0.6}
