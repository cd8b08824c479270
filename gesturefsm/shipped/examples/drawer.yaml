# The thesis's drawer task (7.1.5): grab the middle socket's handle, pull it open in
# strict one-axis mode, push it closed again, let go.
version: 1
description: open the middle drawer at least 15 cm, then close it
scene: ../scenes/drawer.yaml
behaviour: ../behaviours/thesis.yaml
operator:
  skill: default
  seed: 0
  script:
    - {reach: drawer, socket: 1}
    - {pose: grab, seconds: 0.4, until: held}
    - {reach: drawer, socket: 1, pull: 0.17, along: [-1, 0, 0]}
    - {wait: 0.3}
    - {reach: drawer, socket: 1, pull: 0.0, along: [-1, 0, 0]}
    - {pose: open_hand, seconds: 0.5, until: released}
    - {reach: [0.64, 0.0, 0.2]}
criteria:
  - {socket_opened: {drawer: drawer, socket: 1, min: 0.15}}
  - {socket_closed: {drawer: drawer, socket: 1}}
  - no_collision
  - no_safety_stop
  - {within: 60}
time_limit: 90
