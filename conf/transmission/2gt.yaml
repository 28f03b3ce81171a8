# Two-gear transmission (paper Fig. 1): two gear pairs, final drive, clutch, synchronizer
name: 2gt
n_gears: 2
pinion_teeth: 17
ratio_min: 1.0
ratio_max: 5.0
teeth_step: 1
initial_gear: 0             # start in first gear (paper); null = free
max_shift_step: 1           # u in {-1, 0, +1}
