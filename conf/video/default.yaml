# The video path (src/repro/app/video/, docs/video.md): render synthetic RGB-D clips, read clips,
# segment the hand, find landmarks. Schema: src/repro/config/video.py.
#   repro render  [data.synth.*=...]                    -> clips + ground_truth.csv.gz
#   repro extract data.path=DIR video.backend=marker    -> landmarks.csv.gz + manifest.json
#   repro run data=video data.path=DIR video.backend=marker|mediapipe
backend: marker            # marker (rendered clips, exact) | mediapipe (real detector, .venv-mediapipe)
progress: true
max_clips: null
render:
  camera: {width: 640, height: 480, fx: 385.0, fy: 385.0, cx: 320.0, cy: 240.0, fps: 30.0}
  codec: ffv1              # lossless; mjpg / mp4v are lossy (the marker backend needs ffv1)
  markers: true
  marker_radius_px: 2.5
  depth_noise: 1.0         # x data.synth.sensor.depth_noise_coeff * z^2
  depth_hole_fraction: 0.01
  depth_clip_m: 1.3
  color_noise_std: 0.0
  clutter_shapes: 30
  finger_width_m: 0.016
  palm_width_m: 0.02
  forearm: true
  depth_zip_level: 1
  max_videos: null
segment:
  skin_model: ycrcb
  ycrcb_low: [0, 133, 77]
  ycrcb_high: [255, 173, 127]
  hsv_low: [0, 40, 60]
  hsv_high: [25, 200, 255]
  depth_min_m: 0.15
  depth_max_m: 1.0
  use_depth: true
  open_px: 3
  close_px: 7
  min_area_px: 150
  downscale: 2
  roi_margin_px: 8
marker:
  min_area_fraction: 0.3
  depth_window_px: 0
  color_tolerance: 0
mediapipe:
  python: .venv-mediapipe/bin/python
  model_complexity: 1
  min_detection_confidence: 0.5
  min_tracking_confidence: 0.5
  static_image_mode: false
  depth_window_px: 2
  depth_band_m: 0.12
  max_frames: 0
  timeout_s: 3600.0
