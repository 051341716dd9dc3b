"""Studies at scale on Dask: sweeps, gain tuning, the region of attraction."""
