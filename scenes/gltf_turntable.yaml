# yaml-language-server: $schema=../schemas/scene.schema.json
# A product turntable of a glTF model: the project's bottle (assets/models/bottle.glb: a
# green dielectric body, a label with an embedded texture, a knurled metal cap with a normal
# map) on a floor, the camera orbiting it once in four seconds.
#   ggl render gltf_turntable.yaml -o bottle.mp4
ggl: 1
output: {width: 480, height: 480, tone_mapping: pbr_neutral}
camera:
  fov: 30
  rig: {type: orbit, target: [0, 0.14, 0], radius: 0.9, height: 0.32, turns: 1, start: 0}
environment: {source: ../assets/hdr/studio.hdr, intensity: 1.2, background: true}
animation: {fps: 24, frames: 96}
lights:
  - {type: directional, direction: [-0.5, -1.0, -0.7], intensity: 3.14, shadow: true}
materials:
  floor: {base_color: [0.35, 0.35, 0.37], roughness: 0.6}
ground: {size: 3, material: floor, shading: pbr}
objects:
  - {name: bottle, mesh: ../assets/models/bottle.glb}
test: {frames: [0, 30]}
