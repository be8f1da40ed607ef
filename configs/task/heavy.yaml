# A fast move at the rated payload: 120 kg from low in front of the robot to high on its
# left in 2.5 s, where the reducer and motor torque limits bind. A third task for the search
# benchmarks (experiments/bench/quality.py) and jaxpallet/best_known.csv.
name: heavy
start: [1.8, -0.6, 0.4, 0.0]         # X, Y, Z, Φ: m, m, m, rad
end: [0.6, 1.6, 1.3, 0.5]
duration: 2.5
payload: 120.0
