# Drawer (thesis 7.1.5): a shell that does not move and three sockets that slide
# out towards the robot (-x), each up to `travel` metres.
version: 1
description: a chest of three drawers facing the robot
table: {center: [0.6, 0.0, -0.02], size: [0.8, 1.2, 0.04]}
drawers:
  - name: drawer
    position: [0.78, 0.0, 0.0]
    size: [0.30, 0.30, 0.30]
    axis: -x
    sockets: 3
    travel: 0.20
    zone: 0.04
poses:
  home: [0.64, 0.0, 0.15]
mapping:
  workspace: front
  workspaces:
    front:                     # like the table workspace, but the tool points at the drawer (+x)
      matrix: [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]
      start: [0.55, 0.0, -0.05]
      box: {start: [0.58, -0.3, 0.03], size: [0.22, 0.6, 0.3]}   # where the tool can point ahead
      orientation: [0, 0.7071068, 0, 0.7071068]
