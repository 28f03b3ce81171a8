# Fixed-gear transmission: one gear pair + final drive (paper Table 2)
name: fgt
n_gears: 1
pinion_teeth: 17            # N_t
ratio_min: 1.0
ratio_max: 5.0
teeth_step: 1               # k step on the teeth grid (1 = the paper's 1/N_t ratio step)
initial_gear: 0
max_shift_step: 1
