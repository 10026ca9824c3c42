# yaml-language-server: $schema=../schemas/scene.schema.json
# Picture-in-picture: the main view with two insets drawn over it, each from a named camera at
# its rectangle's aspect ratio: an orthographic map from above (bordered) and a close-up of the
# knot with its own background.
ggl: 1
output: {width: 480, height: 320, samples: 4, background: "#1b2230"}
camera: {position: [4.2, 3.1, 6.4], target: [0, 0.7, 0], fov: 45}
lights:
  - {type: ambient, color: [0.08, 0.08, 0.1]}
  - {type: directional, direction: [-1.0, -0.9, 0.25], color: [1.0, 0.95, 0.85], intensity: 0.85, shadow: true}
  - {type: point, position: [-2.2, 1.6, 1.8], color: "#ff9a3c", intensity: 1.5,
     attenuation: {constant: 1.0, linear: 0.35, quadratic: 0.25}}
materials:
  floor: {diffuse: [0.8, 0.8, 0.8], texture: ../assets/textures/checker.png}
  marble: {diffuse: [0.9, 0.9, 0.9], specular: [0.8, 0.8, 0.8], shininess: 96, texture: ../assets/textures/marble.png}
  brick: {diffuse: [0.9, 0.9, 0.9], texture: ../assets/textures/bricks.png}
  gold: {diffuse: [0.85, 0.62, 0.2], specular: [1.0, 0.85, 0.5], shininess: 48}
  jade: {diffuse: "#3aa37a", specular: [0.4, 0.4, 0.4], shininess: 32}
cameras:
  map: {type: orthographic, position: [0, 10, 0.001], target: [0, 0, 0], ortho_height: 8}
  closeup: {position: [3.4, 1.6, 2.6], target: [2.0, 0.9, 0.6], fov: 35}
insets:
  - {camera: map, rect: [14, 14, 120, 120], background: [0.02, 0.02, 0.03], border: {width: 2, color: [1, 1, 1]}}
  - {camera: closeup, rect: [318, 206, 150, 100], background: "#30384a", border: {width: 2, color: "#ffcc44"}}
ground: {size: 12, material: floor, texture_repeat: 3}
objects:
  - {name: marble_ball, mesh: sphere, material: marble, position: [0, 0.75, 0], scale: 1.5}
  - {name: brick_block, mesh: cube, material: brick, position: [-1.9, 0.5, -1.1], rotation: [0, 25, 0]}
  - {name: knot, mesh: ../assets/meshes/torus_knot.obj, material: gold, position: [2.0, 0.9, 0.6], rotation: [20, 30, 0], scale: 1.4}
  - {name: pillar, mesh: cylinder, material: jade, position: [-0.6, 0.5, 2.0], scale: [0.8, 1.0, 0.8]}
