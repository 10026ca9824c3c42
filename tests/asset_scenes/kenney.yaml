# yaml-language-server: $schema=../../schemas/scene.schema.json
# A few Kenney hexagon-kit tiles (CC0): one palette atlas, a folder name with a space.
ggl: 1
output: {width: 400, height: 260, background: "#9cc9e8"}
camera: {position: [0, 2.6, 3.2], target: [0, 0.2, 0], fov: 40}
lights:
  - {type: ambient, color: [0.35, 0.35, 0.4]}
  - {type: directional, direction: [-0.5, -1, -0.3], color: [1, 0.95, 0.85]}
objects:
  - {name: castle, mesh: "../../../shared/assets/kenney-hexagon-kit/Models/OBJ format/building-castle.obj", position: [0, 0, 0]}
  - {name: forest, mesh: "../../../shared/assets/kenney-hexagon-kit/Models/OBJ format/grass-forest.obj", position: [1.0, 0, 0]}
  - {name: water, mesh: "../../../shared/assets/kenney-hexagon-kit/Models/OBJ format/water.obj", position: [-1.0, 0, 0]}
  - {name: mill, mesh: "../../../shared/assets/kenney-hexagon-kit/Models/OBJ format/building-mill.obj", position: [0.5, 0, 0.87]}
  - {name: hill, mesh: "../../../shared/assets/kenney-hexagon-kit/Models/OBJ format/grass-hill.obj", position: [-0.5, 0, 0.87]}
  - {name: house, mesh: "../../../shared/assets/kenney-hexagon-kit/Models/OBJ format/building-house.obj", position: [0.5, 0, -0.87]}
  - {name: grass, mesh: "../../../shared/assets/kenney-hexagon-kit/Models/OBJ format/grass.obj", position: [-0.5, 0, -0.87]}
