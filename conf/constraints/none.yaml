gradeability: none
max_inclination_deg: 0.0
