"""Search over the Fourier family: the batched problem, evolutionary search, gradient refinement."""
