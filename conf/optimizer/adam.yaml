# Adam on the box-normalised variables (a step is a fraction of each variable's box), its
# updates accepted only where they lower the relaxed E_ac (line_search, as for sgd). Adam's
# per-coordinate normalisation points into a wall of the bearings' cell and stalls there
# (measured: FGT, CADC urban, 2 of 8 starts); sgd (the default) slides along it.
name: adam
iterations: 60
learning_rate: 0.02          # ~1.4 teeth per step on a 68-tooth box, cosine-decayed
final_lr_fraction: 0.05
clip_norm: 1.0              # gradient clipped to this norm [kWh per box] (penalty spikes)
line_search: [4.0, 1.0, 0.25, 0.0625]
step_tolerance: 1.0e-4      # stop once no trial moves a variable by more than this box fraction, twice in a row (null: all iterations)
