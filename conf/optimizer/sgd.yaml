# Projected steepest descent on the box-normalised variables with a batched line search
# (the default: evtx_jax/codesign/optimize.py, "Monotone steps"). The step is
# scale * learning_rate * gradient [box per kWh/box]; every iteration tries the factors of
# line_search at once and keeps the best one that lowers the relaxed E_ac, so the value of
# every start never rises; the scale follows the accepted factor.
name: sgd
iterations: 40
learning_rate: 1.0          # ~1 tooth per step at a gradient of 0.2 kWh per box (2GT, CADC)
final_lr_fraction: 1.0      # no decay: the line search sets the step
clip_norm: 1.0              # gradient clipped to this norm [kWh per box] (penalty spikes)
line_search: [4.0, 1.0, 0.25, 0.0625]
step_tolerance: 1.0e-4      # stop once no trial moves a variable by more than this box fraction, twice in a row (null: all iterations)
