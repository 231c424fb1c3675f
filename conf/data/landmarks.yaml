# Import a landmark table instead of generating one:
#   repro run data=landmarks data.path=FILE
# FILE: .csv, .csv.gz or .parquet with columns video_id, person_id, gesture, split, frame,
# landmark, x, y, z (split optional: then a seeded person-disjoint split is made). See README.
source: landmarks
path: ???
