log_std_min: 2
log_std_max: 1
