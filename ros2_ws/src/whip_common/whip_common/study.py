"""The study's constants (Nah et al. 2023 and the authors' code), each in one place.

The plant's model (whip_sim), the controller's own arm model (whip_controller) and the
node parameter files (whip_bringup/config, checked by a test) take their defaults from here.
"""
# The arm's joints, in the order of every joint vector and of the stiffness matrix.
JOINT_NAMES = ('shoulder_flexion', 'shoulder_abduction', 'shoulder_rotation', 'elbow')
N_JOINTS = len(JOINT_NAMES)

# Arm segments (m, kg); centres of mass as distances along each segment from its joint.
UPPER_ARM_LENGTH = 0.294
FOREARM_LENGTH = 0.291
UPPER_ARM_MASS = 1.595
FOREARM_MASS = 0.869
UPPER_ARM_COM = 0.129
FOREARM_COM = 0.112
UPPER_ARM_INERTIA = (0.011917, 0.011937, 0.001325)   # kg m^2, diagonal
FOREARM_INERTIA = (0.004765, 0.004855, 0.000472)

# The whip: 25 nodes of 12 g at the ends of 72 mm massless links.
WHIP_NODES = 25
WHIP_LINK_LENGTH = 0.072
WHIP_NODE_MASS = 0.012
WHIP_NODE_RADIUS = 0.02
WHIP_STIFFNESS = 0.242        # N m / rad, nodes 2..25 (node 1 is a free hinge)
WHIP_DAMPING = 0.092          # N m s / rad, nodes 2..25
WHIP_MASS = WHIP_NODES * WHIP_NODE_MASS   # lumped at the hand for gravity compensation

GRAVITY = 9.81                # m / s^2, along -z
TARGET_RADIUS = 0.03          # m

# Simulation and episodes.
TIMESTEP = 1e-4               # s: MuJoCo's step, Euler integrator
CONTROL_PERIOD = 1e-4         # s: the study's controller runs every physics step
EPISODE_DURATION = 2.1        # s: simulate while t <= 2.1 (21,001 steps)
SCORED_NODES = 15             # the last 15 nodes (11..25) count for a hit
