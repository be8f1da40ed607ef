# The longest loaded transfer of the default pallet (configs/pallet/default.yaml): from the
# approach point above the pick (0.3 m up) to that above the far case of the top layer
# (layer 5, case 8), carrying a 20 kg case in 3 s. A second task for the search benchmarks
# (experiments/bench/quality.py) and jaxpallet/best_known.csv.
name: pallet
start: [0.0, 1.9, 1.1, 0.0]          # above the pick point (X, Y, Z, Φ): m, m, m, rad
end: [2.35, 0.2, 1.7, 1.5707963267948966]
duration: 3.0
payload: 20.0
