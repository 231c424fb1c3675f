# Synthetic data calibrated to the paper's Table III -- WRITTEN BY `repro calibrate`, do not edit
# by hand (rerun it). 2026-12-18, commit 2b4fcbb98486 (dirty).
#
# Target: mean training silhouette 0.6244 +- 0.0220 over seeds [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
# (tolerance: half-width of the 95 % t-interval of the mean over the seeds (seed-to-seed spread pooled over the difficulty grid)).
# data.synth.difficulty alone cannot reach 0.6244: over [0.0, 0.5, 1.0, 2.0, 4.0, 8.0] the mean
# training silhouette stays within [0.5558, 0.5673] (sensor noise is small next to person-to-
# person variation); searching the person variability scale instead
# Knob: variability = 0.8125 (every person-to-person spread of the generator times this; 1 = defaults)
# Full pipeline at this preset: silhouette_train mean 0.6294, sd 0.0395, 95 % CI [0.6109, 0.6479] over 20 seeds;
#   per seed 0.616, 0.657, 0.543, 0.605, 0.625, 0.713, 0.645, 0.607, 0.587, 0.644, 0.653, 0.618, 0.677, 0.682, 0.604, 0.607, 0.670, 0.585, 0.641, 0.609.
# Claims listed in calibrated_claims are labelled 'calibrated' (agreement by construction:
# they were measured on the data this search tuned); every other claim -- Table IV, the
# real-time accuracy, proposed-vs-baseline -- is an out-of-sample prediction.
defaults:
  - synthetic
  - _self_
calibration_seeds:
- 0
- 1
- 2
- 3
- 4
- 5
- 6
- 7
- 8
- 9
- 10
- 11
- 12
- 13
- 14
- 15
- 16
- 17
- 18
- 19
calibrated_claims:
- table3_silhouette_proposed
synth:
  difficulty: 1.0
  persons:
    hand_scale:
      low: 0.878125
      high: 1.12187
    amplitude:
      low: 0.796875
      high: 1.20312
    tempo:
      low: 0.8375
      high: 1.1625
    onset_s:
      low: 0.365625
      high: 0.934375
    start_x:
      low: -0.065
      high: 0.065
    start_y:
      low: -0.04875
      high: 0.04875
    start_z:
      low: 0.473437
      high: 0.676562
    tremor_m:
      low: 0.000146875
      high: 0.000553125
    tremor_hz:
      low: 8.375
      high: 11.625
    sway_m:
      low: 0.002375
      high: 0.005625
    wave_hz:
      low: 1.29375
      high: 2.10625
    rest_curl:
      low: 0.06875
      high: 0.23125
    grasp_curl:
      low: 0.678125
      high: 0.921875
    style_deg: 6.5
    tilt_deg: 6.5
    repeat_jitter: 0.065
    repeat_onset_s: 0.121875
    repeat_position_m: 0.008125
