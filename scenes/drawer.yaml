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
  home: [0.5, 0.0, 0.25]
mapping:
  workspace: table
