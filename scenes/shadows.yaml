# yaml-language-server: $schema=../schemas/scene.schema.json
# Shadows from every light type that casts them: a low sun (directional, soft edges), a spot
# light from the left and a warm point light inside an unlit bulb that casts none; objects that
# touch the ground, one that floats, a thin pillar, a torus knot that shades itself, and a
# sphere that casts but receives nothing.
ggl: 1
output: {width: 480, height: 360, samples: 4, background: "#1b2230"}
camera: {position: [4.6, 3.6, 6.2], target: [0, 0.6, 0], fov: 45}
lights:
  - {type: ambient, color: [0.07, 0.07, 0.09]}
  - type: directional
    direction: [-0.55, -1.0, 0.45]
    color: [1.0, 0.93, 0.8]
    intensity: 0.75
    ambient: [0.03, 0.03, 0.03]
    shadow: {softness: 2}
  - type: spot
    position: [-4.0, 4.5, 2.5]
    direction: [0.75, -1.0, -0.45]
    inner_cone: 30
    outer_cone: 48
    color: [0.55, 0.72, 1.0]
    intensity: 0.7
    shadow: {resolution: 1024, softness: 1.5}
  - type: point
    position: [2.4, 1.1, 1.4]
    color: "#ff9a3c"
    intensity: 1.4
    attenuation: {constant: 1.0, linear: 0.3, quadratic: 0.2}
    shadow: true
materials:
  floor: {diffuse: [0.78, 0.76, 0.72], specular: [0.05, 0.05, 0.05], shininess: 16}
  clay: {diffuse: [0.85, 0.35, 0.25], specular: [0.25, 0.25, 0.25], shininess: 32}
  jade: {diffuse: "#3aa37a", specular: [0.4, 0.4, 0.4], shininess: 48}
  gold: {ambient: [0.9, 0.7, 0.3], diffuse: [0.85, 0.62, 0.2], specular: [1.0, 0.85, 0.5], shininess: 48}
  stone: {diffuse: [0.75, 0.75, 0.72], specular: [0.1, 0.1, 0.1], shininess: 8}
  lamp: {diffuse: [1.0, 0.75, 0.45], emissive: [1.0, 0.6, 0.25]}
ground: {size: 14, material: floor}
objects:
  - {name: block, mesh: cube, material: clay, position: [0, 0.6, 0], rotation: [0, 30, 0], scale: 1.2}
  - {name: cap, mesh: cube, material: stone, position: [0, 1.45, 0], rotation: [0, 10, 0], scale: 0.5}
  - {name: ball, mesh: sphere, material: jade, position: [-1.9, 0.6, 1.1], scale: 1.2}
  - {name: pillar, mesh: cylinder, material: stone, position: [-1.2, 1.1, -1.6], scale: [0.35, 2.2, 0.35]}
  - {name: knot, mesh: ../assets/meshes/torus_knot.obj, material: gold, position: [2.2, 0.85, -0.9], rotation: [20, 30, 0], scale: 1.3}
  - {name: floater, mesh: sphere, material: jade, position: [0.4, 1.0, 2.4], scale: 0.5, shading: phong_vertex}
  - {name: aloof, mesh: sphere, material: clay, position: [-0.3, 0.35, -2.9], scale: 0.7, receive_shadows: false}
  - {name: bulb, mesh: sphere, material: lamp, position: [2.4, 1.1, 1.4], scale: 0.15, shading: unlit, cast_shadows: false}
