# Parameters of impedance_controller: its declared defaults, written from its schema
# (whip_controller/controller_node.py) by `python -m whip_tools.interfaces_doc --write`; edit the schema.
/**/impedance_controller:
  ros__parameters:
    # joint stiffness Kq, 16 numbers row-major (N m/rad); applies from the next movement
    stiffness: [17.4, 6.85, -7.75, 8.4, 6.85, 33.0, 3.7, 0.0, -7.75, 3.7, 27.7, 0.0, 8.4, 0.0, 0.0, 23.2]
    # joint damping Bq, 16 numbers row-major (N m s/rad); [0.0] means 0.05 Kq; applies from the next movement
    damping: [0.0]
    # arm joints, in the order of Kq; applies at configure
    joint_names: [shoulder_flexion, shoulder_abduction, shoulder_rotation, elbow]
    # arm model: upper_arm_length (SI units); applies at configure
    upper_arm_length: 0.294
    # arm model: forearm_length (SI units); applies at configure
    forearm_length: 0.291
    # arm model: upper_arm_mass (SI units); applies at configure
    upper_arm_mass: 1.595
    # arm model: forearm_mass (SI units); applies at configure
    forearm_mass: 0.869
    # arm model: upper_arm_com (SI units); applies at configure
    upper_arm_com: 0.129
    # arm model: forearm_com (SI units); applies at configure
    forearm_com: 0.112
    # arm model: payload_mass (SI units); applies at configure
    payload_mass: 0.3
    # arm model: gravity (SI units); applies at configure
    gravity: 9.81
    # wall time (s) to poll for the next joint state before sleeping on it: CPU for latency
    poll_window: 0.0
    # wall time (s) to wait before each answer: a slower controller, to study deadline misses in real-time mode
    answer_delay: 0.0
    # torque_command: whip_msgs/TorqueCommand stamped with the state it answers; forward: std_msgs/Float64MultiArray on effort_controller/commands in the order of joint_names (ros2_control's forward effort controller); applies at configure
    command_output: torque_command
    # SCHED_FIFO priority set at configure for every thread of the process (0: normal scheduling); a warning where not permitted
    realtime_priority: 0
    # the CPU the process runs on, set at configure (-1: any)
    cpu: -1
    # lock the process memory at configure (mlockall)
    lock_memory: false
    # freeze the garbage collector after configure and keep it from collecting while serving
    freeze_gc: false
