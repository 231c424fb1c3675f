# Landmarks from RGB-D clips through a landmark backend (docs/video.md):
#   repro run data=video data.path=DIR video.backend=marker|mediapipe
# DIR holds <video_id>.clip.json sidecars (written by `repro render`, or by hand for real
# recordings) next to their colour video and depth archive.
source: video
path: ???
