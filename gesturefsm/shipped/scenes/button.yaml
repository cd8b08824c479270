# Buttons (thesis 7.1.5): a housing that does not move and a cap that clicks down
# under the tool and springs back.
version: 1
description: three buttons on the table
table: {center: [0.6, 0.0, -0.02], size: [0.8, 1.2, 0.04]}
buttons:
  - {name: button_1, position: [0.55, -0.15, 0.0]}
  - {name: button_2, position: [0.55, 0.00, 0.0]}
  - {name: button_3, position: [0.55, 0.15, 0.0]}
poses:
  home: [0.5, 0.0, 0.15]
mapping:
  workspace: table
