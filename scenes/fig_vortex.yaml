# yaml-language-server: $schema=../schemas/scene.schema.json
# Thesis figure 4-34: the vortex particle system. 2,000 particles leave three points of a small
# ring, rise and turn about +Y as they rise: three spiral arms, pale blue to violet, added up
# (additive blending) over a dark stage. The ring of stones shows that particles behind them
# are hidden and those in front are not (depth-tested, no depth writes).
ggl: 1
output: {width: 640, height: 480, background: [0.015, 0.015, 0.03]}
camera: {position: [0, 2.4, 6.5], target: [0, 1.6, 0], fov: 45}
lights:
  - {type: ambient, color: [0.08, 0.08, 0.1]}
  - {type: point, position: [0, 1.0, 0], color: [0.45, 0.55, 1.0], intensity: 1.5,
     attenuation: {constant: 1, linear: 0.4, quadratic: 0.3}}
materials:
  stage: {diffuse: [0.25, 0.25, 0.3], specular: [0.2, 0.2, 0.25], shininess: 24}
  stone: {diffuse: [0.4, 0.38, 0.36], specular: [0.05, 0.05, 0.05], shininess: 8}
ground: {size: 16, material: stage}
objects:
  - {name: stone_front, mesh: cube, material: stone, position: [0.35, 0.35, 1.1], rotation: [0, 20, 0], scale: [0.5, 0.7, 0.35]}
  - {name: stone_back, mesh: cube, material: stone, position: [-0.7, 0.55, -1.3], rotation: [0, -15, 0], scale: [0.6, 1.1, 0.4]}
particles:
  - {name: vortex, preset: vortex, count: 2000, seed: 7, position: [0, 0, 0]}
