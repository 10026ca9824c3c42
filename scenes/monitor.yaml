# yaml-language-server: $schema=../schemas/scene.schema.json
# Render to texture (the thesis's frame buffers): a security camera films the courtyard and a
# monitor on the wall shows its view live. `targets.cctv` is rendered first, from the named
# camera `security`, then sampled by the material `screen` as `texture: "target:cctv"`.
ggl: 1
output: {width: 480, height: 320, samples: 4, background: "#10141c"}
camera: {position: [2.4, 2.0, 5.6], target: [-0.6, 1.1, -1.0], fov: 50}
lights:
  - {type: ambient, color: [0.08, 0.08, 0.1]}
  - {type: directional, direction: [-0.8, -1.0, -0.4], color: [1.0, 0.95, 0.85], intensity: 0.9, shadow: true}
  - {type: point, position: [-1.5, 2.5, 1.5], color: "#ffb070", intensity: 1.2,
     attenuation: {constant: 1, linear: 0.2, quadratic: 0.1}}
materials:
  floor: {diffuse: [0.8, 0.8, 0.8], texture: ../assets/textures/checker.png}
  brick: {diffuse: [0.9, 0.9, 0.9], texture: ../assets/textures/bricks.png}
  gold: {diffuse: [0.85, 0.62, 0.2], specular: [1.0, 0.85, 0.5], shininess: 48}
  jade: {diffuse: "#3aa37a", specular: [0.4, 0.4, 0.4], shininess: 32}
  casing: {diffuse: [0.08, 0.08, 0.09], specular: [0.3, 0.3, 0.3], shininess: 64}
  screen: {diffuse: [1, 1, 1], texture: "target:cctv"}      # the security camera's live image
cameras:
  security: {position: [3.3, 2.8, -2.3], target: [0.9, 0.4, 1.6], fov: 50}   # on the wall, filming the yard
targets:
  cctv: {camera: security, width: 320, height: 200}
ground: {size: 16, material: floor, texture_repeat: 4}
objects:
  - {name: wall, mesh: cube, material: brick, position: [0, 1.5, -2.6], scale: [7, 3, 0.2]}
  - {name: monitor, mesh: cube, material: casing, position: [-1.8, 1.7, -2.4], scale: [2.5, 1.65, 0.12]}
  - {name: screen, mesh: quad, material: screen, shading: unlit, position: [-1.8, 1.7, -2.33], scale: [2.3, 1.44, 1]}
  - {name: knot, mesh: ../assets/meshes/torus_knot.obj, material: gold, position: [0.8, 0.8, 0.6], scale: 1.2}
  - {name: block, mesh: cube, material: brick, position: [-1.3, 0.5, 0.9], rotation: [0, 30, 0]}
  - {name: ball, mesh: sphere, material: jade, position: [1.9, 0.45, 1.9], scale: 0.9}
