# No MLflow: results are still written to the run directory (and sweeps still get
# summary.csv / aggregate.csv).
enabled: false
log_artifacts: false
