# yaml-language-server: $schema=../schemas/scene.schema.json
# Material grid, like the Khronos MetalRoughSpheres: metallic grows upward (0 to 1), roughness
# to the right (0 to 1); shading: pbr under the procedural studio (assets/hdr/studio.hdr, made by
# assets/make_assets.py), drawn as the background too, tone mapped with Khronos PBR Neutral.
ggl: 1
output: {width: 720, height: 600, samples: 4, background: [0.05, 0.05, 0.05], tone_mapping: pbr_neutral}
camera: {position: [0, 0, 13], target: [0, 0, 0], fov: 36}
environment: {source: ../assets/hdr/studio.hdr, intensity: 1.0, rotation: 0, background: true}
materials:
  m0r0: {base_color: [0.9, 0.62, 0.36], metallic: 0.0, roughness: 0.0}
  m0r1: {base_color: [0.9, 0.62, 0.36], metallic: 0.0, roughness: 0.2}
  m0r2: {base_color: [0.9, 0.62, 0.36], metallic: 0.0, roughness: 0.4}
  m0r3: {base_color: [0.9, 0.62, 0.36], metallic: 0.0, roughness: 0.6}
  m0r4: {base_color: [0.9, 0.62, 0.36], metallic: 0.0, roughness: 0.8}
  m0r5: {base_color: [0.9, 0.62, 0.36], metallic: 0.0, roughness: 1.0}
  m1r0: {base_color: [0.9, 0.62, 0.36], metallic: 0.25, roughness: 0.0}
  m1r1: {base_color: [0.9, 0.62, 0.36], metallic: 0.25, roughness: 0.2}
  m1r2: {base_color: [0.9, 0.62, 0.36], metallic: 0.25, roughness: 0.4}
  m1r3: {base_color: [0.9, 0.62, 0.36], metallic: 0.25, roughness: 0.6}
  m1r4: {base_color: [0.9, 0.62, 0.36], metallic: 0.25, roughness: 0.8}
  m1r5: {base_color: [0.9, 0.62, 0.36], metallic: 0.25, roughness: 1.0}
  m2r0: {base_color: [0.9, 0.62, 0.36], metallic: 0.5, roughness: 0.0}
  m2r1: {base_color: [0.9, 0.62, 0.36], metallic: 0.5, roughness: 0.2}
  m2r2: {base_color: [0.9, 0.62, 0.36], metallic: 0.5, roughness: 0.4}
  m2r3: {base_color: [0.9, 0.62, 0.36], metallic: 0.5, roughness: 0.6}
  m2r4: {base_color: [0.9, 0.62, 0.36], metallic: 0.5, roughness: 0.8}
  m2r5: {base_color: [0.9, 0.62, 0.36], metallic: 0.5, roughness: 1.0}
  m3r0: {base_color: [0.9, 0.62, 0.36], metallic: 0.75, roughness: 0.0}
  m3r1: {base_color: [0.9, 0.62, 0.36], metallic: 0.75, roughness: 0.2}
  m3r2: {base_color: [0.9, 0.62, 0.36], metallic: 0.75, roughness: 0.4}
  m3r3: {base_color: [0.9, 0.62, 0.36], metallic: 0.75, roughness: 0.6}
  m3r4: {base_color: [0.9, 0.62, 0.36], metallic: 0.75, roughness: 0.8}
  m3r5: {base_color: [0.9, 0.62, 0.36], metallic: 0.75, roughness: 1.0}
  m4r0: {base_color: [0.9, 0.62, 0.36], metallic: 1.0, roughness: 0.0}
  m4r1: {base_color: [0.9, 0.62, 0.36], metallic: 1.0, roughness: 0.2}
  m4r2: {base_color: [0.9, 0.62, 0.36], metallic: 1.0, roughness: 0.4}
  m4r3: {base_color: [0.9, 0.62, 0.36], metallic: 1.0, roughness: 0.6}
  m4r4: {base_color: [0.9, 0.62, 0.36], metallic: 1.0, roughness: 0.8}
  m4r5: {base_color: [0.9, 0.62, 0.36], metallic: 1.0, roughness: 1.0}
objects:
  - {name: m0r0, mesh: sphere, material: m0r0, shading: pbr, position: [-3.125, -2.5, 0], scale: 1.1}
  - {name: m0r1, mesh: sphere, material: m0r1, shading: pbr, position: [-1.875, -2.5, 0], scale: 1.1}
  - {name: m0r2, mesh: sphere, material: m0r2, shading: pbr, position: [-0.625, -2.5, 0], scale: 1.1}
  - {name: m0r3, mesh: sphere, material: m0r3, shading: pbr, position: [0.625, -2.5, 0], scale: 1.1}
  - {name: m0r4, mesh: sphere, material: m0r4, shading: pbr, position: [1.875, -2.5, 0], scale: 1.1}
  - {name: m0r5, mesh: sphere, material: m0r5, shading: pbr, position: [3.125, -2.5, 0], scale: 1.1}
  - {name: m1r0, mesh: sphere, material: m1r0, shading: pbr, position: [-3.125, -1.25, 0], scale: 1.1}
  - {name: m1r1, mesh: sphere, material: m1r1, shading: pbr, position: [-1.875, -1.25, 0], scale: 1.1}
  - {name: m1r2, mesh: sphere, material: m1r2, shading: pbr, position: [-0.625, -1.25, 0], scale: 1.1}
  - {name: m1r3, mesh: sphere, material: m1r3, shading: pbr, position: [0.625, -1.25, 0], scale: 1.1}
  - {name: m1r4, mesh: sphere, material: m1r4, shading: pbr, position: [1.875, -1.25, 0], scale: 1.1}
  - {name: m1r5, mesh: sphere, material: m1r5, shading: pbr, position: [3.125, -1.25, 0], scale: 1.1}
  - {name: m2r0, mesh: sphere, material: m2r0, shading: pbr, position: [-3.125, 0, 0], scale: 1.1}
  - {name: m2r1, mesh: sphere, material: m2r1, shading: pbr, position: [-1.875, 0, 0], scale: 1.1}
  - {name: m2r2, mesh: sphere, material: m2r2, shading: pbr, position: [-0.625, 0, 0], scale: 1.1}
  - {name: m2r3, mesh: sphere, material: m2r3, shading: pbr, position: [0.625, 0, 0], scale: 1.1}
  - {name: m2r4, mesh: sphere, material: m2r4, shading: pbr, position: [1.875, 0, 0], scale: 1.1}
  - {name: m2r5, mesh: sphere, material: m2r5, shading: pbr, position: [3.125, 0, 0], scale: 1.1}
  - {name: m3r0, mesh: sphere, material: m3r0, shading: pbr, position: [-3.125, 1.25, 0], scale: 1.1}
  - {name: m3r1, mesh: sphere, material: m3r1, shading: pbr, position: [-1.875, 1.25, 0], scale: 1.1}
  - {name: m3r2, mesh: sphere, material: m3r2, shading: pbr, position: [-0.625, 1.25, 0], scale: 1.1}
  - {name: m3r3, mesh: sphere, material: m3r3, shading: pbr, position: [0.625, 1.25, 0], scale: 1.1}
  - {name: m3r4, mesh: sphere, material: m3r4, shading: pbr, position: [1.875, 1.25, 0], scale: 1.1}
  - {name: m3r5, mesh: sphere, material: m3r5, shading: pbr, position: [3.125, 1.25, 0], scale: 1.1}
  - {name: m4r0, mesh: sphere, material: m4r0, shading: pbr, position: [-3.125, 2.5, 0], scale: 1.1}
  - {name: m4r1, mesh: sphere, material: m4r1, shading: pbr, position: [-1.875, 2.5, 0], scale: 1.1}
  - {name: m4r2, mesh: sphere, material: m4r2, shading: pbr, position: [-0.625, 2.5, 0], scale: 1.1}
  - {name: m4r3, mesh: sphere, material: m4r3, shading: pbr, position: [0.625, 2.5, 0], scale: 1.1}
  - {name: m4r4, mesh: sphere, material: m4r4, shading: pbr, position: [1.875, 2.5, 0], scale: 1.1}
  - {name: m4r5, mesh: sphere, material: m4r5, shading: pbr, position: [3.125, 2.5, 0], scale: 1.1}
