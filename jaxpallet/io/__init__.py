"""Files in and out: the config tree, atomic writes, measured CSV data, run and sweep records."""
