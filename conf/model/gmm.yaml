# Gaussian mixture fitted with EM. backend=paper is the paper's EM (eqs. 8, 9, 12) in numpy;
# backend=sklearn is scikit-learn's GaussianMixture, started from the same initial parameters.
backend: paper
n_components: null   # null: the number of gestures (the paper's K = number of tasks)
covariance_type: full
reg_covar: 1.0e-6
tol: 1.0e-3
max_iter: 100
n_init: 10           # EM starts, best likelihood kept (the paper runs EM once: interpretation em_restarts)
init_params: kmeans
granularity: points
mapping: hungarian
random_state: null   # null: the run seed
