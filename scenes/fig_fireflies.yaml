# yaml-language-server: $schema=../schemas/scene.schema.json
# Thesis figure 4-35: fireflies. 300 small warm points appear over a meadow at night, drift
# upward with a sideways wobble and fade out; the distant ones are dimmed by the night's fog.
ggl: 1
output: {width: 640, height: 480, background: [0.01, 0.015, 0.035]}
camera: {position: [0, 1.6, 6.5], target: [0, 1.0, 0], fov: 50}
lights:
  - {type: ambient, color: [0.03, 0.04, 0.07]}
  - {type: directional, direction: [0.3, -1, -0.5], color: [0.45, 0.55, 0.9], intensity: 0.35}
materials:
  meadow: {diffuse: [0.1, 0.2, 0.08], specular: [0.02, 0.03, 0.02], shininess: 4}
  bark: {diffuse: [0.22, 0.15, 0.1]}
  leaves: {diffuse: [0.08, 0.2, 0.1], specular: [0.05, 0.05, 0.05], shininess: 8}
ground: {size: 40, material: meadow}
fog: {mode: exp, color: [0.01, 0.015, 0.035], density: 0.12}
objects:
  - name: tree_left
    mesh: cylinder
    material: bark
    position: [-2.4, 0.75, -1.5]
    scale: [0.25, 1.5, 0.25]
    children:
      - {name: crown_left, mesh: cone, material: leaves, position: [0, 1.3, 0], scale: [6, 1.4, 6]}
  - name: tree_right
    mesh: cylinder
    material: bark
    position: [2.8, 0.75, -3.5]
    scale: [0.25, 1.5, 0.25]
    children:
      - {name: crown_right, mesh: cone, material: leaves, position: [0, 1.3, 0], scale: [6, 1.4, 6]}
particles:
  - {name: fireflies, preset: fireflies, count: 300, seed: 11, position: [0, 0.3, 0],
     shape: {type: box, size: [9, 1.2, 9]}}
