"""Vocabulary shared by every stage: gestures, landmark order, table columns, coordinates.

Coordinates are camera-frame metres, as a RealSense-class depth camera reports them after
de-projection: x to the right of the image, y *down* the image (OpenCV / RealSense convention),
z away from the camera (depth). The landmark order is MediaPipe's.
"""
from __future__ import annotations

GESTURE_TASKS: dict[str, str] = {
    "wave": "initialise the gripper",
    "pick": "pick up an object",
    "stack": "stack the object on a box",
    "push": "push an object",
}
"""The paper's four gestures, in the order of its Fig. 2, and the Kinova Gen3 task each
triggers (Fig. 4)."""

DEFAULT_GESTURES: tuple[str, ...] = tuple(GESTURE_TASKS)
"""The paper's four gestures, in the order of its Fig. 2."""

N_LANDMARKS = 21
LANDMARK_NAMES: tuple[str, ...] = (
    "wrist",
    "thumb_cmc", "thumb_mcp", "thumb_ip", "thumb_tip",
    "index_mcp", "index_pip", "index_dip", "index_tip",
    "middle_mcp", "middle_pip", "middle_dip", "middle_tip",
    "ring_mcp", "ring_pip", "ring_dip", "ring_tip",
    "pinky_mcp", "pinky_pip", "pinky_dip", "pinky_tip",
)
FINGERS: dict[str, tuple[int, int, int, int]] = {
    "thumb": (1, 2, 3, 4),
    "index": (5, 6, 7, 8),
    "middle": (9, 10, 11, 12),
    "ring": (13, 14, 15, 16),
    "pinky": (17, 18, 19, 20),
}
BONES: tuple[tuple[int, int], ...] = tuple(
    pair
    for chain in FINGERS.values()
    for pair in zip((0,) + chain[:-1], chain)
)
"""(parent, child) landmark pairs of the hand skeleton: 20 bones, wrist-rooted."""

DATA_SOURCES: tuple[str, ...] = ("synthetic", "landmarks", "video", "pose")
"""Where a dataset's landmarks come from (``data.source``; :func:`repro.data.load.load_landmarks`):
the synthetic generator, a landmark table, RGB-D clips through a landmark backend, or ``.pose``
files of real MediaPipe Holistic hands (pose-format)."""

AXES: tuple[str, ...] = ("x", "y", "z")
SPLITS: tuple[str, ...] = ("train", "test", "people")
"""train: fits the model; test: the paper's held-out videos (Table IV); people: the 50-person
real-time test (its 48/50 accuracy claim)."""

TABLE_COLUMNS: tuple[str, ...] = (
    "video_id", "person_id", "gesture", "split", "frame", "landmark", "x", "y", "z",
)
"""Columns of the long landmark table, one row per (video, frame, landmark). ``split`` is optional."""
OPTIONAL_COLUMNS: frozenset[str] = frozenset({"split"})

MAX_FRAMES: int = 100_000
"""Hard cap on a clip's length in frames (55 min at 30 fps): a frame index at or above it is an
error, whatever the rest of the table says. Beyond the paper's 150-frame clips by far, and small
enough that one (n_frames, 21, 3) float64 clip stays below 51 MB."""

MAX_FRAME_RATIO: float = 8.0
"""How sparse frame indices may be. The landmark array is dense, (n_videos, max frame + 1, 21, 3),
so its size must follow from the rows in the file, never from one value in it: the array's
(video, frame) slots may be at most this multiple of the (video, frame) pairs the file has rows
for. That implies the largest frame is below this multiple of the number of distinct frames. A
set whose hand is detected in only every eighth frame is still accepted."""

MAX_ABS_COORDINATE: float = 1e6
"""Largest accepted coordinate magnitude. Far beyond any camera in metres (or millimetres), and
small enough that squares and variances of coordinates stay finite in float64."""
