"""Running scenarios: the simulation loop, its metrics, the run record (folders on disk),
atomic writes, and batches of many runs on local cores or Dask."""
