# Silhouettes, recognition time and Table II's responsibilities, as the schema's defaults
# (MetricsConfig, `repro describe metrics`).
