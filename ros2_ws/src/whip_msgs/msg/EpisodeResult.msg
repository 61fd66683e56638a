# How one episode went. l_star: 0 for a hit, else the closest centre distance (m).
float64 l_star
bool hit
uint32 closest_node   # 1-based whip node that came closest (or hit)
float64 closest_time  # simulation time of closest approach (s)
bool unstable         # stopped by the instability guard (|qacc| > 1e6)
uint32 steps          # physics steps scored
float64 wall_s        # wall-clock time of the episode (s)
