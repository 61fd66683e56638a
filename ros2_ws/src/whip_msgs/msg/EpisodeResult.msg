# What the plant's target sensor saw during one episode; the optimiser scores L* from it
# (L* = 0 for a hit, else closest_distance).
float64 closest_distance  # smallest centre distance of a scored node to the target (m)
bool hit                  # closest_distance <= target radius + node radius; ends the episode
uint32 closest_node       # 1-based whip node that came closest (or hit)
float64 closest_time      # simulation time of that sample (s)
bool unstable             # stopped by the instability guard (|qacc| > 1e6)
uint32 steps              # physics steps scored
float64 end_time          # s: simulated time the physics ran to (past a hit, to the end of
                          # its check block): the stamp of the episode's last whip_state
float64 wall_s            # wall-clock time of the episode (s)
uint32 dropped_messages   # commands the plant dropped: malformed, another movement's, or
                          # answering no state it sent (a foreign peer's, or stale)
# Real-time mode only (0 in lockstep): torque commands that missed their tick's deadline
# (the previous torque was held), the longest run of consecutive misses, command latency
# after the joint state was published, and simulated time / wall time.
uint32 deadline_misses
uint32 longest_miss_run
float64 latency_p50_us
float64 latency_p99_us
float64 latency_p999_us
float64 latency_max_us
float64 real_time_factor
float64 physics_us        # the plant's own time per tick outside the exchange (physics ...)
float64 publish_us        # and publishing the joint state
# Provenance: what produced this result, as the plant reports it (the controller's part,
# controller_sha256, comes from its SetMovement answer).
string simulator          # e.g. "MuJoCo 4.0.1"
string model_sha256       # hash of the model the plant built (arm, whip, target)
float64 duration          # s: the episode length used
float64 control_period    # s: the control period used
uint32 scored_nodes
uint32 command_delay_ticks
