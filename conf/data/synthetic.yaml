# Synthetic 21-landmark clips from the kinematic hand (src/repro/synth/). Defaults follow the
# paper: 150 frames at 30 fps; train 20 videos per gesture (80), test 2 per gesture, and a
# 50-person "real-time" split, one test per person as in the paper
# (data.synth.splits.people_gestures_per_person=4: every person on every gesture, 200 tests). Every knob of src/repro/synth/ can be overridden here, e.g.
# data.synth.difficulty=2 or data.synth.persons.amplitude.low=0.5.
