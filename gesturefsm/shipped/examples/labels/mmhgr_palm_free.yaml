# shared/data/mmhgr pose names -> gestures of gestures/thesis.yaml, for a learned model on
# pose_hand features (blind to the palm's orientation): an open palm is open_hand whichever
# way it faces (mmhgr's palm, palm_u and palm_m differ in nothing else); the rest as in
# mmhgr.yaml. `python bench/pose_hand.py --labels examples/labels/mmhgr_palm_free.yaml`
index: point
two: victory
heavy: rock
fist_moved: grab
five: open_hand
palm: open_hand
palm_u: open_hand
palm_m: open_hand
three: none
four: none
L: none
hang: none
ok: none
C: none
up: none
down: none
