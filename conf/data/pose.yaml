# Real hand-landmark sequences from .pose files (MediaPipe Holistic, read with pose-format):
#   repro run data=pose data.path=DIR_OR_FILE
# e.g. the fingerspelling lexicon that `make real-hands` fetches (docs/real_hands.md):
#   data.path=.cache/realhands/spoken_to_signed/assets/fingerspelling_lexicon
# Gesture = letter (index.csv), person = sign language (the lexicon names no signer): the
# train/test split is the table import's seeded person- (language-) disjoint one.
source: pose
path: ???
# Letters present in 15 of the 18 right-handed languages; J and Z are the ones with motion.
gestures: [A, B, C, J, Y, Z]
min_valid_frames: 6    # the shortest lexicon clip has 6 frames
fps: 25.0              # the clips' own fps are kept in the metadata (25 or 29.97)
