# How to change the thesis's setup: copy behaviours/thesis.yaml and edit it.
# This one picks boxes with a pinch instead of a grab, follows the right hand only
# while the left hand is held open over the sensor (a two-handed dead-man switch:
# take the left hand away and the arm holds), stops everything when the right hand
# shows "rock", and has no other modes.
version: 1
description: pinch to pick, open hand as clutch, rock as e-stop
gestures: ../../gestures/thesis.yaml
scene: ../../scenes/pick_place.yaml
settings:
  debounce_s: 0.15
  max_speed: 0.15          # slower and gentler
  clutch: left:open_hand   # the arm follows only while the left hand is open
  estop_gesture: rock      # stops every motion until `reset`
initial: live
states:
  - name: live
    on_enter: [follow_on]
    initial: free
    children:
      - free
      - name: holding
        on_enter: [attach]
        on_exit: [detach]
transitions:
  - {trigger: pinch.onset, source: live/free, dest: live/holding, guard: near(box)}
  - {trigger: pinch.offset, source: live/holding, dest: live/free}
  - {trigger: no_hand, source: live/holding, actions: ["log(hand lost while holding: holding still)"]}
