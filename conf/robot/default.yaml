# Robot validation with robosuite's Kinova Gen3 ("Kinova3"); see docs/robot.md.
# Schema and meaning of every key: RobotConfig in src/repro/config.py.
# `repro run robot.enabled=true` executes each recognised gesture's task; `repro robot` runs
# `episodes` seeded episodes of every task and writes robot.json.
enabled: false
tasks: [wave, pick, stack, push]
episodes: 20
control_freq: 20
hard_reset: true
max_steps:
  wave: 250
  pick: 350
  stack: 600
  push: 600
skill:
  gain_pos: 10.0
  gain_ori: 2.0
  reach_tol: 0.01
  fine_tol: 0.005
  grip_steps: 15
  hover: 0.10
  push_speed: 0.03
  push_stop: 0.008
wave_perturbation: 0.3
home_tolerance: 0.05
gripper_open_width: 0.10
gripper_closed_width: 0.03
push_goal_tolerance: 0.03
push_goal_distance: [0.10, 0.15]
target_success_rate: 0.95
# `repro robot robot.frames=true`: start/end PNGs of each task's first episode in frames/
frames: false
frame_camera: frontview
frame_width: 480
frame_height: 360
# Error of the object-pose estimate the skills act on (a camera pipeline's error; 0 = the
# simulator's exact pose): Gaussian, drawn once per object and episode from the episode seed.
perception:
  position_sd: 0.0   # m, per axis
  yaw_sd_deg: 0.0    # degrees
# Default reproduction's end-to-end stage: recognised test clips executed per true gesture.
per_task: 2
filmstrips: true   # + one filmstrip per task (offscreen) in the report's Robot execution section
