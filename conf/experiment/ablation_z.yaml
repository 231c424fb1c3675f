# @package _global_
# Ablation: z convention. camera = depth in the camera frame (RGB-D); wrist = z relative to
# the wrist as MediaPipe reports it, which hides motion along the optical axis (push).
# 2 x 5 seeds = 10 jobs.
experiment: ablation_z
hydra:
  sweeper:
    params:
      features.z_reference: camera,wrist
      seed: range(5)
