# The cell's geometry (docs/reference/model.md §11; assumed values): what a transfer must clear besides
# the pallet's board and its stack (configs/pallet/*.yaml). Selected by experiment=pallet;
# the paper's task has no cell. Every motion keeps `margin` from every obstacle and the
# floor, the carried case (or the empty gripper) a box under the tool point.
#   python -m jaxpallet experiment=pallet cell.margin=0.08
#   python -m jaxpallet experiment=pallet 'cell.boxes=[[1.0,-1.2,0.9,0.4,0.4,1.8,0]]'   # a column
name: cell
margin: 0.05              # m: clearance kept from every obstacle and the floor
floor: 0.0                # m: the floor's height (null: no floor)
gripper: [0.3, 0.3, 0.15] # m: the empty gripper's box under the tool point (length, width, height)
conveyor: [2.0, 0.6]      # m: the pick conveyor (along X, along Y), its top the pick pose's z less the case height
boxes: null               # more obstacles: [[x, y, z, length, width, height, yaw_deg], ...] (centre, size; m)
enforce: true             # searches keep the clearance (false: it is only checked)
