# The paper's comparison (Maharani et al. 2018, K-means clustering + SVM) on the same features,
# plus a supervised reference (the ceiling a labelled model reaches on these features).
