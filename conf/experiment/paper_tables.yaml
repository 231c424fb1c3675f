# @package _global_
# The paper's protocol -- 80 training videos, 8 test videos, the 50-person real-time test (one
# test each: "out of 50 tests"), variance features, K = 4 full-covariance GMM fitted with the
# paper's EM, majority vote -- with 20 replicate seeds (1000-1019). Every world of a multiverse
# (`repro multiverse`, conf/multiverse/) is this protocol on the generator's defaults plus the
# world's knobs; the reproduction's verdicts are the multiverse's. Run alone (`make reproduce`'s
# single run, shown below the multiverse section as ONE world) it uses the generator's defaults,
# not a preset tuned to the paper: no verdict rests on data=paper_calibrated.
defaults:
  - override /eval: holdout
experiment: paper_tables
seed: 1000
eval:
  n_seeds: 20
# The paper's detection time (0.33 s/frame): MediaPipe timed on real hand footage on this
# machine (`make pianist`, `make mediapipe-env`; src/repro/video/probe.py). Without them the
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
