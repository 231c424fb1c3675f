# No MLflow: results are still written to the run directory (and sweeps still get
# summary.csv / aggregate.csv).
enabled: false
uri: null
experiment_name: repro
run_name: null
log_artifacts: false
sqlite_wal: true
