"""One run of the pipeline: the stages in order (pipeline, experiment), their cache wrapper (stages),
the replicate seeds, and the run directory's files (outputs, manifest, provenance, file names)."""
