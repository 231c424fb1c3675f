# Synthetic data whose hands match real MediaPipe hand statistics -- WRITTEN BY `repro calibrate
# target=realism realism.install=true` (repro.realism.calibration.calibrate_realism); rerun, do not edit.
# repro calibrate target=realism, 2026-12-24, commit d10c9b825613.
# Refined from data=realistic (as committed before this fit; its calibration seeds 100000-100007 kept) over ['edge_dropout'], the other knobs as there; judged against the generator's defaults.
# Real targets: 559 clips, 18 languages, right hand, 2-D image coordinates (.cache/realhands/spoken_to_signed/assets/fingerspelling_lexicon); noise statistics on all clips (interpolated languages not determinable)
# Search: seeds 100030-100037 pooled per candidate (disjoint from reported seeds 0-99),
# 25 candidates (Latin hypercube rounds), gestures ['wave', 'push'] (palm
# towards the camera); checked on seeds 100038-100045. Synthetic points in image
# coordinates, re-timed like the real clips (factors 1.402, 1.445, 1.488, 1.712, 1.873, 1.914, 1.919, 1.943, 1.996, 2.027, 2.081, 2.097, 2.314, 2.389, 2.451, 2.651, 3.353, 6.993).
# Objective (sum of distance / real 10-90% spread over ['bone_cv', 'bone_autocorr', 'jitter', 'dropout_rate', 'finger_spread', 'finger_ratio_spread', 'palm_ratio_spread']; distance: W1 of the
# per-clip values, for dropout_rate the difference of the missing rates within clips that show the hand):
#   uncalibrated 4.136 -> calibrated 2.135.
# statistic: real median [q10, q90] | calibrated median | distance calibrated (uncalibrated) | KS
#   bone_cv (matched): 0.1658 [0.09487, 0.2644] | 0.1908 | 0.03261 (0.05246) | 0.2985
#   bone_autocorr (matched): 0.3852 [0.1937, 0.5655] | 0.2738 | 0.09345 (0.2247) | 0.3308
#   jitter (matched): 0.08928 [0.031, 0.3089] | 0.1698 | 0.1489 (0.1126) | 0.5278
#   dropout_rate (matched): 0 [0, 0] | 0 | 0.0002165 (0.002758) (missing rate 0.006378 / 0.003836, real 0.006594) | 0.232
#   dropout_run (reported, not matched): 1.5 [1, 3] | 1 | 0.4761 (0.6978) | 0.3256
#   finger_spread (matched): 0.5724 [0.2573, 0.841] | 0.5188 | 0.1488 (0.1704) | 0.3865
#   wrist_travel (reported, not matched): 2.637 [1.412, 4.741] | 1.31 | 1.608 (1.647) | 0.5489
#   finger_ratio_spread (matched): 0.2521 [0.1501, 0.3513] | 0.1277 | 0.1253 (0.2327) | 0.7557
#   palm_ratio_spread (matched): 0.1058 [0.06543, 0.1629] | 0.1178 | 0.02492 (0.1064) | 0.483
# Not closer than the uncalibrated generator:
#   jitter (accepted: realism.accept_not_closer): distance 0.1489 on the check seeds against the uncalibrated 0.1126: at the lexicon's rate the gestures' own motion sets the upper quarter of the synthetic clips' jitter (0.34-0.83 hand sizes against the real q75-q95 0.19-0.41), which no noise knob moves; the noise moves only the lower half, and a real median with little white noise costs an autocorrelation about twice the real one
# Knob ranges within 25 % of the best objective (realism-consistent):
#   edge_dropout: [0.01504, 0.2146]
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
- 100030
- 100031
- 100032
- 100033
- 100034
- 100035
- 100036
- 100037
- 100038
- 100039
- 100040
- 100041
- 100042
- 100043
- 100044
- 100045
synth:
  sensor:
    xy_noise_px: 0.6939
    detector_jitter_m: 0.002521
    ar_noise_px: 3.067
    ar_coef: 0.6066
    frame_dropout: 0.001934
    landmark_dropout: 0.003976
    edge_dropout: 0.1043
  persons:
    rest_curl:
      low: 0.2659
      high: 0.4659
    finger_bone_spread: 0.1093
    palm_bone_spread: 0.09663
