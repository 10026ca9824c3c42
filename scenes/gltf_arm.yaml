# yaml-language-server: $schema=../schemas/scene.schema.json
# A skinned, animated glTF character: the project's own jointed arm (assets/models/arm.glb,
# made by assets/make_assets.py) plays its "Wave" clip (LINEAR rotations on three joints and a
# STEP morph target on the hand), skinned on the GPU, in the studio with a shadow.
#   ggl render gltf_arm.yaml -o arm.mp4
ggl: 1
output: {width: 480, height: 480, tone_mapping: pbr_neutral}
camera: {position: [0.4, 0.7, 2.6], target: [0, 0.55, 0], fov: 40}
environment: {source: ../assets/hdr/studio.hdr, intensity: 1, background: true}
animation: {fps: 24, duration: 2}
lights:
  - {type: directional, direction: [-0.6, -1.0, -0.5], intensity: 3.14, shadow: true}
materials:
  floor: {base_color: [0.3, 0.3, 0.32], roughness: 0.8}
ground: {size: 6, material: floor, shading: pbr}
objects:
  - {name: arm, mesh: ../assets/models/arm.glb, clip: Wave}
test: {frames: [0, 12, 30]}
