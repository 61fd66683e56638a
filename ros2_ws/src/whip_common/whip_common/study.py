"""
The study's constants (Nah et al. 2023 and the authors' code), each in one place.

The plant's model (whip_sim), the controller's own arm model (whip_controller) and the
node parameter files (whip_bringup/config, checked by a test) take their defaults from here.
"""
from dataclasses import dataclass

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
VIEWING_RATE = 60.0           # Hz of simulated time: whip_state, a motion capture of the whip
CLOCK_RATE = 1000.0           # Hz of simulated time: /clock

# Joint impedance: the symmetric part of the measured joint stiffness Kq (N m / rad), in
# the order of JOINT_NAMES, and Bq = DAMPING_RATIO Kq.
STIFFNESS = (
    (17.4, 6.85, -7.75, 8.40),
    (6.85, 33.0, 3.70, 0.0),
    (-7.75, 3.70, 27.7, 0.0),
    (8.40, 0.0, 0.0, 23.2),
)
DAMPING_RATIO = 0.05          # s

# The six targets (shoulder frame): target number -> (radius m, azimuth deg, elevation deg).
NEAR_RADIUS = 1.995   # what the authors' code used for targets 1-3 (the paper says R - 0.4)
FAR_RADIUS = 2.385    # 0.294 + 0.291 + 25 * 0.072: arm plus whip, fully extended
TARGETS = {
    1: (NEAR_RADIUS, 0.0, 0.0),
    2: (NEAR_RADIUS, 45.0, 0.0),
    3: (NEAR_RADIUS, 45.0, 45.0),
    4: (FAR_RADIUS, 0.0, 0.0),
    5: (FAR_RADIUS, 45.0, 0.0),
    6: (FAR_RADIUS, 45.0, 45.0),
}

# The paper's Table 1: optimal movement parameters [q0i(4), q0f(4), D] and L* per target.
TABLE1 = {
    1: (-1.361, 0.000, -0.349, 1.414, 1.728, 0.000, 0.000, 1.414, 0.950),
    2: (-0.943, 0.000, -1.047, 1.414, 1.728, -1.047, 0.000, 0.471, 0.950),
    3: (-0.943, 1.047, 0.000, 1.414, 1.728, -1.047, 0.000, 1.414, 0.583),
    4: (-1.548, 0.000, -0.349, 1.414, 1.728, 0.000, 0.000, 0.367, 0.950),
    5: (-1.082, 1.047, 1.047, 0.820, 1.728, -1.047, 1.396, 0.157, 0.950),
    6: (-0.943, 1.060, 0.349, 0.995, 1.740, -0.970, -0.272, 0.948, 0.525),
}
TABLE1_L_STAR = {1: 0.0, 2: 0.0, 3: 0.0, 4: 0.0, 5: 0.0, 6: 0.102}
# Evaluation counts the paper states (Figure 2, Discussion); the others are not given.
PAPER_EVALUATIONS = {3: 39, 5: 249, 6: 600}


@dataclass(frozen=True)
class ArmSegments:
    """The arm's segments, shared by the plant's model and the controller's belief of it."""

    upper_arm_length: float = UPPER_ARM_LENGTH    # m
    forearm_length: float = FOREARM_LENGTH        # m
    upper_arm_mass: float = UPPER_ARM_MASS        # kg
    forearm_mass: float = FOREARM_MASS            # kg
    upper_arm_com: float = UPPER_ARM_COM          # m along the segment from its joint
    forearm_com: float = FOREARM_COM              # m along the segment from its joint
