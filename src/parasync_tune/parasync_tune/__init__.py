"""ParaSync sweeps and gain tuning: many in-process runs on Dask distributed, results as tables."""
