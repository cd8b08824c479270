# The thesis's pick-and-place task (7.1.5), headless: a simulated operator brings
# the tool to the box, grabs, carries it to its goal region and lets go.
version: 1
description: pick box_a and place it in its goal region
scene: ../scenes/pick_place.yaml
behaviour: ../behaviours/thesis.yaml
recognizer: deterministic
operator:
  skill: default
  seed: 0
  script:
    - {reach: box_a}
    - {pose: grab, seconds: 0.4, until: held}
    - {reach: [0.55, -0.05, 0.12]}
    - {reach: goal:box_a}
    - {pose: open_hand, seconds: 0.5, until: released}
    - {reach: [0.5, 0.2, 0.15]}
criteria:
  - {box_in_goal: box_a}
  - no_collision
  - no_safety_stop
  - {within: 60}
time_limit: 90
