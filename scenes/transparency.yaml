# yaml-language-server: $schema=../schemas/scene.schema.json
# Transparency: tinted glass panes and a glass ball (opacity, blended far to near after the
# opaque surfaces), a soft PNG-alpha decal (texture alpha times opacity) and leaf cut-outs
# (alpha_cutoff: hard edges, drawn as opaque) over coloured objects on a checker ground.
ggl: 1
output:
  width: 480
  height: 360
  samples: 4
  background: "#20262e"
camera:
  position: [3.6, 2.6, 6.2]
  target: [0, 0.8, 0]
  fov: 45
lights:
  - {type: ambient, color: [0.12, 0.12, 0.14]}
  - {type: directional, direction: [-0.5, -1.0, -0.6], color: [1.0, 0.96, 0.9], intensity: 0.8}
  - type: point
    position: [2.5, 2.5, 2.5]
    color: [1.0, 1.0, 1.0]
    intensity: 0.8
    attenuation: {constant: 1.0, linear: 0.1, quadratic: 0.05}
materials:
  floor: {diffuse: [0.75, 0.75, 0.75], texture: ../assets/textures/checker.png}
  red: {diffuse: "#d23a2a", specular: [0.3, 0.3, 0.3], shininess: 32}
  green: {diffuse: "#3aa35a", specular: [0.2, 0.2, 0.2], shininess: 16}
  yellow: {diffuse: "#e8c030", specular: [0.4, 0.4, 0.4], shininess: 48}
  blue_glass: {diffuse: [0.25, 0.5, 0.9], specular: [0.9, 0.9, 0.9], shininess: 96, opacity: 0.35}
  amber_glass: {diffuse: [0.95, 0.6, 0.15], specular: [0.9, 0.9, 0.9], shininess: 96, opacity: 0.45}
  clear_ball: {diffuse: [0.85, 0.9, 1.0], specular: [1.0, 1.0, 1.0], shininess: 128, opacity: 0.3}
  spots: {diffuse: [1, 1, 1], texture: ../assets/textures/soft_spots.png, opacity: 0.9}
  leaf: {diffuse: [1, 1, 1], texture: ../assets/textures/leaf.png, alpha_cutoff: 0.5}
ground: {size: 12, material: floor, texture_repeat: 3}
objects:
  - {name: red_ball, mesh: sphere, material: red, position: [-0.9, 0.6, -1.2], scale: 1.2}
  - {name: green_block, mesh: cube, material: green, position: [0.8, 0.5, -1.4], rotation: [0, 30, 0]}
  - {name: yellow_pillar, mesh: cylinder, material: yellow, position: [1.9, 0.75, -0.2], scale: [0.5, 1.5, 0.5]}
  - {name: blue_pane, mesh: cube, material: blue_glass, position: [-0.3, 0.8, 0.2], rotation: [0, 10, 0], scale: [2.4, 1.6, 0.05]}
  - {name: amber_pane, mesh: cube, material: amber_glass, position: [0.7, 0.7, 0.9], rotation: [0, 25, 0], scale: [1.4, 1.4, 0.05]}
  - {name: glass_ball, mesh: sphere, material: clear_ball, position: [-1.6, 0.45, 1.3], scale: 0.9}
  - {name: decal, mesh: quad, material: spots, shading: unlit, position: [-2.2, 1.2, -0.6], rotation: [0, 40, 0], scale: 1.4}
  - {name: leaf_a, mesh: quad, material: leaf, position: [2.1, 1.9, -0.2], rotation: [0, -20, 15], scale: 0.9}
  - {name: leaf_b, mesh: quad, material: leaf, position: [2.5, 0.45, 1.3], rotation: [-70, 0, 30], scale: 0.8}
