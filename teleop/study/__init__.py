"""Studies (docs/studies.md): a study file's conditions run as independent, seeded trials on a
process pool or a Ray cluster, each trial's row written at once (resumable), then summarized,
compared and reported."""
