# Three-gear transmission on a restricted grid (the N-gear path, for users)
name: 3gt
n_gears: 3
pinion_teeth: 17
ratio_min: 1.0
ratio_max: 4.0
teeth_step: 3               # every third tooth count: a coarser grid keeps it to minutes
initial_gear: 0
max_shift_step: 1
