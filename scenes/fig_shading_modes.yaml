# yaml-language-server: $schema=../schemas/scene.schema.json
# Thesis figure: the four lit shading modes side by side on coarse spheres
# (left to right: blinn, phong, blinn_vertex, phong_vertex).
ggl: 1
output: {width: 640, height: 220, background: [0.05, 0.05, 0.07]}
camera: {type: orthographic, position: [0, 0, 10], ortho_height: 2.4}
lights:
  - {type: ambient, color: [0.05, 0.05, 0.05]}
  - {type: point, position: [-2, 3, 4], color: [1, 1, 1]}
materials:
  plastic: {diffuse: [0.7, 0.2, 0.15], specular: [1, 1, 1], shininess: 24}
objects:
  - {name: blinn, mesh: lowpoly_sphere, material: plastic, shading: blinn, position: [-2.4, 0, 0], scale: 1.5}
  - {name: phong, mesh: lowpoly_sphere, material: plastic, shading: phong, position: [-0.8, 0, 0], scale: 1.5}
  - {name: blinn_vertex, mesh: lowpoly_sphere, material: plastic, shading: blinn_vertex, position: [0.8, 0, 0], scale: 1.5}
  - {name: phong_vertex, mesh: lowpoly_sphere, material: plastic, shading: phong_vertex, position: [2.4, 0, 0], scale: 1.5}
