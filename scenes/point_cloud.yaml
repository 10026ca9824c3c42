# yaml-language-server: $schema=../schemas/scene.schema.json
# A point cloud as a scanner makes it: assets/models/scan.ply (160,000 points with normals and
# colours, no faces) drawn as round points of point_size pixels, lit because it has normals.
ggl: 1
output: {width: 640, height: 400}
camera: {position: [0.75, 0.6, 1.0], target: [0, 0.06, 0], fov: 40}
lights:
  - {type: ambient, intensity: 0.25}
  - {type: directional, direction: [-0.4, -1.0, -0.3], intensity: 0.9}
objects:
  - {name: scan, mesh: ../assets/models/scan.ply, point_size: 3}
