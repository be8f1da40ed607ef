"""Planning in the palletizing cell: a whole pallet, its transfers, the online planner and its atlas."""
