# DRAFT (issue 15, not yet composable): real hand-landmark sequences from .pose files.
#   repro run data=pose data.path=DIR_OR_FILE
# Needs, in the shell (the lead's wiring): `pose` in config.DataSource, the keys below in
# config.DataConfig, and in datasets.load_landmarks for source=pose:
#   repro.data.pose.read_pose(cfg.path, hand=cfg.hand, languages=cfg.languages,
#       letters=cfg.gestures, min_valid_frames=cfg.min_valid_frames,
#       skip_missing_hand=cfg.skip_missing_hand)
# then the table import's language-disjoint split (person_id = sign language) and validation.
# Until then: repro.data.pose.write_pose_table(DIR, OUT.csv.gz, letters=[...]) and
#   repro run data=landmarks data.path=OUT.csv.gz data.gestures=[...] data.min_valid_frames=6
# The fingerspelling lexicon (`make real-hands`):
#   .cache/realhands/spoken_to_signed/assets/fingerspelling_lexicon
source: pose
path: ???
hand: right            # right | left (Irish, ise, signs with the left hand)
languages: null        # null = all; e.g. [ase, gsg, lls]
skip_missing_hand: true
# Letters present in 15 of the 18 right-handed languages; J and Z are the ones with motion.
gestures: [A, B, C, J, Y, Z]
min_valid_frames: 6    # the shortest lexicon clip has 6 frames
fps: 25.0              # the clips' own fps are kept in the metadata (25 or 29.97)
test_person_fraction: 0.25
