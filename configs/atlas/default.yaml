# The atlas of the default pallet (configs/pallet/default.yaml): transfers from the approach
# point above the pick (0.3 m up) to the approach point above any case centre of the
# pallet's volume (the EUR pallet's 1.2 m x 0.8 m at (1.9, 0, 0.15) m: case centres at least
# half a case, 0.15 m and 0.15-0.2 m, from its edges; 5 layers of 0.25 m, case tops from 0.4
# to 1.4 m, so approach points from 0.7 to 1.7 m), carrying 0 to 120 kg, in 3 s, M = 8.
# The nodes of every other grid value run the full search; the nodes between are filled
# from them (configs/refine/atlas_fill.yaml): starts and predictions from a grid twice as
# fine for the searches of the coarse one. End Z also takes the start's height, 1.1 m: a
# level move lifts nothing and the drives do not regenerate what a lowering gives back, so
# the energy kinks there (interpolating across it over-predicted such moves by up to 15%).
# Its return moves (pallet -> pick, empty) have an atlas of their own (atlas/return.yaml).
start_low: [0.0, 1.9, 1.1]
start_high: [0.0, 1.9, 1.1]
end_low: [1.45, -0.25, 0.7]
end_high: [2.35, 0.25, 1.7]
payload_low: 0.0
payload_high: 120.0
duration: 3.0
M: 8
points: [1, 1, 1, 7, 5, 5, 7]   # start X, Y, Z; end X, Y, Z; payload: 0.15 m x 0.125 m x 0.25 m x 20 kg apart
searched: [1, 1, 1, 2, 2, 2, 2] # the full search on every other value (144 nodes), the rest filled from them
extra: [null, null, null, null, null, [1.1], null]   # end Z also level with the start (1470 nodes)
tolerance: 1.0e-6               # m and kg: how far outside the region a move still counts as inside
basins: 3                       # distinct answers a node keeps (its basins), at most
