# yaml-language-server: $schema=../../schemas/scene.schema.json
# McGuire's CornellBox-Original (public domain): negative indices, quads, CRLF, tabs, emissive light.
ggl: 1
output: {width: 256, height: 256}
camera: {position: [0, 1, 3.9], target: [0, 1, 0], fov: 38}
lights:
  - {type: ambient, color: [0.1, 0.1, 0.1]}
  - type: point
    position: [0, 1.8, 0.2]
    color: [1, 0.9, 0.75]
    attenuation: {constant: 1, linear: 0.2, quadratic: 0.2}
objects:
  - {name: box, mesh: ../../../shared/assets/cornell-box-mcguire/CornellBox-Original.obj}
