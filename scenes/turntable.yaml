# yaml-language-server: $schema=../schemas/scene.schema.json
# A turntable of the showcase: the camera orbits the objects once over four seconds (an orbit
# rig), looking at the marble ball; the sky turns behind them. Render it as a clip:
#   ggl render turntable.yaml -o turntable.mp4      (or -o frames/, -o turntable.gif)
ggl: 1
output:
  width: 640
  height: 480
  samples: 4
camera:
  fov: 45
  rig: {type: orbit, target: [0, 0.7, 0], radius: 7.6, height: 2.6, turns: 1, start: 33}
animation:
  fps: 24
  frames: 96
lights:
  - {type: ambient, color: [0.06, 0.06, 0.08]}
  - {type: directional, direction: [-1.0, -0.9, 0.25], color: [1.0, 0.95, 0.85], intensity: 0.8, shadow: true}
  - type: point
    position: [-2.2, 1.6, 1.8]
    color: "#ff9a3c"
    intensity: 2.0
    attenuation: {constant: 1.0, linear: 0.35, quadratic: 0.25}
  - type: spot
    position: [1.8, 4.5, -1.2]
    direction: [-0.25, -1, 0.2]
    inner_cone: 22
    outer_cone: 38
    exponent: 1.5
    color: [0.55, 0.75, 1.0]
    intensity: 1.6
    shadow: {softness: 2}
skybox:
  cross: ../assets/textures/skybox/sky_cross.png
  rotation: -100                   # the sun off to the right, where the directional light comes from
materials:
  floor: {diffuse: [0.8, 0.8, 0.8], specular: [0.1, 0.1, 0.1], shininess: 16, texture: ../assets/textures/checker.png}
  marble: {diffuse: [0.9, 0.9, 0.9], specular: [0.8, 0.8, 0.8], shininess: 96, texture: ../assets/textures/marble.png}
  brick: {diffuse: [0.9, 0.9, 0.9], specular: [0.05, 0.05, 0.05], shininess: 8, texture: ../assets/textures/bricks.png}
  gold: {ambient: [0.9, 0.7, 0.3], diffuse: [0.85, 0.62, 0.2], specular: [1.0, 0.85, 0.5], shininess: 48}
  jade: {diffuse: "#3aa37a", specular: [0.4, 0.4, 0.4], shininess: 32}
  lamp: {diffuse: [1.0, 0.75, 0.45], emissive: [1.0, 0.6, 0.25]}
  grid: {diffuse: [1, 1, 1], texture: ../assets/textures/uv_grid.png}
ground: {size: 42, material: floor, texture_repeat: 9}
objects:
  - {name: marble_ball, mesh: sphere, material: marble, position: [0, 0.75, 0], scale: 1.5}
  - {name: brick_block, mesh: cube, material: brick, position: [-1.9, 0.5, -1.1], rotation: [0, 25, 0]}
  - {name: knot, mesh: ../assets/meshes/torus_knot.obj, material: gold, position: [2.0, 0.9, 0.6], rotation: [20, 30, 0], scale: 1.4}
  - name: pedestal
    mesh: cylinder
    material: jade
    position: [-0.6, 0.25, 2.0]
    scale: [0.8, 0.5, 0.8]
    children:
      - {name: cone_on_top, mesh: cone, material: jade, position: [0, 1.5, 0], scale: [0.9, 2.0, 0.9], shading: phong}
  - {name: lamp_bulb, mesh: sphere, material: lamp, position: [-2.2, 1.6, 1.8], scale: 0.18, shading: unlit, cast_shadows: false}
  - {name: ring, mesh: torus, material: gold, position: [0.9, 0.15, 2.3], rotation: [0, 0, 0], scale: 0.9, shading: blinn_vertex}
  - {name: tile, mesh: quad, material: grid, position: [1.2, 1.1, -2.6], rotation: [0, -20, 0], scale: 1.6}
particles:                         # sparks from the lamp: a plain emitter with gravity
  - name: sparks
    count: 600
    seed: 3
    position: [-2.2, 1.6, 1.8]
    lifetime: 1.2
    speed: [1.2, 2.0]
    spread: 40
    gravity: 3.5
    size: 0.06
    size_end: 0.02
    color: [1.0, 0.7, 0.3]
    color_end: [1.0, 0.25, 0.05]
    fade_out: 0.4
    blend: additive
    prewarm: steady
test: {frames: [0, 48]}            # ggl test compares these frames with goldens
