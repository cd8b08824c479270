# Train a dynamic model on `gesturefsm record` output: its static-pose recordings are not
# dynamic gestures, so they map to none (dropped); the dynamic ones keep their names.
open_hand: none
grab: none
pinch: none
point: none
respectful: none
spock: none
rock: none
victory: none
italian: none
thumbs_up: none
one: none
two: none
three: none
four: none
five: none
