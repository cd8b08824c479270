# The button task with a learned `pin`: a dynamic model spots it in the stream in
# place of the gesture file's pin detector. The model ships with gesturefsm
# (models/dynamic_synthetic, 1 MB), so this runs by name at once; it was made so,
# and a model of your own at ../models/dynamic_synthetic comes first:
#   gesturefsm record --out data/synthetic --user u1 --seed 1   (and u2 --seed 2, u3 --seed 3)
#   gesturefsm train dynamic --data data/synthetic --labels examples/labels/synthetic_dynamic.yaml \
#       --cut motion --out models/dynamic_synthetic
#   gesturefsm run examples/button_learned_pin.yaml
version: 1
description: click the middle button once, the pin spotted by a trained dynamic model
scene: ../scenes/button.yaml
behaviour: ../behaviours/thesis.yaml
recognizer: {dynamic: ../models/dynamic_synthetic}
operator:
  skill: default
  seed: 0
  script:
    - {reach: button_2}
    - {gesture: pin}
    - {pose: open_hand, seconds: 0.8}
    - {reach: [0.5, 0.0, 0.2]}
criteria:
  - {clicks: {button: button_2, count: 1}}
  - {clicks: {button: button_1, count: 0}}
  - no_collision
  - no_safety_stop
  - {within: 45}
time_limit: 60
