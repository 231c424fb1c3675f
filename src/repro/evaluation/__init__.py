"""How a fitted model is judged: the evaluation protocol, metrics, statistics, baselines,
cross-validation, variance axes and the reviewer notes."""
