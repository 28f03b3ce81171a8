name: hwfet                    # packaged cycle, or a path to a CSV time_s,speed_kmh[,grade_percent]
scheme: euler_forward       # euler_forward (paper) | midpoint
