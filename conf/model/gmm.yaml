# Gaussian mixture fitted with EM. backend=paper is the paper's EM (eqs. 8, 9, 12) in numpy;
# backend=sklearn is scikit-learn's GaussianMixture, started from the same initial parameters.
# The model.* defaults are the estimator's own (src/repro/model/defaults.py, which both
# GestureGMMClassifier and the schema ModelConfig read), so they are not repeated here:
# n_components null = the number of gestures (the paper's K = number of tasks); n_init 10 EM
# starts, best likelihood kept (the paper runs EM once: interpretation em_restarts);
# random_state null = the run seed. `repro describe model` lists them all.
