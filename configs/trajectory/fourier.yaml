# The Fourier-series law (eq 64) with exact rest-to-rest constraints (docs/reference/model.md §7).
law: fourier
M: 8                 # truncation order (>= 3); 2M - 5 free values per joint
scale_power: 2.0     # harmonic n scaled by n^-p before the null space is taken
synthesis: auto      # matmul | fft | auto: matmul up to M = 800, fft above (experiments/bench/synthesis.py)
samples: null        # midpoint cells; null: max(1000, 8 M)
