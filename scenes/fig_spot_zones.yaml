# yaml-language-server: $schema=../schemas/scene.schema.json
# Thesis figure: a spot light on the ground with its three zones: full inside the inner cone,
# a falloff ring between the cones, dark outside the outer cone.
ggl: 1
output: {width: 480, height: 360}
camera: {position: [0, 7, 5], target: [0, 0, 0], fov: 45}
lights:
  - {type: ambient, color: [0.03, 0.03, 0.03]}
  - type: spot
    position: [0, 4, 0]
    direction: [0, -1, 0]
    inner_cone: 40
    outer_cone: 70
    exponent: 1.0
    color: [1, 0.95, 0.8]
materials:
  floor: {diffuse: [0.8, 0.8, 0.8]}
ground: {size: 12, material: floor}
objects: []
