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
    scored_nodes: 15          # nodes 11..25 count for a hit
    poll_window: 0.0          # s to busy-poll for a command before sleeping (0: never)
