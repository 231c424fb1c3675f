# Synthetic data whose hands match real MediaPipe hand statistics -- WRITTEN BY `repro calibrate
# target=realism realism.install=true` (repro.realism_calibration.calibrate_realism); rerun, do not edit.
# repro calibrate target=realism, 2026-12-16, commit 5b3a3c3b16a5.
# Real targets: 559 clips, 18 languages, right hand, 2-D (.cache/realhands/spoken_to_signed/assets/fingerspelling_lexicon); noise statistics on all clips (interpolated languages not determinable)
# Search: seed 100000 (disjoint from reported seeds 0-99), 47 candidates,
# gestures ['wave', 'push'] (palm towards the camera); checked on seed 100001.
# Objective (sum of Wasserstein / real 10-90% spread over ['bone_cv', 'jitter', 'dropout_rate', 'finger_spread']):
#   uncalibrated 10.89 -> calibrated 1.489.
# statistic: real median [q10, q90] | calibrated median | W1 calibrated (uncalibrated) | KS
#   bone_cv (matched): 0.1658 [0.09487, 0.2644] | 0.1698 | 0.03732 (0.08486) | 0.3703
#   bone_autocorr (reported, not matched): 0.3852 [0.1937, 0.5655] | -0.002674 | 0.3853 (0.3775) | 0.9584
#   jitter (matched): 0.08928 [0.031, 0.3089] | 0.1539 | 0.08258 (0.0688) | 0.5689
#   dropout_rate (matched): 0 [0, 0] | 0 | 0.006594 (0.09823) | 0.0805
#   dropout_run (reported, not matched): 1.5 [1, 3] | nan | nan (0.6262) | nan
#   finger_spread (matched): 0.5724 [0.2573, 0.841] | 0.5074 | 0.1825 (0.1852) | 0.5439
#   wrist_travel (reported, not matched): 2.637 [1.412, 4.741] | 1.097 | 1.708 (1.732) | 0.5514
# Depth noise (sensor.depth_noise_coeff, detector_jitter_m) stays at the RealSense-class
# defaults: the real z is flat, nothing here measures it. Person hand size is not tuned
# (scale-free statistics cannot see it). No silhouette or accuracy was computed.
defaults:
- synthetic
- _self_
realism_evidence: true
calibration_seeds:
- 100000
- 100001
synth:
  sensor:
    xy_noise_px: 4.0
    frame_dropout: 0.0
    landmark_dropout: 0.0
  persons:
    rest_curl:
      low: 0.0
      high: 0.2
