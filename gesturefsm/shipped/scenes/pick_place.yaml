# Pick and place (thesis 7.1.5): move each box into its goal region.
# Base frame of the iiwa, metres; the table top is z = 0.
version: 1
description: two boxes and their goal regions
table: {center: [0.6, 0.0, -0.02], size: [0.8, 1.2, 0.04]}
boxes:
  - name: box_a
    size: [0.05, 0.05, 0.05]
    position: [0.55, -0.20, 0.025]
    zone: 0.03
    goal: {center: [0.55, 0.20, 0.025], size: [0.12, 0.12, 0.10]}
  - name: box_b
    size: [0.05, 0.05, 0.05]
    position: [0.45, -0.10, 0.025]
    zone: 0.03
    goal: {center: [0.45, 0.25, 0.025], size: [0.12, 0.12, 0.10]}
poses:
  home: [0.5, 0.0, 0.15]
mapping:
  workspace: table
  scale: 1.0
  fixed_orientation: true
