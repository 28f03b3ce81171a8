# Launch on the slope with the cycle's peak acceleration:
# gamma_1 gamma_fd >= r_w m_v (g (c_r cos b + sin b) + a_max) / T_max
gradeability: launch_peak_accel
max_inclination_deg: 7.5
