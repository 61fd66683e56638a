# A later minimum-jerk submovement: it adds the step from the previous submovement's target
# to its own, from its onset, to the virtual trajectory (the first is Movement's own).
float64[] target      # 4 joint angles (rad), finite
float64 duration      # s, finite, in (0, 60]
float64 onset         # s from the movement's start, in [0, 60]
