# The paper's task (§2.4.1, Tables 9-10, eq 59): S0 -> Sf in 3.5 s, rest to rest, no load.
name: paper
start: [1.2, 1.8, 0.8, 0.0]     # S0 (X, Y, Z, Φ): m, m, m, rad
end: [-1.2, 1.2, 0.5, 0.0]      # Sf
duration: 3.5                   # T = tf - t0, s
payload: 0.0                    # kg at the tool point (the paper measures without load)
