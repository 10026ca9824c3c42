# yaml-language-server: $schema=../schemas/scene.schema.json
# The labelled test cube (assets/textures/skybox/labels_cross.png): each face shows its axis
# and name, an arrow pointing up and a white square in its top-left corner. From the centre,
# looking at the corner where front, left and top meet: every label reads upright and
# unmirrored, front (-Z) straight ahead of the default camera. Render your own sky in its
# place to check which file is which (docs/effects.md, "Skybox").
ggl: 1
output: {width: 480, height: 360}
camera: {position: [0, 0, 0], target: [-0.55, 0.5, -1], fov: 120}
skybox:
  cross: ../assets/textures/skybox/labels_cross.png
