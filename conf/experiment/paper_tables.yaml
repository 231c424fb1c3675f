# @package _global_
# The main reproduction (`make reproduce`): one run of the paper's protocol -- 80 training
# videos, 8 test videos, the 50-person real-time test, variance features, K = 4 full-covariance
# GMM fitted with the paper's EM, majority vote -- on synthetic data calibrated to Table III's
# training silhouette (conf/data/paper_calibrated.yaml, written by `repro calibrate`). Table III
# is therefore labelled *calibrated*; Table IV, the real-time accuracy and the comparison with
# the baseline are out-of-sample predictions. One run of 20 replicate seeds (1000-1019, disjoint
# from the calibration's 0-7): every claim is judged on their distribution, never on one seed.
defaults:
  - override /data: paper_calibrated
  - override /eval: holdout
experiment: paper_tables
seed: 1000
eval:
  n_seeds: 20
# The paper's detection time (0.33 s/frame): MediaPipe timed on real hand footage on this
# machine (`make pianist`, `make mediapipe-env`; src/repro/app/video/probe.py). Without them the
# claim is 'not applicable', with the reason.
video:
  detection_probe: .cache/pianist/pianist.avi
  detection_probe_frames: 300
# The robot in the reproduction (docs/robot.md, "In the default reproduction"): the recognised
# gesture of robot.per_task test clips per gesture executed as its task on the simulated Kinova
# Gen3, scored on the intended task (claim robot_executes_tasks), plus the command latency and
# one filmstrip per task; cached, so a rerun simulates nothing. The object pose the skills act
# on is a noisy estimate: 5 mm sd per axis, the largest level measured safe for pick and stack
# (10/10 each) in the noise ablation (push: 9/10 at 5 mm).
robot:
  enabled: true
  per_task: 2
  perception:
    position_sd: 0.005
