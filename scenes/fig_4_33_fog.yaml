# yaml-language-server: $schema=../schemas/scene.schema.json
# Thesis figure 4-33: fogged objects receding into the distance. The thesis's own "power" fog:
# the fog amount is (distance * mul)^(2 * power), kept within 0.2..1.0, blended with grey.
ggl: 1
output: {width: 640, height: 360, background: [0.05, 0.05, 0.08]}
camera: {position: [2.2, 1.3, 3.2], target: [-0.4, 0.1, -8], fov: 45, far: 200}
lights:
  - {type: ambient, color: [0.25, 0.25, 0.28]}
  - {type: directional, direction: [-0.4, -1, -0.6], color: [1.0, 0.96, 0.88], intensity: 0.9}
materials:
  ground: {diffuse: [0.35, 0.42, 0.3], texture: ../assets/textures/checker.png}
  red: {diffuse: [0.75, 0.12, 0.1], specular: [0.4, 0.4, 0.4], shininess: 48}
  teal: {diffuse: [0.1, 0.55, 0.55], specular: [0.3, 0.3, 0.3], shininess: 32}
  gold: {diffuse: [0.8, 0.6, 0.15], specular: [0.6, 0.5, 0.3], shininess: 64}
ground: {size: 80, material: ground, texture_repeat: 20}
fog: {mode: power, color: [0.7, 0.7, 0.7], mul: 0.035, power: 1, min: 0.2, max: 1.0, sky: true}
objects:
  - {name: knot1, mesh: ../assets/meshes/torus_knot.obj, material: gold, position: [0, 0.9, 0], scale: 0.6}
  - {name: cube1, mesh: cube, material: red, position: [-1.8, 0.5, -4], rotation: [0, 30, 0]}
  - {name: ball1, mesh: sphere, material: teal, position: [1.2, 0.6, -7], scale: 1.2}
  - {name: knot2, mesh: ../assets/meshes/torus_knot.obj, material: gold, position: [-1.2, 0.9, -11], scale: 0.6}
  - {name: cube2, mesh: cube, material: red, position: [1.5, 0.5, -15], rotation: [0, 60, 0]}
  - {name: ball2, mesh: sphere, material: teal, position: [-2.2, 0.6, -19], scale: 1.2}
  - {name: knot3, mesh: ../assets/meshes/torus_knot.obj, material: gold, position: [0.8, 0.9, -24], scale: 0.6}
  - {name: cube3, mesh: cube, material: red, position: [-1, 0.5, -30], rotation: [0, 15, 0]}
