# Parameters of whip_plant: its declared defaults, written from its schema
# (whip_sim/plant_node.py) by `python -m whip_tools.interfaces_doc --write`; edit the schema.
/**/whip_plant:
  ros__parameters:
    # controller period (s), a multiple of the 0.1 ms physics step; torque is held between commands
    control_period: 0.0001
    # default episode length (s)
    episode_duration: 2.1
    # wall time (s) to wait for the torque answering a joint state before the episode fails
    command_timeout: 1.0
    # wall time (s) to wait for the first command of an episode
    start_timeout: 10.0
    # whip_state and whip_markers rate in simulation time (Hz); 0: off
    viewing_rate: 60.0
    # with a motion capture reading whip_state: only the states a camera at this rate takes of the viewing_rate stream go out (whip_common.timing.Shutter), whip_markers with them; whip up --mocap sets the stand-in's rate; 0: every view
    camera_rate: 0.0
    # /clock rate in simulation time (Hz); 0: off
    clock_rate: 1000.0
    # frame of the shoulder (origin)
    frame_id: world
    # wall time (s) to poll for a torque command before sleeping on it: trades CPU for latency (lockstep and real time; waking a sleeping process costs hundreds of microseconds on a VM)
    poll_window: 0.0
    # run episodes on the wall clock at this factor of real time, applying the newest torque (a late one is a deadline miss and the previous torque is held, as a drive does), at least 0.05; 0: lockstep
    realtime_factor: 0.0
    # 0: the torque answering the state of tick k acts from tick k; 1: from tick k + 1, as drivers that overlap the exchange with the next cycle do (the controller has a whole period)
    command_delay_ticks: 0
    # real time: more late commands in a row than this stop the episode (Franka's communication reflex stops at 20)
    max_consecutive_misses: 20
    # real time: wall time (s) before a tick is due that the plant spins instead of sleeping (a sleep overshoots)
    realtime_spin: 0.0002
    # whip nodes (from the tip) that count for hitting the target; applies at configure
    scored_nodes: 15
    # the plant's whip: node_mass (kg); the controller keeps the study's; applies at configure
    whip_node_mass: 0.012
    # the plant's whip: link_length (m); the controller keeps the study's; applies at configure
    whip_link_length: 0.072
    # the plant's whip: stiffness (N m/rad); the controller keeps the study's; applies at configure
    whip_stiffness: 0.242
    # the plant's whip: damping (N m s/rad); the controller keeps the study's; applies at configure
    whip_damping: 0.092
    # SCHED_FIFO priority set at configure for every thread of the process (0: normal scheduling); a warning where not permitted
    realtime_priority: 0
    # the CPU the process runs on, set at configure (-1: any)
    cpu: -1
    # lock the process memory at configure (mlockall)
    lock_memory: false
    # freeze the garbage collector after configure and keep it from collecting while serving
    freeze_gc: false
