# `repro calibrate`: tune the synthetic data so the default pipeline's mean training silhouette
# matches the paper's Table III (within what its >= 20 seeds resolve: the 95 % half-width of
# the mean over them, derived from the seed-to-seed spread); writes the preset paper_calibrated.yaml to the run
# directory, and installs it as conf/data/paper_calibrated.yaml only with calibrate.install=true.
# The run being calibrated is composed exactly like `repro run` (same groups, same overrides);
# `calibrate.*` sets the search (src/repro/app/calibrate.py). Example:
#   repro calibrate calibrate.seeds='[20,21,...,49]'   (30 seeds: a narrower tolerance)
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
