# Synthetic data calibrated to the paper's Table III -- WRITTEN BY `repro calibrate`, do not edit
# by hand (rerun it). 2026-12-13, commit 49c24fe6412e (dirty).
#
# Target: mean training silhouette 0.6244 +- 0.01 over seeds [0, 1, 2, 3, 4, 5, 6, 7].
# data.synth.difficulty alone cannot reach 0.6244: over [0.0, 0.5, 1.0, 2.0, 4.0, 8.0] the mean
# training silhouette stays within [0.4685, 0.5043] (sensor noise is small next to person-to-
# person variation); searching the person variability scale instead
# Knob: variability = 0.714844 (every person-to-person spread of the generator times this; 1 = defaults)
# Full pipeline at this preset: silhouette_train mean 0.6280, sd 0.0502 over 8 seeds;
#   per seed 0.626, 0.670, 0.549, 0.614, 0.612, 0.717, 0.643, 0.594.
# Claims listed in calibrated_claims are labelled 'calibrated' (agreement by construction:
# they were measured on the data this search tuned); every other claim -- Table IV, the
# real-time accuracy, proposed-vs-baseline -- is an out-of-sample prediction.
defaults:
  - synthetic
  - _self_
calibrated_claims:
- table3_silhouette_proposed
- table3_silhouette_baseline
synth:
  difficulty: 1.0
  persons:
    hand_scale:
      low: 0.892773
      high: 1.10723
    amplitude:
      low: 0.821289
      high: 1.17871
    tempo:
      low: 0.857031
      high: 1.14297
    onset_s:
      low: 0.399805
      high: 0.900195
    start_x:
      low: -0.0571875
      high: 0.0571875
    start_y:
      low: -0.0428906
      high: 0.0428906
    start_z:
      low: 0.485645
      high: 0.664355
    tremor_m:
      low: 0.000471094
      high: 0.00132891
    tremor_hz:
      low: 8.57031
      high: 11.4297
    sway_m:
      low: 0.00257031
      high: 0.00542969
    wave_hz:
      low: 1.34258
      high: 2.05742
    rest_curl:
      low: 0.0785156
      high: 0.221484
    grasp_curl:
      low: 0.692773
      high: 0.907227
    style_deg: 8.57812
    tilt_deg: 5.71875
    repeat_jitter: 0.0571875
    repeat_onset_s: 0.107227
    repeat_position_m: 0.00714844
