# A EUR pallet (1.2 m x 0.8 m, top 0.15 m above the robot's base) in front of the robot:
# 5 layers of 2 x 4 cases of 0.4 x 0.3 x 0.25 m, 20 kg each, every second layer turned
# by 180 degrees; cases picked from a conveyor on the robot's left (docs/reference/model.md §10).
#   python -m jaxpallet experiment=pallet pallet.layers=3 pallet.case_mass=40
name: eur-5x8
origin: [1.9, 0.0, 0.15]   # m: centre of the pallet's top surface, robot base frame
yaw: 0.0                   # deg: the pallet's x along the robot's X
case: [0.4, 0.3, 0.25]     # m: length, width, height
case_mass: 20.0            # kg (at most the rated 120 kg)
layers: 5
rows: 2                    # along the pallet's y
columns: 4                 # along the pallet's x
case_yaw: 90.0             # deg: cases turned so that 4 x 0.3 m fill the pallet's 1.2 m
cases: null                # or an explicit layer: [[x, y, yaw_deg], ...] in the pallet frame
alternate_yaw: 180.0       # deg: every second layer turned about the pallet's centre (0: none)
pick: [0.0, 1.9, 0.8, 0.0] # the tool on a case's top face at the pick point (X, Y, Z m, Φ rad)
skip_unreachable: false    # true: list and skip cases out of reach (false: an error naming them)
retime: none               # none | energy_per_cycle_time (durations that minimise energy for the same total time)
transfer_time: null        # s: the pallet's total transfer time for retime (null: transfers x cycle.transfer)
cycle:
  approach: 0.30           # m above the pick and place points
  lift: 0.6                # s
  lower: 0.6               # s
  transfer: 3.0            # s: each transfer, loaded and return
  vertical_law: poly345    # poly345 | poly4567: the vertical segments' time scaling
