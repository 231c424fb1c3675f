# @package _global_
# Ablation: frames per clip, 30-150 at 30 fps (paper: 150 = 5 s). The minimum of detected
# frames per video is lowered to 15 for every level so that the shortest clips are not
# rejected for a single dropped frame; 5 levels x 5 seeds = 25 jobs.
experiment: ablation_frames
data:
  min_valid_frames: 15
hydra:
  sweeper:
    params:
      data.synth.n_frames: 30,60,90,120,150
      seed: range(5)
