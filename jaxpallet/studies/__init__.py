"""Studies of many runs of one task: the sweep over M, the energy-jerk front, time against energy."""
