"""Planning motions: run plans and their execution, the sweep over M."""
