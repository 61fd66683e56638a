# What the plant's target sensor saw during one episode; the optimiser scores L* from it
# (L* = 0 for a hit, else closest_distance).
float64 closest_distance  # smallest centre distance of a scored node to the target (m)
bool hit                  # closest_distance <= target radius + node radius; ends the episode
uint32 closest_node       # 1-based whip node that came closest (or hit)
float64 closest_time      # simulation time of that sample (s)
bool unstable             # stopped by the instability guard (|qacc| > 1e6)
uint32 steps              # physics steps scored
float64 wall_s            # wall-clock time of the episode (s)
# Real-time mode only (0 in lockstep): torque commands that missed their tick's deadline
# (the previous torque was held), command latency after the joint state was published,
# and simulated time / wall time.
uint32 deadline_misses
float64 latency_p50_us
float64 latency_p99_us
float64 latency_max_us
float64 real_time_factor
