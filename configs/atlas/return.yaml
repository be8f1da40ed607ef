# The atlas of the default pallet's return moves (configs/pallet/default.yaml): from the
# approach point above any case centre of the pallet's volume (as in atlas/default.yaml)
# back to the approach point above the pick (0.3 m up), with the empty gripper, in 3 s,
# M = 8. A return run as a loaded move backwards is a poor start (the motion that spends
# least lifting a case is not the one that spends least lowering the empty arm), so the
# pallet planner starts its returns from here (planning.return_atlas).
#   python -m jaxpallet experiment=atlas atlas=return
start_low: [1.45, -0.25, 0.7]
start_high: [2.35, 0.25, 1.7]
end_low: [0.0, 1.9, 1.1]
end_high: [0.0, 1.9, 1.1]
payload_low: 0.0
payload_high: 0.0
duration: 3.0
M: 8
points: [4, 3, 3, 1, 1, 1, 1]   # start X, Y, Z; end X, Y, Z; payload
tolerance: 1.0e-6               # m and kg: how far outside the region a move still counts as inside
basins: 3                       # distinct answers a node keeps (its basins), at most
