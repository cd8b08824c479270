# All three tasks in one scene: boxes on the left, buttons in front, the drawer ahead.
version: 1
description: pick/place, drawer and buttons together
table: {center: [0.6, 0.0, -0.02], size: [0.8, 1.2, 0.04]}
boxes:
  - name: box_a
    position: [0.55, -0.22, 0.025]
    goal: {center: [0.55, 0.25, 0.025], size: [0.12, 0.12, 0.10]}
drawers:
  - name: drawer
    position: [0.80, 0.05, 0.0]
    size: [0.30, 0.30, 0.30]
    axis: -x
    travel: 0.20
buttons:
  - {name: button_1, position: [0.45, -0.05, 0.0]}
  - {name: button_2, position: [0.45, 0.10, 0.0]}
poses:
  home: [0.5, 0.0, 0.15]
mapping:
  workspace: table
