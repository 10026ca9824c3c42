# yaml-language-server: $schema=../schemas/scene.schema.json
# Thesis figure 4-29: a skybox behind a few objects on a ground, here the six-face form (one PNG per face).
# Renders the same pixels as fig_4_29_skybox_cube.yaml (the same sky as one cross image).
# The sun of the procedural sky (assets/make_assets.py) is ahead and to the left; the light comes from it.
ggl: 1
output: {width: 640, height: 360, background: [1, 0, 1]}   # not used: the sky covers it
camera: {position: [0.6, 1.5, 5.5], target: [-0.3, 1.1, 0], fov: 55}
skybox:
  faces:
    right: ../assets/textures/skybox/sky/px.png
    left: ../assets/textures/skybox/sky/nx.png
    top: ../assets/textures/skybox/sky/py.png
    bottom: ../assets/textures/skybox/sky/ny.png
    back: ../assets/textures/skybox/sky/pz.png
    front: ../assets/textures/skybox/sky/nz.png
lights:
  - {type: ambient, color: [0.22, 0.24, 0.3]}
  - {type: directional, direction: [0.45, -0.32, 1.0], color: [1.0, 0.95, 0.85], intensity: 1.0}
materials:
  floor: {diffuse: [0.75, 0.75, 0.72], texture: ../assets/textures/checker.png}
  marble: {diffuse: [0.9, 0.9, 0.9], specular: [0.7, 0.7, 0.7], shininess: 80, texture: ../assets/textures/marble.png}
  brick: {diffuse: [0.9, 0.9, 0.9], specular: [0.05, 0.05, 0.05], shininess: 8, texture: ../assets/textures/bricks.png}
  gold: {diffuse: [0.85, 0.62, 0.2], specular: [1.0, 0.85, 0.5], shininess: 48}
ground: {size: 12, material: floor, texture_repeat: 4}
objects:
  - {name: ball, mesh: sphere, material: marble, position: [0, 0.7, 0], scale: 1.4}
  - {name: block, mesh: cube, material: brick, position: [-1.9, 0.5, -1.0], rotation: [0, 30, 0]}
  - {name: knot, mesh: ../assets/meshes/torus_knot.obj, material: gold, position: [1.9, 0.9, 0.4], rotation: [20, -30, 0], scale: 1.3}
