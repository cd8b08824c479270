# The thesis's deterministic gestures (ch. 6.2-6.3, with the errata of
# shared/thesis/README.md), declared instead of coded.
#
# A static gesture is on while all its conditions hold; each condition is a
# hysteresis latch: it turns on at `on` and off only past `off`.
#   open / closed: fingers, from oc.<finger> (0 closed .. 1 open)
#   touch / apart: fingertip pairs, from distn.<pair> (distance / hand size)
#   when:          any feature (`gesturefsm features --names`), above or below
# The order of `static` is the priority when several gestures are on.
#
# min_confidence, open.thumb, open.pinky and thumbs_up's `when` were chosen on real
# hands (shared/data/mmhgr, 18 users) by `python bench/rules_louo.py`:
# coordinate descent towards accuracy with examples/labels/mmhgr.yaml, open palms
# read as open_hand, fists as grab, no grab or point on poses that mean nothing,
# refusing any change that makes a synthetic pose worse. Left out in turn, a user
# the procedure did not see gets 82.2% on average (the author's thresholds: 72.6%).
version: 1
description: thesis gesture set
min_confidence: 0.1          # a hand below counts as "unknown" (the author's 0.3 left 9% of real frames unjudged)
hold_events: [0.5, 1.0, 2.0] # seconds after onset at which "hold" events fire

latches:
  open:                      # the author's thresholds, thumb first, but thumb and pinky chosen on real hands
    thumb:  {on: 0.86, off: 0.77}
    index:  {on: 0.8,  off: 0.6}
    middle: {on: 0.8,  off: 0.6}
    ring:   {on: 0.8,  off: 0.6}
    pinky:  {on: 0.82, off: 0.62}
  touch:                     # ~22 mm on / ~30 mm off for an average hand (errata, eq. 5.9)
    default: {on: 0.17, off: 0.23}
    ring_pinky: {on: 0.22, off: 0.28}   # the short pinky's tip sits behind the ring's

static:
  - name: italian            # all adjacent fingertips touching (eq. 6.21)
    touch: [thumb_index, index_middle, middle_ring, ring_pinky]
  - name: spock              # eq. 6.15
    touch: [index_middle, ring_pinky]
    apart: [middle_ring]
    open: [index, middle, ring, pinky]
  - name: respectful         # eq. 6.13
    touch: [index_middle, middle_ring]
    open: [index, middle, ring]
    closed: [thumb, pinky]
  - name: pinch              # OK sign, as the thesis ended up (eq. 6.9)
    touch: [thumb_index]
    open: [middle, ring, pinky]
  - name: rock               # eq. 6.17
    apart: [index_pinky]
    open: [index, pinky]
    closed: [middle, ring]
  - name: victory            # eq. 6.19, ring finger per the errata
    apart: [index_middle]
    open: [index, middle]
    closed: [thumb, ring, pinky]   # thumb closed (ours): else "three" reads as victory
  - name: thumbs_up
    open: [thumb]
    closed: [index, middle, ring, pinky]
    when:
      - {feature: dir.thumb.distal.y, above: 0.8, off: 0.6}   # the thumb points up
  - name: point              # eq. 6.11
    open: [index]
    closed: [thumb, middle, ring, pinky]   # thumb closed (ours): else an "L" reads as point
  - name: grab               # eq. 6.7
    closed: [thumb, index, middle, ring, pinky]
  - name: open_hand
    open: [thumb, index, middle, ring, pinky]
    when:                    # palm towards the sensor, as the thesis advises (6.3.1)
      - {feature: normal.y, below: -0.6, off: -0.4}

dynamic:
  - {name: swipe_left,    kind: swipe, axis: -x}
  - {name: swipe_right,   kind: swipe, axis: x}
  - {name: swipe_up,      kind: swipe, axis: y}
  - {name: swipe_down,    kind: swipe, axis: -y}
  - {name: swipe_forward, kind: swipe, axis: -z}
  - {name: swipe_back,    kind: swipe, axis: z}
  - {name: touch,         kind: touch, pose: point}
  - {name: pin,           kind: pin, pose: point}
  - {name: circle_cw,     kind: circle, direction: cw, pose: point, refractory: 1.0}
  - {name: circle_ccw,    kind: circle, direction: ccw, pose: point, refractory: 1.0}

values:
  - name: pinch_value        # eq. 6.1: thumb-index distance -> 0..1
    feature: dist.thumb_index
    min: 0.0
    max: 0.10
    adapt: true
