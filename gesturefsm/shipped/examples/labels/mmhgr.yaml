# shared/data/mmhgr pose names -> gestures of gestures/thesis.yaml (none: no gesture should fire)
index: point
two: victory
heavy: rock
fist_moved: grab
five: open_hand
palm: open_hand
three: none
four: none
L: none
hang: none
ok: none
C: none
palm_u: none
palm_m: none
up: none
down: none
