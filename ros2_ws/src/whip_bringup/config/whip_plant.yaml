# Parameters of the MuJoCo plant node (the study's values).
/**/whip_plant:
  ros__parameters:
    control_period: 0.0001    # s: one physics step, as in the study; 0.001 for a robot's 1 kHz
    episode_duration: 2.1     # s
    command_timeout: 1.0      # s of wall time without a torque command before an episode fails
    start_timeout: 10.0       # s for the first command of an episode (includes discovery)
    viewing_rate: 60.0        # Hz (simulation time) of whip_state
    clock_rate: 1000.0        # Hz (simulation time) of /clock
    frame_id: world
    realtime_factor: 0.0      # 0: lockstep; > 0: on the wall clock at this factor
    command_delay_ticks: 0    # 0: a torque acts from the tick it answers; 1: from the next
    max_consecutive_misses: 20   # real time: more late commands in a row stop the episode
    realtime_spin: 0.0002     # s before a real-time tick that the plant spins, not sleeps
    scored_nodes: 15          # nodes 11..25 count for a hit
    poll_window: 0.0          # s to busy-poll for a command before sleeping (0: never)
    # The plant's whip (the study's); the controller keeps its own model of it.
    whip_node_mass: 0.012     # kg
    whip_link_length: 0.072   # m
    whip_stiffness: 0.242     # N m / rad
    whip_damping: 0.092       # N m s / rad
    # A driver's real-time setup, applied at configure (`whip up --realtime` turns it on).
    realtime_priority: 0      # SCHED_FIFO priority (0: normal scheduling)
    cpu: -1                   # the CPU to run on (-1: any)
    lock_memory: false
    freeze_gc: false
