# Every `repro run` is an MLflow run (src/repro/app/tracking.py). The default store is a SQLite
# file in the project directory, absolute so that runs started from any directory land in
# one store; $MLFLOW_TRACKING_URI overrides it, and so does tracking.uri=http://127.0.0.1:5000
# for a running `mlflow server`. Browse:
#   mlflow ui --backend-store-uri sqlite:///$PWD/mlruns.db
uri: ${oc.env:MLFLOW_TRACKING_URI,sqlite:///${repro_root:}/mlruns.db}
