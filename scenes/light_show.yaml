# yaml-language-server: $schema=../schemas/scene.schema.json
# Animated lights: a spot light sweeps across the stage (a smooth track on its direction), its
# colour steps from white through amber to blue, a red point light circles the statue on a
# linear track, and the key light's intensity pulses.
#   ggl render light_show.yaml -o light_show.gif
ggl: 1
output: {width: 640, height: 400, samples: 4, background: [0.02, 0.02, 0.03]}
camera: {position: [0, 3.2, 7.5], target: [0, 0.8, 0], fov: 45}
lights:
  - {type: ambient, color: [0.04, 0.04, 0.05]}
  - name: key
    type: directional
    direction: [-0.3, -1, -0.6]
    intensity: 0.3
  - name: sweep
    type: spot
    position: [0, 6, 1]
    direction: [-0.5, -1, 0]
    inner_cone: 16
    outer_cone: 26
    intensity: 2.5
    shadow: true
  - name: orbiter
    type: point
    position: [2, 1.2, 0]
    color: [1.0, 0.25, 0.2]
    intensity: 1.5
    attenuation: {constant: 1, linear: 0.3, quadratic: 0.3}
materials:
  stage: {diffuse: [0.6, 0.6, 0.62], specular: [0.2, 0.2, 0.2], shininess: 24}
  marble: {diffuse: [0.9, 0.9, 0.9], specular: [0.8, 0.8, 0.8], shininess: 96, texture: ../assets/textures/marble.png}
  gold: {diffuse: [0.85, 0.62, 0.2], specular: [1.0, 0.85, 0.5], shininess: 64}
ground: {size: 16, material: stage}
objects:
  - {name: statue, mesh: ../assets/meshes/torus_knot.obj, material: gold, position: [0, 1.3, 0], scale: 1.4}
  - {name: left_ball, mesh: sphere, material: marble, position: [-2.6, 0.6, 0.4], scale: 1.2}
  - {name: right_block, mesh: cube, material: marble, position: [2.6, 0.5, -0.4], rotation: [0, 30, 0]}
animation:
  fps: 24
  frames: 72
  tracks:
    - target: lights.sweep.direction
      keys: [[0, [-0.5, -1, 0]], [1.5, [0.5, -1, 0.1]], [3.0, [-0.5, -1, 0]]]
      interpolation: smooth
    - target: lights.sweep.color
      keys: [[0, [1, 1, 1]], [1.0, "#ffb347"], [2.0, [0.4, 0.6, 1.0]]]
      interpolation: step
    - target: lights.orbiter.position
      keys: [[0, [2, 1.2, 0]], [0.75, [0, 1.2, -2]], [1.5, [-2, 1.2, 0]], [2.25, [0, 1.2, 2]], [3.0, [2, 1.2, 0]]]
      interpolation: smooth
    - target: lights.key.intensity
      keys: [[0, 0.3], [1.5, 0.05], [3.0, 0.3]]
      interpolation: smooth
test: {frames: [0, 36]}            # ggl test compares these frames with goldens
