# One minimum-jerk virtual trajectory: the study's 9 movement parameters.
# Unbounded arrays so that a receiver can answer a wrong length with a reason: each must
# hold exactly 4 finite numbers.
float64[] initial     # q0i, 4 joint angles (rad)
float64[] final       # q0f, 4 joint angles (rad)
float64 duration      # D (s), finite, in (0, 60]
