# yaml-language-server: $schema=../schemas/scene.schema.json
# Overlay (CONTRACT.md "Composition"): 2D layers drawn over the finished frame, in output pixels
# from the top-left: the logo copied pixel for pixel at scale 1, the same logo at half size in
# the bottom-right corner, a title and a frame counter whose {frame} and {time} change per frame.
#   ggl render overlay.yaml -o overlay.gif
ggl: 1
output: {width: 320, height: 240, samples: 4, background: [0.03, 0.04, 0.06]}
camera: {position: [0, 2.4, 5.5], target: [0, 0.6, 0], fov: 45}
lights:
  - {type: ambient, color: [0.06, 0.06, 0.08]}
  - {type: directional, direction: [-0.6, -1, -0.4], color: [1.0, 0.95, 0.85], intensity: 0.9}
  - {type: point, position: [1.8, 1.5, 1.5], color: "#ff9a3c", intensity: 1.2,
     attenuation: {constant: 1, linear: 0.3, quadratic: 0.3}}
materials:
  floor: {diffuse: [0.8, 0.8, 0.8], texture: ../assets/textures/checker.png}
  gold: {diffuse: [0.85, 0.62, 0.2], specular: [1.0, 0.85, 0.5], shininess: 48}
  jade: {diffuse: "#3aa37a", specular: [0.4, 0.4, 0.4], shininess: 32}
ground: {size: 12, material: floor, texture_repeat: 3}
objects:
  - {name: knot, mesh: ../assets/meshes/torus_knot.obj, material: gold, position: [0.7, 0.9, 0], scale: 1.1}
  - {name: block, mesh: cube, material: jade, position: [-1.4, 0.5, 0.3], rotation: [0, 20, 0]}
animation:
  fps: 12
  frames: 24
  tracks:
    - target: objects.knot.rotation
      keys: [[0, [0, 0, 0]], [2.0, [0, 180, 0]]]
      interpolation: linear
overlay:
  - {image: ../assets/textures/logo.png, position: [12, 12]}               # 64 x 64, copied exactly
  - {image: ../assets/textures/logo.png, position: [276, 196], scale: 0.5, opacity: 0.8}
  - {text: "ggl overlay", position: [86, 20], size: 28, color: [1, 1, 1]}
  - {text: "frame {frame:02d}  t={time}s", position: [86, 54], size: 16, color: "#ffd27a"}
  - {text: "60% opacity", position: [12, 214], size: 16, color: [1, 1, 1], opacity: 0.6}
test: {frames: [0, 23]}            # ggl test compares these frames with goldens
