"""maneuver regress: batches of runs, studies, baselines, local and Dask workers (docs/regression.md)."""
