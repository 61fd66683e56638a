"""
The MuJoCo plant: reset to a posture, apply arm torques, step, sense the whip.

A target sensor watches the scored whip nodes after every physics step, the way a motion
capture system or a contact sensor at the target would, so that an episode can stop at the
first hit. Nothing here knows about ROS.
"""
from dataclasses import dataclass
import logging
import math

import mujoco
import numpy as np
from whip_common.episodes import digest
from whip_common.study import N_JOINTS, SCORED_NODES

from .model import build_mjcf, ModelParams

INSTABILITY_QACC = 1e6   # |qacc| above this means the integration is blowing up

# The sensor checks for instability in blocks of steps, so a diverging episode can run a
# few steps past |qacc| > 1e6 into MuJoCo's own NaN check; the episode is reported as
# unstable either way, so MuJoCo's warning goes to the log rather than to stderr.
mujoco.set_mju_user_warning(logging.getLogger('whip_sim.mujoco').debug)


@dataclass(frozen=True)
class Approach:
    """How close the scored whip nodes came to the target during an episode."""

    distance: float      # smallest centre-to-centre distance seen (m)
    hit: bool            # distance <= target radius + node radius
    node: int            # 1-based whip node that came closest (or hit)
    time: float          # simulation time of that sample (s)
    unstable: bool       # the episode stopped on the instability guard
    steps: int           # physics steps simulated


class WhipPlant:
    """The arm and whip in MuJoCo, with a target sensor on the scored whip nodes."""

    def __init__(self, params: ModelParams = ModelParams(), scored_nodes: int = SCORED_NODES):
        self.params = params
        self.mjcf = build_mjcf(params)
        self.model = mujoco.MjModel.from_xml_string(self.mjcf)
        self.scored_nodes = scored_nodes
        self.data = mujoco.MjData(self.model)
        nodes = params.whip.nodes
        if not 1 <= scored_nodes <= nodes:
            raise ValueError(f'scored_nodes must be in 1..{nodes}')
        self.first_scored_node = nodes - scored_nodes + 1
        first_sphere = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, 'whip_node_1')
        # Each whip body holds a link geom then its sphere: the spheres are every 2nd geom.
        self._node_view = self.data.geom_xpos[first_sphere:first_sphere + 2 * nodes:2]
        self._scored_view = self._node_view[self.first_scored_node - 1:]
        self._target_geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, 'target')
        self._hand_site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, 'hand')
        self._forearm = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, 'forearm')
        self.hit_distance = params.target_radius + params.whip.node_radius
        self.target = np.zeros(3)
        self._sensor = None
        # Views into MjData, made once: the per-step path only copies through them.
        self._arm_q = self.data.qpos[:N_JOINTS]
        self._arm_dq = self.data.qvel[:N_JOINTS]
        self._ctrl = self.data.ctrl

    def provenance(self, duration: float, control_period: float,
                   command_delay_ticks: int = 0) -> dict:
        """Give the plant's part of an episode's provenance: see whip_common.episodes."""
        return {'simulator': f'MuJoCo {mujoco.__version__}', 'model_sha256': digest(self.mjcf),
                'duration': float(duration), 'control_period': float(control_period),
                'scored_nodes': self.scored_nodes, 'command_delay_ticks': command_delay_ticks}

    @property
    def timestep(self) -> float:
        """Return the physics step (s)."""
        return self.model.opt.timestep

    def reset(self, arm_angles, target) -> None:
        """Arm at rest at `arm_angles`, whip hanging straight down at rest, time 0."""
        mujoco.mj_resetData(self.model, self.data)
        self.target = np.array(target, dtype=float)
        self.model.geom_pos[self._target_geom] = self.target
        self.data.qpos[:N_JOINTS] = arm_angles
        mujoco.mj_kinematics(self.model, self.data)
        self.data.qpos[N_JOINTS:N_JOINTS + 2] = _hanging_whip_angles(self.data.xmat[self._forearm])
        mujoco.mj_forward(self.model, self.data)

    def joint_state(self):
        """Arm joint angles and rates, as plain lists (what a robot's encoders give)."""
        return self._arm_q.tolist(), self._arm_dq.tolist()

    def node_positions(self) -> np.ndarray:
        """Centres of all whip nodes (N x 3), at the last computed kinematics."""
        return self._node_view.copy()

    def hand_position(self) -> np.ndarray:
        """Return the hand's position (m)."""
        return self.data.site_xpos[self._hand_site].copy()

    def elbow_position(self) -> np.ndarray:
        """Return the elbow's position (m)."""
        return self.data.xpos[self._forearm].copy()

    @property
    def sensor(self) -> 'TargetSensor':
        """Return the target sensor of the last episode started."""
        return self._sensor

    def start_sensing(self, max_steps: int) -> 'TargetSensor':
        """Return a new target sensor for an episode of at most `max_steps` steps."""
        self._sensor = TargetSensor(self, max_steps)
        return self._sensor

    def step(self, torque, steps: int = 1) -> None:
        """Apply `torque` to the arm for `steps` physics steps, sampling the target sensor."""
        self._ctrl[:] = torque
        model, data, sample = self.model, self.data, self._sensor.sample
        for _ in range(steps):
            mujoco.mj_step(model, data)
            sample()


class TargetSensor:
    """
    Per-step samples of the scored nodes and the arm's peak |qacc|.

    Samples are taken after mj_step, so at the step's start state, as the study did; they
    are evaluated in blocks to keep the per-step cost to two array copies.
    """

    def __init__(self, plant: WhipPlant, max_steps: int):
        """Room for `max_steps` samples of `plant`'s scored nodes."""
        self._plant = plant
        self._positions = np.empty((max_steps, len(plant._scored_view), 3))
        self._qacc = np.empty((max_steps, plant.model.nv))
        self._scored = plant._scored_view
        self._acc_view = plant.data.qacc
        self.count = 0             # samples taken
        self._evaluated = 0        # samples already evaluated
        self._best = (math.inf, 0, 0)   # (distance, step, node index)
        self.finished = None       # None, 'hit' or 'unstable'

    def sample(self) -> None:
        """Copy the scored nodes' centres and the accelerations of this step."""
        k = self.count
        self._positions[k] = self._scored
        self._qacc[k] = self._acc_view
        self.count = k + 1

    def samples(self) -> np.ndarray:
        """Return the scored nodes' centres after every step scored so far (steps x nodes x 3)."""
        return self._positions[:self.count]

    def evaluate(self) -> bool:
        """Score the samples taken since the last call; True once the episode must end."""
        start, stop = self._evaluated, self.count
        if self.finished or stop == start:
            return self.finished is not None
        offsets = self._positions[start:stop] - self._plant.target
        distances = np.sqrt(np.einsum('kni,kni->kn', offsets, offsets))
        nearest = distances.argmin(axis=1)
        closest = distances[np.arange(stop - start), nearest]
        hits = np.flatnonzero(closest <= self._plant.hit_distance)
        unstable = np.flatnonzero(np.abs(self._qacc[start:stop]).max(axis=1) > INSTABILITY_QACC)
        end = stop - start
        if hits.size and (not unstable.size or hits[0] <= unstable[0]):
            end, self.finished = hits[0] + 1, 'hit'
        elif unstable.size:
            end, self.finished = unstable[0] + 1, 'unstable'
        i = int(closest[:end].argmin())
        if closest[i] < self._best[0]:
            self._best = (float(closest[i]), start + i, int(nearest[i]))
        if self.finished == 'hit':
            i = end - 1
            self._best = (float(closest[i]), start + i, int(nearest[i]))
        self._evaluated = stop
        self.count = start + end
        return self.finished is not None

    def approach(self) -> Approach:
        """Return the closest approach so far (or the hit)."""
        self.evaluate()
        distance, step, node = self._best
        return Approach(distance=distance, hit=self.finished == 'hit',
                        node=int(self._plant.first_scored_node + node),
                        time=float(step * self._plant.timestep),
                        unstable=self.finished == 'unstable', steps=int(self.count))


def _hanging_whip_angles(hand_rotation) -> list:
    """
    Angles of whip node 1's two hinges (x, then -y) that point the whip straight down.

    Solves Rx(a) Ry(-b) e_z = u, u being world up in the hand frame.
    """
    up = np.asarray(hand_rotation).reshape(3, 3)[2]      # R^T e_z = third row of R
    a = math.atan2(-up[1], up[2])
    b = math.atan2(-up[0], math.hypot(up[1], up[2]))
    return [a, b]
