# The 4-5-6-7 polynomial law: θ = θ0 + Δ (35s⁴ − 84s⁵ + 70s⁶ − 20s⁷), s = t/T; zero
# velocity, acceleration and jerk at both ends (docs/reference/model.md §9), a second baseline.
law: poly4567
samples: 1000        # midpoint cells over [0, T]
