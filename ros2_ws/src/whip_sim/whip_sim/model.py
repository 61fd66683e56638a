"""
The arm-and-whip model of the study, as MJCF built from a parameter set.

Defaults are the study's values (Nah et al. 2023, Table 3 and the authors' code):
shoulder at the origin, z up, everything hanging along -z at zero joint angles.
"""
from dataclasses import dataclass, field, replace
import math

import mujoco
from whip_common import study
from whip_common.study import JOINT_NAMES


@dataclass(frozen=True)
class ArmParams(study.ArmSegments):
    """The arm's segments (m, kg) and their inertias (kg m^2, diagonal)."""

    upper_arm_inertia: tuple = study.UPPER_ARM_INERTIA
    forearm_inertia: tuple = study.FOREARM_INERTIA


@dataclass(frozen=True)
class WhipParams:
    """The whip's nodes and the spring and damper of each hinge after the first."""

    nodes: int = study.WHIP_NODES
    link_length: float = study.WHIP_LINK_LENGTH
    node_mass: float = study.WHIP_NODE_MASS
    node_radius: float = study.WHIP_NODE_RADIUS
    stiffness: float = study.WHIP_STIFFNESS
    damping: float = study.WHIP_DAMPING


# What a whip file (`--whip FILE`, the plant's whip_* parameters) may set: absolute values.
WHIP_FIELDS = {'node_mass': 'kg', 'link_length': 'm', 'stiffness': 'N m/rad',
               'damping': 'N m s/rad'}


def whip_from_json(data) -> WhipParams:
    """
    Return the study's whip with the fields a whip file sets; ValueError if it is malformed.

    A JSON object with any of node_mass (kg), link_length (m), stiffness (N m/rad) and
    damping (N m s/rad), absolute positive values; the rest are the study's.
    """
    if not isinstance(data, dict):
        raise ValueError(f'a whip is a JSON object with any of {", ".join(WHIP_FIELDS)}')
    unknown = set(data) - set(WHIP_FIELDS) - {'note'}
    if unknown:
        raise ValueError(f'unknown whip fields: {", ".join(sorted(unknown))} (known: '
                         f'{", ".join(WHIP_FIELDS)})')
    values = {name: data[name] for name in WHIP_FIELDS if name in data}
    for name, value in values.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or value <= 0:
            raise ValueError(f'whip {name} must be a positive number ({WHIP_FIELDS[name]}), '
                             f'got {value!r}')
    return replace(WhipParams(), **{name: float(v) for name, v in values.items()})


@dataclass(frozen=True)
class ModelParams:
    """Everything the MJCF is built from."""

    arm: ArmParams = field(default_factory=ArmParams)
    whip: WhipParams = field(default_factory=WhipParams)
    timestep: float = study.TIMESTEP
    gravity: float = study.GRAVITY
    target_radius: float = study.TARGET_RADIUS


# The three shoulder hinges at one point, composed in this order (J1, J2, J3).
_JOINT_AXES = '\n'.join(
    f'      <joint name="{name}" axis="{axis}"/>'
    for name, axis in zip(JOINT_NAMES[:3], ('0 -1 0', '-1 0 0', '0 0 1')))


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
    shoulder = _JOINT_AXES
    motors = '\n'.join(f'    <motor name="{j}" joint="{j}" gear="1"/>' for j in JOINT_NAMES)
    return f"""<mujoco model="whip_arm">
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
{shoulder}
      <geom name="upper_arm" type="capsule" size="0.03" mass="0"
            fromto="0 0 0 0 0 {-arm.upper_arm_length!r}" rgba="0.2 0.2 0.2 1"/>
      <body name="forearm" pos="0 0 {-arm.upper_arm_length!r}">
        <inertial pos="0 0 {-arm.forearm_com!r}" mass="{arm.forearm_mass!r}" diaginertia="{fi}"/>
        <joint name="{JOINT_NAMES[3]}" axis="0 -1 0"/>
        <geom name="forearm" type="capsule" size="0.025" mass="0"
              fromto="0 0 0 0 0 {-arm.forearm_length!r}" rgba="0.2 0.2 0.2 1"/>
        <site name="hand" pos="0 0 {-arm.forearm_length!r}"/>
{whip}      </body>
    </body>
  </worldbody>
  <actuator>
{motors}
  </actuator>
</mujoco>
"""


def load_model(params: ModelParams = ModelParams()) -> mujoco.MjModel:
    """Return the compiled MuJoCo model of `params`."""
    return mujoco.MjModel.from_xml_string(build_mjcf(params))
