# A movement: the study's minimum-jerk virtual trajectory (9 parameters), optionally with
# later submovements and a time-varying stiffness. Empty extensions are the study's movement.
# Unbounded arrays so that a receiver can answer a wrong length with a reason: each posture
# must hold exactly 4 finite numbers.
float64[] initial     # q0i, 4 joint angles (rad)
float64[] final       # q0f, 4 joint angles (rad)
float64 duration      # D (s), finite, in (0, 60]
Submovement[] submovements   # later overlapping submovements; empty: one primitive
float64[] stiffness_scale    # s(t) values spaced evenly over the movement, held after:
                             # Kq(t) = s(t) Kq, Bq(t) = s(t) Bq; each in [0.25, 4]; empty: 1
