# `repro calibrate`: tune the synthetic data so the default pipeline's mean training silhouette
# matches the paper's Table III (within 0.01); writes the preset paper_calibrated.yaml to the run
# directory, and installs it as conf/data/paper_calibrated.yaml only with calibrate.install=true.
# The run being calibrated is composed exactly like `repro run` (same groups, same overrides);
# `calibrate.*` sets the search (src/repro/app/calibrate.py). Example:
#   repro calibrate calibrate.seeds='[0,1,2,3,4,5,6,7,8,9]'
# `repro calibrate target=realism` instead matches the generator to real hands' statistics
# (never a silhouette; realism.*, docs/real_hands.md); realism.install=true installs the preset
# as conf/data/realistic.yaml, otherwise it stays in the run directory.
defaults:
  - base_calibrate
  - hydra: default   # run/sweep directories (conf/hydra/default.yaml)
  - data: synthetic
  - features: variance
  - model: gmm
  - voting: majority
  - metrics: default
  - baseline: maharani
  - paper: claims
  - eval: holdout
  - tracking: none
  - _self_

cache:
  enabled: false
  dir: ${oc.env:REPRO_CACHE_DIR,${repro_root:}/.cache/repro}

hydra:
  job:
    name: calibrate
