# The 3-4-5 polynomial law (eq 59): θ = θ0 + Δ (10s³ − 15s⁴ + 6s⁵), s = t/T.
law: poly345
samples: 1000        # midpoint cells over [0, T]
