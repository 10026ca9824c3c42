# yaml-language-server: $schema=../schemas/scene.schema.json
# shading: pbr in a studio: a gold ball and a rough red plastic one on a brick floor with a
# normal map, lit by the procedural studio HDR (also the background) and one directional
# light of intensity pi (a pbr surface under intensity 1 shows 1/pi of a blinn one), tone
# mapped with Khronos PBR Neutral. The example of docs/pbr.md.
ggl: 1
output: {width: 640, height: 400, tone_mapping: pbr_neutral, exposure: 0}
camera: {position: [0, 1.4, 4.2], target: [0, 0.45, 0], fov: 45}
environment: {source: ../assets/hdr/studio.hdr, intensity: 1, rotation: 160, background: true}
lights:
  - {type: directional, direction: [-1, -1.5, -0.8], intensity: 3.14}
materials:
  gold: {base_color: [1.0, 0.71, 0.29], metallic: 1, roughness: 0.25}
  plastic: {base_color: [0.7, 0.08, 0.05], roughness: 0.45}
  floor: {texture: ../assets/textures/bricks.png, roughness: 0.85,
          normal_texture: ../assets/textures/bricks_normal.png}
objects:
  - {name: gold, mesh: sphere, material: gold, shading: pbr, position: [-0.6, 0.5, 0]}
  - {name: plastic, mesh: sphere, material: plastic, shading: pbr, position: [0.65, 0.5, -0.4]}
ground: {size: 8, material: floor, shading: pbr, texture_repeat: 4}
