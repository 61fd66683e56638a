# Parameters of the impedance controller (the study's values).
/**/impedance_controller:
  ros__parameters:
    # Kq, row-major (N m/rad): the symmetric part of a measured human arm stiffness.
    stiffness: [17.4, 6.85, -7.75, 8.40,
                6.85, 33.0, 3.70, 0.0,
                -7.75, 3.70, 27.7, 0.0,
                8.40, 0.0, 0.0, 23.2]
    damping: [0.0]            # [0.0]: Bq = 0.05 Kq
    joint_names: [shoulder_flexion, shoulder_abduction, shoulder_rotation, elbow]
    upper_arm_length: 0.294
    forearm_length: 0.291
    upper_arm_mass: 1.595
    forearm_mass: 0.869
    upper_arm_com: 0.129
    forearm_com: 0.112
    payload_mass: 0.3         # the whip, lumped at the hand for gravity compensation
    gravity: 9.81
    answer_delay: 0.0         # s before each answer (a slower controller, for studies)
    poll_window: 0.0          # s to busy-poll for a joint state before sleeping (0: never)
    command_output: torque_command   # or forward: Float64MultiArray on effort_controller/commands
    # A driver's real-time setup, applied at configure (`whip up --realtime` turns it on).
    realtime_priority: 0      # SCHED_FIFO priority (0: normal scheduling)
    cpu: -1                   # the CPU to run on (-1: any)
    lock_memory: false
    freeze_gc: false
