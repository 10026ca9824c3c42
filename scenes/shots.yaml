# yaml-language-server: $schema=../schemas/scene.schema.json
# Shots: two shots played as one 48-frame clip at 24 fps. Shot 1 ("studio") is this scene seen
# from its named camera "orbit" (an orbit rig: a quarter turn over the shot) while the knot
# spins; shot 2 ("garden") is shots_garden.yaml with its own camera. Both show the same model,
# the torus knot: it is uploaded once and stays resident across the cut, while what only the
# studio uses (the marble ball and its texture, the pedestal) is released before the garden
# renders (--stats lists uploads, reuses and releases per shot).
#   ggl render shots.yaml -o shots.mp4 --stats       (or -o frames/; a still: --shot garden -o g.png)
ggl: 1
output: {width: 320, height: 180, samples: 4, background: [0.03, 0.03, 0.05]}
camera: {position: [0, 2.2, 6], target: [0, 0.9, 0], fov: 40}
cameras:
  orbit: {fov: 38, rig: {type: orbit, target: [0, 0.9, 0], radius: 5.2, height: 1.4, turns: 0.25, start: 20}}
animation:
  fps: 24
  tracks:                              # at each shot's own time (this scene's shots only)
    - {target: objects.knot.rotation, keys: [[0, [20, 0, 0]], [1.0, [20, 120, 0]]]}
lights:
  - {type: ambient, color: [0.05, 0.05, 0.07]}
  - {type: directional, direction: [-0.6, -1, -0.4], color: [1.0, 0.95, 0.85], intensity: 0.9, shadow: true}
  - {type: point, position: [-2, 2, 2], color: "#ff9a3c", intensity: 1.2, attenuation: {constant: 1, linear: 0.3, quadratic: 0.2}}
materials:
  stage: {diffuse: [0.55, 0.55, 0.6], specular: [0.1, 0.1, 0.1], shininess: 16, texture: ../assets/textures/checker.png}
  gold: {ambient: [0.9, 0.7, 0.3], diffuse: [0.85, 0.62, 0.2], specular: [1.0, 0.85, 0.5], shininess: 48}
  marble: {diffuse: [0.9, 0.9, 0.9], specular: [0.8, 0.8, 0.8], shininess: 96, texture: ../assets/textures/marble.png}
  jade: {diffuse: "#3aa37a", specular: [0.4, 0.4, 0.4], shininess: 32}
ground: {size: 14, material: stage, texture_repeat: 4}
objects:
  - {name: pedestal, mesh: cylinder, material: jade, position: [0, 0.2, 0], scale: [1.4, 0.4, 1.4]}
  - {name: knot, mesh: ../assets/meshes/torus_knot.obj, material: gold, position: [0, 1.25, 0], rotation: [20, 0, 0], scale: 1.2}
  - {name: ball, mesh: sphere, material: marble, position: [-1.9, 0.5, -0.6]}
shots:
  - {name: studio, camera: orbit, frames: 24}
  - {name: garden, scene: shots_garden.yaml, duration: 1.0}
test: {frames: [0, 36]}                # ggl test compares these frames with goldens
