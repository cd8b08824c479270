# The thesis's button task (7.1.5): bring the tool over the middle button and tap
# it with the pin gesture (palm still, index finger down like a piano key).
version: 1
description: click the middle button once
scene: ../scenes/button.yaml
behaviour: ../behaviours/thesis.yaml
operator:
  skill: default
  seed: 0
  script:
    - {reach: button_2}
    - {gesture: pin}
    - {pose: open_hand, seconds: 0.8}   # (pointing on for 2 s would switch the mode)
    - {reach: [0.5, 0.0, 0.2]}
criteria:
  - {clicks: {button: button_2, count: 1}}
  - {clicks: {button: button_1, count: 0}}
  - no_collision
  - no_safety_stop
  - {within: 45}
time_limit: 60
