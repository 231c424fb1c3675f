# Synthetic data whose hands match real MediaPipe hand statistics -- WRITTEN BY `repro calibrate
# target=realism realism.install=true` (repro.realism.calibration.calibrate_realism); rerun, do not edit.
# repro calibrate target=realism, 2026-12-18, commit 7f8fbb35d0b2.
# Real targets: 559 clips, 18 languages, right hand, 2-D image coordinates (.cache/realhands/spoken_to_signed/assets/fingerspelling_lexicon); noise statistics on all clips (interpolated languages not determinable)
# Search: seeds 100000-100003 pooled per candidate (disjoint from reported seeds 0-99),
# 65 candidates (Latin hypercube rounds), gestures ['wave', 'push'] (palm
# towards the camera); checked on seeds 100004-100007. Synthetic points in image
# coordinates, re-timed like the real clips (factors 1.402, 1.445, 1.488, 1.712, 1.873, 1.914, 1.919, 1.943, 1.996, 2.027, 2.081, 2.097, 2.314, 2.389, 2.451, 2.651, 3.353, 6.993).
# Objective (sum of distance / real 10-90% spread over ['bone_cv', 'bone_autocorr', 'jitter', 'dropout_rate', 'finger_spread', 'finger_ratio_spread', 'palm_ratio_spread']; distance: W1 of the
# per-clip values, for dropout_rate the difference of the missing rates within clips that show the hand):
#   uncalibrated 4.102 -> calibrated 2.328.
# statistic: real median [q10, q90] | calibrated median | distance calibrated (uncalibrated) | KS
#   bone_cv (matched): 0.1658 [0.09487, 0.2644] | 0.1899 | 0.03187 (0.05279) | 0.2927
#   bone_autocorr (matched): 0.3852 [0.1937, 0.5655] | 0.2485 | 0.0966 (0.2144) | 0.3491
#   jitter (matched): 0.08928 [0.031, 0.3089] | 0.1664 | 0.1504 (0.1072) | 0.5224
#   dropout_rate (matched): 0 [0, 0] | 0 | 0.0024 (0.002993) (missing rate 0.004194 / 0.003601, real 0.006594) | 0.157
#   dropout_run (reported, not matched): 1.5 [1, 3] | 1 | 0.4743 (0.6789) | 0.3713
#   finger_spread (matched): 0.5724 [0.2573, 0.841] | 0.518 | 0.1463 (0.173) | 0.3687
#   wrist_travel (reported, not matched): 2.637 [1.412, 4.741] | 1.355 | 1.59 (1.634) | 0.56
#   finger_ratio_spread (matched): 0.2521 [0.1501, 0.3513] | 0.135 | 0.1292 (0.232) | 0.8182
#   palm_ratio_spread (matched): 0.1058 [0.06543, 0.1629] | 0.125 | 0.02009 (0.1052) | 0.3182
# Not closer than the uncalibrated generator:
#   jitter (accepted: realism.accept_not_closer): distance 0.1504 on the check seeds against the uncalibrated 0.1072: at the lexicon's rate the gestures' own motion sets the upper quarter of the synthetic clips' jitter (0.34-0.83 hand sizes against the real q75-q95 0.19-0.41), which no noise knob moves; the noise moves only the lower half, and a real median with little white noise costs an autocorrelation about twice the real one
# Knob ranges within 25 % of the best objective (realism-consistent):
#   xy_noise_px: [0.6271, 3.98]
#   detector_jitter_m: [0.0003485, 0.002749]
#   ar_noise_px: [0.4792, 6.649]
#   ar_coef: [0.2399, 0.8855]
#   frame_dropout: [0.000125, 0.01953]
#   landmark_dropout: [0.001046, 0.004931]
#   edge_dropout: [0.004335, 0.2605]
#   rest_curl: [0.1221, 0.4981]
#   finger_bone_spread: [0.002577, 0.2983]
#   palm_bone_spread: [0.01852, 0.1464]
# Depth noise (sensor.depth_noise_coeff) stays at the RealSense-class default: the real
# z is flat, nothing here measures it. Person hand size is not tuned
# (scale-free statistics cannot see it). No silhouette or accuracy was computed.
defaults:
- synthetic
- _self_
realism_evidence: true
calibration_seeds:
- 100000
- 100001
- 100002
- 100003
- 100004
- 100005
- 100006
- 100007
synth:
  sensor:
    xy_noise_px: 0.6939
    detector_jitter_m: 0.002521
    ar_noise_px: 3.067
    ar_coef: 0.6066
    frame_dropout: 0.001934
    landmark_dropout: 0.003976
    edge_dropout: 0.04883
  persons:
    rest_curl:
      low: 0.2659
      high: 0.4659
    finger_bone_spread: 0.1093
    palm_bone_spread: 0.09663
