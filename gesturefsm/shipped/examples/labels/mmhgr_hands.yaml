# shared/data/mmhgr pose names -> the poses the simulated operator shows with them
# (`--hands ../shared/data/mmhgr --hands-labels examples/labels/mmhgr_hands.yaml`).
# Unlike mmhgr.yaml (for scoring the recognizer), this says which recorded hands
# stand for each pose a person performs; ok is the thesis's pinch (the OK sign).
fist_moved: grab
five: open_hand
palm: open_hand
index: point
two: victory
heavy: rock
ok: pinch
