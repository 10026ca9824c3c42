# yaml-language-server: $schema=../schemas/scene.schema.json
# Thesis figure: a directional light shining straight down onto a sphere.
ggl: 1
output: {width: 480, height: 360, background: [0.02, 0.02, 0.03]}
camera: {position: [0, 1.2, 3.2], target: [0, 0.45, 0], fov: 40}
lights:
  - {type: ambient, color: [0.05, 0.05, 0.05]}
  - {type: directional, direction: [0, -1, 0], color: [1, 1, 1], intensity: 1.0}
materials:
  clay: {diffuse: [0.75, 0.72, 0.68], specular: [0.3, 0.3, 0.3], shininess: 40}
  floor: {diffuse: [0.35, 0.37, 0.4]}
ground: {size: 8, material: floor}
objects:
  - {name: ball, mesh: sphere, material: clay, position: [0, 0.6, 0], scale: 1.2}
