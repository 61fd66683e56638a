"""The arm-and-whip model of the study, as MJCF built from a parameter set.

Defaults are the study's values (Nah et al. 2023, Table 3 and the authors' code):
shoulder at the origin, z up, everything hanging along -z at zero joint angles.
"""
from dataclasses import dataclass, field

import mujoco

ARM_JOINTS = ('shoulder_flexion', 'shoulder_abduction', 'shoulder_rotation', 'elbow')


@dataclass(frozen=True)
class ArmParams:
    upper_arm_length: float = 0.294
    forearm_length: float = 0.291
    upper_arm_mass: float = 1.595
    forearm_mass: float = 0.869
    upper_arm_com: float = 0.129          # distance from the shoulder along the segment
    forearm_com: float = 0.112            # distance from the elbow along the segment
    upper_arm_inertia: tuple = (0.011917, 0.011937, 0.001325)
    forearm_inertia: tuple = (0.004765, 0.004855, 0.000472)


@dataclass(frozen=True)
class WhipParams:
    nodes: int = 25
    link_length: float = 0.072
    node_mass: float = 0.012
    node_radius: float = 0.02
    stiffness: float = 0.242              # N m / rad, nodes 2..N (node 1 is a free hinge)
    damping: float = 0.092                # N m s / rad, nodes 2..N

    @property
    def mass(self) -> float:
        return self.nodes * self.node_mass


@dataclass(frozen=True)
class ModelParams:
    arm: ArmParams = field(default_factory=ArmParams)
    whip: WhipParams = field(default_factory=WhipParams)
    timestep: float = 1e-4
    gravity: float = 9.81
    target_radius: float = 0.03


def _whip_node_xml(params: WhipParams, index: int, pos: float, indent: str) -> str:
    stiff = 0.0 if index == 1 else params.stiffness
    damp = 0.0 if index == 1 else params.damping
    joint = f'stiffness="{stiff!r}" damping="{damp!r}" springref="0"'
    inner = indent + '  '
    child = ''
    if index < params.nodes:
        child = _whip_node_xml(params, index + 1, params.link_length, inner)
    return (
        f'{indent}<body name="whip_node_{index}" pos="0 0 {-pos!r}">\n'
        f'{inner}<joint name="whip_node_{index}_x" axis="1 0 0" {joint}/>\n'
        f'{inner}<joint name="whip_node_{index}_y" axis="0 -1 0" {joint}/>\n'
        f'{inner}<geom name="whip_link_{index}" type="cylinder" size="0.004" mass="0"'
        f' fromto="0 0 0 0 0 {-params.link_length!r}" rgba="0.4 0.3 0.6 1"/>\n'
        f'{inner}<geom name="whip_node_{index}" type="sphere" size="{params.node_radius!r}"'
        f' mass="{params.node_mass!r}" pos="0 0 {-params.link_length!r}"'
        f' rgba="0.55 0.2 0.8 1"/>\n'
        f'{child}'
        f'{indent}</body>\n'
    )


def build_mjcf(params: ModelParams = ModelParams()) -> str:
    """Return the MJCF text of the arm with the whip attached at the hand."""
    arm = params.arm
    ui = ' '.join(repr(v) for v in arm.upper_arm_inertia)
    fi = ' '.join(repr(v) for v in arm.forearm_inertia)
    whip = _whip_node_xml(params.whip, 1, arm.forearm_length, '        ')
    return f'''<mujoco model="whip_arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{params.timestep!r}" integrator="Euler" gravity="0 0 {-params.gravity!r}">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0"/>
    <joint type="hinge" armature="0" damping="0"/>
  </default>
  <worldbody>
    <geom name="target" type="sphere" size="{params.target_radius!r}" pos="1 0 0"
          mass="0" rgba="0.1 0.6 0.9 1"/>
    <body name="upper_arm" pos="0 0 0">
      <inertial pos="0 0 {-arm.upper_arm_com!r}" mass="{arm.upper_arm_mass!r}" diaginertia="{ui}"/>
      <joint name="shoulder_flexion" axis="0 -1 0"/>
      <joint name="shoulder_abduction" axis="-1 0 0"/>
      <joint name="shoulder_rotation" axis="0 0 1"/>
      <geom name="upper_arm" type="capsule" size="0.03" mass="0"
            fromto="0 0 0 0 0 {-arm.upper_arm_length!r}" rgba="0.2 0.2 0.2 1"/>
      <body name="forearm" pos="0 0 {-arm.upper_arm_length!r}">
        <inertial pos="0 0 {-arm.forearm_com!r}" mass="{arm.forearm_mass!r}" diaginertia="{fi}"/>
        <joint name="elbow" axis="0 -1 0"/>
        <geom name="forearm" type="capsule" size="0.025" mass="0"
              fromto="0 0 0 0 0 {-arm.forearm_length!r}" rgba="0.2 0.2 0.2 1"/>
        <site name="hand" pos="0 0 {-arm.forearm_length!r}"/>
{whip}      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="shoulder_flexion" joint="shoulder_flexion" gear="1"/>
    <motor name="shoulder_abduction" joint="shoulder_abduction" gear="1"/>
    <motor name="shoulder_rotation" joint="shoulder_rotation" gear="1"/>
    <motor name="elbow" joint="elbow" gear="1"/>
  </actuator>
</mujoco>
'''


def load_model(params: ModelParams = ModelParams()) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(build_mjcf(params))
