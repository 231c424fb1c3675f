# Landmarks from RGB-D clips through a landmark backend (docs/video.md):
#   repro run data=video data.path=DIR video.backend=marker|mediapipe
# DIR holds <video_id>.clip.json sidecars (written by `repro render`, or by hand for real
# recordings) next to their colour video and depth archive.
source: video
path: ???
gestures: [wave, pick, stack, push]
min_valid_frames: 30
fps: 30.0
test_person_fraction: 0.25
