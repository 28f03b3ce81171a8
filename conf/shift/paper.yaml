# Shifting (paper Table 2)
shift_time_s: 0.5           # t_sh
slip_tolerance_rads: 1.0    # engagement ends at omega_sl <= 1 rad/s
zeta_mode: match_tolerance  # zeta = ln(d_omega0 / tol) / t_sh | fixed
zeta_fixed: 10.0            # [1/s], used when zeta_mode = fixed
torque_sign: absolute       # absolute (slip loss |T| omega_sl) | as_printed (signed)
