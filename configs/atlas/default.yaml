# The atlas of the default pallet (configs/pallet/default.yaml): transfers from the approach
# point above the pick (0.3 m up) to the approach point above any case centre of the
# pallet's volume (the EUR pallet's 1.2 m x 0.8 m at (1.9, 0, 0.15) m: case centres at least
# half a case, 0.15 m and 0.15-0.2 m, from its edges; 5 layers of 0.25 m, case tops from 0.4
# to 1.4 m, so approach points from 0.7 to 1.7 m), carrying 0 to 120 kg, in 3 s, M = 8.
# Its return moves (pallet -> pick) are the reverse moves (the pallet planner runs them backwards).
start_low: [0.0, 1.9, 1.1]
start_high: [0.0, 1.9, 1.1]
end_low: [1.45, -0.25, 0.7]
end_high: [2.35, 0.25, 1.7]
payload_low: 0.0
payload_high: 120.0
duration: 3.0
M: 8
points: [1, 1, 1, 4, 3, 3, 4]   # start X, Y, Z; end X, Y, Z; payload
tolerance: 1.0e-6               # m and kg: how far outside the region a move still counts as inside
basins: 3                       # distinct answers a node keeps (its basins), at most
