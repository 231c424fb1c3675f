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

seed: 0
target: table3            # table3 (calibrate.*) | realism (realism.*)
cache:
  enabled: false
  dir: ${oc.env:REPRO_CACHE_DIR,${repro_root:}/.cache/repro}
calibrate:
  target: null            # null: the paper's value of calibrated_claims[0] (conf/paper/claims.yaml)
  tolerance: null         # null: the 95 % half-width of the mean over the seeds (a value below it is refused)
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19]   # at least 20
  difficulty_grid: [0.0, 0.5, 1.0, 2.0, 4.0, 8.0]
  variability_bounds: [0.0, 1.0]
  max_evals: 20
  output: null            # where install=true writes; null: <conf>/data/paper_calibrated.yaml
  install: false          # true: also overwrite the committed preset in conf/

hydra:
  job:
    name: calibrate
