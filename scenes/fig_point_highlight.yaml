# yaml-language-server: $schema=../schemas/scene.schema.json
# Thesis figure: the specular highlight of a point light on a sphere.
ggl: 1
output: {width: 480, height: 360, background: [0, 0, 0]}
camera: {position: [0, 0, 3], target: [0, 0, 0], fov: 40}
lights:
  - {type: ambient, color: [0.04, 0.04, 0.06]}
  - type: point
    position: [1.2, 1.4, 1.6]
    color: [1.0, 0.95, 0.85]
    intensity: 1.6
    attenuation: {constant: 1.0, linear: 0.09, quadratic: 0.032}
materials:
  glossy: {diffuse: [0.1, 0.25, 0.7], specular: [1, 1, 1], shininess: 64}
objects:
  - {name: ball, mesh: sphere, material: glossy, scale: 1.6}
