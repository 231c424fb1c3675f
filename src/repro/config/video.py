"""Config schema of the video path (the ``video`` config group): render, segment, backends.

Plain dataclasses and enums with no OpenCV import, so :mod:`repro.config` can embed them in
the structured configs without making ``repro --help`` pay for cv2. Ranges a type cannot
express are checked by :meth:`VideoConfig.validate` (:class:`~repro.errors.ConfigError`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import List, Optional

from repro.bounds import bounded, check_values
from repro.errors import ConfigError

__all__ = [
    "VideoBackend", "ColorCodec", "SkinModel", "CameraConfig", "RenderConfig", "SegmentConfig",
    "MarkerConfig", "MediaPipeConfig", "VideoConfig",
]


class VideoBackend(Enum):
    marker = "marker"
    """Finds the joint markers the renderer draws: exact, for checks against ground truth."""
    mediapipe = "mediapipe"
    """MediaPipe Hands (the real detector), run in the optional ``.venv-mediapipe``."""


class ColorCodec(Enum):
    ffv1 = "ffv1"
    """Lossless FFV1 in .avi: marker colours survive exactly (the default)."""
    mjpg = "mjpg"
    """Motion-JPEG in .avi: lossy, for testing detectors on compressed footage."""
    mp4v = "mp4v"
    """MPEG-4 part 2 in .mp4: lossy and small."""


class SkinModel(Enum):
    ycrcb = "ycrcb"
    hsv = "hsv"


@dataclass
class CameraConfig:
    """Pinhole intrinsics of the rendered camera (colour and depth aligned to one frame).

    The defaults are those of a RealSense D435 depth stream at 640x480 (87 x 58 degree field of
    view), with colour aligned to depth as ``rs.align`` does. The D4xx colour stream's own
    640x480 intrinsics (fx ~ 615) see too little: 9.9 % of the generator's landmarks would
    project outside the image (measured on the default dataset, seed 0; 1.0 % at fx = 385).
    """

    width: int = bounded(640, ge=16)
    height: int = bounded(480, ge=16)
    fx: float = bounded(385.0, gt=0)
    fy: float = bounded(385.0, gt=0)
    cx: float = 320.0
    cy: float = 240.0
    fps: float = bounded(30.0, gt=0)
    """Used only when a clip's landmarks come without a frame rate."""


@dataclass
class RenderConfig:
    """How ``repro render`` draws clips from generated landmarks."""

    camera: CameraConfig = field(default_factory=CameraConfig)
    codec: ColorCodec = ColorCodec.ffv1
    markers: bool = True
    """Draw one coloured disc per landmark (needed by the marker backend)."""
    marker_radius_px: float = bounded(2.5, ge=1)
    depth_noise: float = bounded(1.0, ge=0)
    """Scale of the depth-image noise ``data.synth.sensor.depth_noise_coeff * z**2`` (0 = none)."""
    depth_hole_fraction: float = bounded(0.01, ge=0, lt=1)
    depth_clip_m: float = bounded(1.3, ge=0)
    """Depth beyond this reads 0, as RealSense's threshold filter does (0 = keep all). Without it
    the noisy far wall (noise 8-19 mm at 1.4-2.2 m) makes the depth archive ~6x larger."""
    """Share of depth pixels without a measurement (0, as RealSense reports holes)."""
    color_noise_std: float = bounded(0.0, ge=0)
    """Gaussian pixel noise of the colour image, in 8-bit levels (0 = none)."""
    clutter_shapes: int = bounded(30, ge=0)
    """Background objects (rectangles, ellipses, bars); one more is a skin-coloured distractor
    behind the hand's depth band."""
    finger_width_m: float = bounded(0.016, ge=0)
    palm_width_m: float = bounded(0.02, ge=0)
    forearm: bool = True
    """Draw a sleeved forearm behind the wrist."""
    depth_zip_level: int = bounded(1, ge=0, le=9)
    """Deflate level (0-9) of the depth ``.npz``; 1 is several times faster than 6 for ~10 % more bytes."""
    max_videos: Optional[int] = bounded(None, ge=1)
    """Render only the first N videos of the dataset (null = all)."""


@dataclass
class SegmentConfig:
    """Hand segmentation: skin colour AND a depth band, cleaned, largest connected component."""

    skin_model: SkinModel = SkinModel.ycrcb
    ycrcb_low: List[int] = field(default_factory=lambda: [0, 133, 77])
    ycrcb_high: List[int] = field(default_factory=lambda: [255, 173, 127])
    """Chai & Ngan (1999) skin box in (Y, Cr, Cb)."""
    hsv_low: List[int] = field(default_factory=lambda: [0, 40, 60])
    hsv_high: List[int] = field(default_factory=lambda: [25, 200, 255])
    depth_min_m: float = bounded(0.15, ge=0)
    depth_max_m: float = bounded(1.0, gt=0)
    """The working volume in front of the camera. Pixels without depth (0) are outside it, but
    the band mask is closed with ``close_px`` first, so isolated depth holes inside the hand
    do not cut it apart."""
    use_depth: bool = True
    open_px: int = bounded(3, ge=0)
    close_px: int = bounded(7, ge=0)
    min_area_px: int = bounded(150, ge=0)
    """A component smaller than this is no hand (the frame counts as 'no hand')."""
    downscale: int = 2
    """Segment at 1/downscale resolution (1, 2 or 4). 2 costs ~1.6 ms instead of ~4.4 ms a
    640x480 frame (one core) and moves the bounding box by at most a pixel."""
    roi_margin_px: int = bounded(8, ge=0)
    """Margin around the hand's bounding box searched for markers / landmarks."""


@dataclass
class MarkerConfig:
    """The marker backend."""

    min_area_fraction: float = bounded(0.3, gt=0, le=1)
    """A marker with fewer visible pixels than this share of a full disc is 'not found'."""
    depth_window_px: int = bounded(0, ge=0)
    """0: median depth over the marker's own pixels; k > 0: over a (2k+1)^2 window."""
    color_tolerance: int = bounded(0, ge=0, le=64)
    """Max per-channel colour distance accepted as a marker (0 = exact, for lossless video)."""


@dataclass
class MediaPipeConfig:
    """The MediaPipe backend (runs in ``python`` = the optional environment's interpreter)."""

    python: str = ".venv-mediapipe/bin/python"
    """Interpreter of the MediaPipe environment (``make mediapipe-env``); relative paths are
    resolved against the project root."""
    model_complexity: int = bounded(1, ge=0, le=1)
    min_detection_confidence: float = bounded(0.5, ge=0, le=1)
    min_tracking_confidence: float = bounded(0.5, ge=0, le=1)
    static_image_mode: bool = False
    depth_window_px: int = bounded(2, ge=0)
    """Depth at a landmark: median of valid pixels in a (2k+1)^2 window."""
    depth_band_m: float = bounded(0.12, gt=0)
    """Depth samples further than this from the hand's median depth are rejected (background
    behind a fingertip); such landmarks take their z from MediaPipe's relative depth."""
    max_frames: int = bounded(0, ge=0)
    """Frames per clip to process (0 = all)."""
    timeout_s: float = bounded(3600.0, gt=0)


@dataclass
class VideoConfig:
    """The video path: clips in, landmarks out (``repro render``, ``repro extract``,
    ``repro run data=video``)."""

    backend: VideoBackend = VideoBackend.marker
    render: RenderConfig = field(default_factory=RenderConfig)
    segment: SegmentConfig = field(default_factory=SegmentConfig)
    marker: MarkerConfig = field(default_factory=MarkerConfig)
    mediapipe: MediaPipeConfig = field(default_factory=MediaPipeConfig)
    progress: bool = True
    """Show a progress bar (frames) on stderr while extracting."""
    max_clips: Optional[int] = bounded(None, ge=1)
    """Extract only the first N clips of a directory (sorted by name; null = all)."""
    detection_probe: Optional[str] = None
    """A colour video on which MediaPipe's time per frame is measured in every `repro run`
    (the paper's detection-time claim; src/repro/video/probe.py). null = not measured.
    Relative paths are resolved against the project root."""
    detection_probe_frames: int = bounded(300, ge=1)

    def validate(self, prefix: str = "video") -> None:
        """What a field's bounds cannot say (those are checked by :mod:`repro.config.validation` from the
        schema): colour boxes, the depth band's order, the downscale steps."""
        check_values(self, f"{prefix}.")  # the bounds beside each field, for direct callers
        s = self.segment
        for name in ("ycrcb_low", "ycrcb_high", "hsv_low", "hsv_high"):
            v = getattr(s, name)
            if len(v) != 3 or not all(0 <= int(x) <= 255 for x in v):
                raise ConfigError(f"{prefix}.segment.{name} must be three values 0-255, got {list(v)}")
        if not s.depth_min_m < s.depth_max_m:
            raise ConfigError(
                f"{prefix}.segment needs 0 <= depth_min_m < depth_max_m, got {s.depth_min_m}, {s.depth_max_m}"
            )
        if s.downscale not in (1, 2, 4):
            raise ConfigError(f"{prefix}.segment.downscale must be 1, 2 or 4, got {s.downscale}")
