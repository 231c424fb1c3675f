# The paper's feature: per landmark, the variance of x, y and z over the clip's frames,
# z-scored with statistics of the training points only.
