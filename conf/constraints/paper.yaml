# Gradeability as printed: gamma_1 gamma_fd >= g r_w m_v (c_r cos b + sin b) / T_max
gradeability: paper
max_inclination_deg: 7.5
