# The video path (src/repro/video/, docs/video.md): render synthetic RGB-D clips, read clips,
# segment the hand, find landmarks. Schema: src/repro/config/video.py.
#   repro render  [data.synth.*=...]                    -> clips + ground_truth.csv.gz
#   repro extract data.path=DIR video.backend=marker    -> landmarks.csv.gz + manifest.json
#   repro run data=video data.path=DIR video.backend=marker|mediapipe
