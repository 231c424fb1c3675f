# Ablation: the gesture with the largest sum of log-responsibilities over the 21 landmarks.
rule: sum_log_prob
