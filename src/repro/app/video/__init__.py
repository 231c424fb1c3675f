"""The video path: RGB-D clips in, landmarks out (the only package that imports cv2 for video).

Modules (each imports OpenCV lazily, inside the functions that need it):

``settings``           the ``video`` config group's schema (no OpenCV)
``clip``               the clip format (sidecar + colour video + depth archive) and its reader
``render``             synthetic clips from generated landmarks (``repro render``)
``segment``            hand segmentation: skin colour AND depth band, largest component
``markers``            the marker backend (exact, for rendered clips)
``mediapipe_backend``  the MediaPipe backend (subprocess into ``.venv-mediapipe``)
``mp_worker``          the script that runs inside that environment
``extract``            clips -> LandmarkSet + metrics (``repro extract``, ``repro run data=video``)
"""
from repro.config.video import VideoBackend, VideoConfig

__all__ = ["VideoBackend", "VideoConfig"]
