# Hold-out metrics plus leave-one-person-out cross-validation: for each person of the pool
# (the persons of eval.splits), fit normaliser + GMM on everyone else and classify that
# person's videos. Persons are the unit generalisation is about; adds lopo_* metrics and
# lopo.csv (one row per fold).
mode: lopo
