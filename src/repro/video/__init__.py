"""The video path: RGB-D clips in, landmarks out (the only package that imports cv2 for video).

Modules (each imports OpenCV lazily, inside the functions that need it; the ``video`` config
group's schema is :mod:`repro.config.video`):

``clip``               the clip format (sidecar + colour video + depth archive), finding clips
``clip_stream``        streaming a clip's frames: the depth writer and the checking reader
``scene``              what one rendered frame shows: background, hand, markers, sensed depth
``render``             synthetic clips from generated landmarks (``repro render``)
``segment``            hand segmentation: skin colour AND depth band, largest component
``markers``            the marker backend (exact, for rendered clips)
``mediapipe_backend``  the MediaPipe backend (subprocess into ``.venv-mediapipe``)
``mp_worker``          the script that runs inside that environment
``extract``            clips -> LandmarkSet + metrics (``repro extract``, ``repro run data=video``)
"""
from repro.config.video import VideoBackend, VideoConfig

__all__ = ["VideoBackend", "VideoConfig"]
