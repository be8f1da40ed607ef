"""Motion laws in joint space: time grids, sampled motions, polynomial and Fourier laws."""
