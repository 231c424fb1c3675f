"""The mixture model: the paper's EM (:mod:`repro.model.em`) and the estimator around it."""
