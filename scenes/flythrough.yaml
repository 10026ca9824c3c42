# yaml-language-server: $schema=../schemas/scene.schema.json
# A flythrough: a path rig carries the camera at constant speed along a winding line between
# pillars and spheres in the fog and through an arch, looking ahead along the path.
#   ggl render flythrough.yaml -o flythrough.mp4
ggl: 1
output: {width: 640, height: 360, samples: 4, background: [0.62, 0.66, 0.72]}
camera:
  fov: 55
  far: 200
  rig:
    type: path
    points: [[0, 1.6, 12], [1.5, 1.4, 6], [-1.2, 1.3, 0], [1.0, 1.6, -6], [0, 2.0, -11], [0, 2.0, -18]]
lights:
  - {type: ambient, color: [0.3, 0.3, 0.33]}
  - {type: directional, direction: [-0.5, -1, -0.3], color: [1.0, 0.96, 0.9], intensity: 0.9, shadow: true}
materials:
  ground: {diffuse: [0.5, 0.55, 0.45], texture: ../assets/textures/checker.png}
  stone: {diffuse: [0.7, 0.68, 0.64], specular: [0.1, 0.1, 0.1], shininess: 12}
  teal: {diffuse: [0.1, 0.55, 0.55], specular: [0.4, 0.4, 0.4], shininess: 48}
  gold: {diffuse: [0.85, 0.62, 0.2], specular: [1.0, 0.85, 0.5], shininess: 64}
ground: {size: 80, material: ground, texture_repeat: 20}
fog: {mode: exp2, color: [0.62, 0.66, 0.72], density: 0.045, sky: true}
objects:
  - {name: pillar1, mesh: cylinder, material: stone, position: [-2.5, 1.5, 8], scale: [0.6, 3, 0.6]}
  - {name: pillar2, mesh: cylinder, material: stone, position: [3, 1.5, 3], scale: [0.6, 3, 0.6]}
  - {name: pillar3, mesh: cylinder, material: stone, position: [-3, 1.5, -3], scale: [0.6, 3, 0.6]}
  - {name: pillar4, mesh: cylinder, material: stone, position: [2.8, 1.5, -9], scale: [0.6, 3, 0.6]}
  - {name: ball1, mesh: sphere, material: teal, position: [0, 0.6, 3], scale: 1.2}
  - {name: ball2, mesh: sphere, material: teal, position: [0.5, 0.6, -3], scale: 1.2}
  - {name: knot, mesh: ../assets/meshes/torus_knot.obj, material: gold, position: [-0.5, 1.0, -9], scale: 0.7}
  - {name: arch_left, mesh: cube, material: stone, position: [-1.6, 2, -14], scale: [0.5, 4, 0.5]}
  - {name: arch_right, mesh: cube, material: stone, position: [1.6, 2, -14], scale: [0.5, 4, 0.5]}
  - {name: arch_top, mesh: cube, material: stone, position: [0, 4.2, -14], scale: [3.7, 0.5, 0.5]}
  - {name: beacon, mesh: sphere, material: gold, position: [0, 2.2, -25], scale: 3}
animation:
  fps: 24
  frames: 144
test: {frames: [0, 96]}            # ggl test compares these frames with goldens
